"""Add your own constraint sets to the walking MPC, written against the horizon's named quantities.

Two constraints, each one small class or one function:
- the next footstep stays on one side of a line (here: left of y = -0.08 m, i.e. the right foot
  may not step out beyond it), a ConstraintSet subclass;
- the CoM stays within a corridor around the sagittal plane y = 0, through ``constraint_set``
  (4 cm here: the unperturbed CoM sways about 6 cm, so a 12 cm corridor would change nothing).

Run:  python examples/user_constraint.py [--out DIR]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from walkopt.config import Params
from walkopt.formulation import Horizon
from walkopt.formulation.constraints import Constraint, ConstraintSet, constraint_set
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.metrics import summarize
from walkopt.viz.plots import plot_comparison


@dataclass(frozen=True)
class NextFootstepHalfPlane(ConstraintSet):
    """The next footstep F stays in the half-plane ``a · F <= b`` (a (2,), b [m])."""

    a: tuple[float, float]
    b: float
    name: str = "next_footstep_half_plane"

    def constraint(self, h: Horizon) -> Constraint:
        f = h.footsteps[0, :]
        return Constraint(self.a[0] * f[0] + self.a[1] * f[1], ca.SX(-ca.inf), ca.SX(self.b))


def com_corridor(half_width: float) -> ConstraintSet:
    """|CoM y| <= half_width [m] at every sample of the horizon."""
    return constraint_set("com_corridor", lambda h: (h.com[:, 1], -half_width, half_width))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/examples")
    out = Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    params = Params()
    runs = {
        "default": simulate(params),
        "right foot at y >= -0.08 m": simulate(
            params, extra_constraints=[NextFootstepHalfPlane((0.0, -1.0), 0.08)]
        ),
        "CoM within 4 cm of y = 0": simulate(params, extra_constraints=[com_corridor(0.04)]),
    }
    for name, r in runs.items():
        r.summary = summarize(r)
        right = r.footsteps[2::2, 1]
        print(
            f"{name:28s} right-foot y min {right.min():+.4f} m, CoM |y| max "
            f"{abs(r.fine_com[:, 0, 1]).max():.4f} m, fell: {r.summary['fell']}"
        )
    print(f"wrote {plot_comparison(runs, out / 'user_constraints.png', 'user constraint sets')}")


if __name__ == "__main__":
    main()
