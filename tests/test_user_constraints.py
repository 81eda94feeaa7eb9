"""User-defined constraint sets change the plan as written, and flow into the QP Function."""

import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from walkopt.config import Params
from walkopt.controllers import WalkingMPC
from walkopt.exceptions import ConstraintSetError
from walkopt.formulation.constraints import Constraint, ConstraintSet, constraint_set
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.metrics import summarize

ROOT = Path(__file__).resolve().parents[1]


class RightFootLine(ConstraintSet):
    """Next footstep above the line y = -0.08 m."""

    name = "right_foot_line"

    def constraint(self, h):
        return Constraint(h.footsteps[0, 1], ca.SX(-0.08), ca.SX(ca.inf))


def test_half_plane_moves_the_right_steps():
    base, lined = simulate(Params()), simulate(Params(), extra_constraints=[RightFootLine()])
    assert base.footsteps[2::2, 1].min() < -0.099
    np.testing.assert_array_less(-0.08 - 1e-9, lined.footsteps[2:, 1])
    assert not summarize(lined)["fell"]
    np.testing.assert_allclose(lined.footsteps[3::2, 1], base.footsteps[3::2, 1], atol=2e-3)


def test_com_corridor_narrows_the_sway():
    corridor = constraint_set("com_corridor", lambda h: (h.com[:, 1], -0.04, 0.04))
    base, narrow = simulate(Params()), simulate(Params(), extra_constraints=[corridor])
    assert np.abs(base.states[:, 0, 1]).max() > 0.05
    assert np.abs(narrow.states[:, 0, 1]).max() <= 0.04 + 1e-7  # at the samples


def test_infeasible_user_constraint_is_a_reported_failure():
    impossible = constraint_set("impossible", lambda h: (h.com[:, 0], 5.0, 6.0))
    r = simulate(Params(), extra_constraints=[impossible])
    s = summarize(r)
    assert s["fell"] and s["fall_reason"] == "solver_failure"
    assert r.failure is not None and r.ticks == 0


def test_example_script_runs(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "user_constraint.py"), "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    assert "right foot at y >= -0.08 m   right-foot y min -0.0800" in out.stdout
    assert (tmp_path / "user_constraints.png").stat().st_size > 10_000


def test_solver_failure_mid_walk_gives_the_shifted_plan():
    """A tick whose QP fails returns the last solution shifted, flagged, never zeros silently."""
    from walkopt.controllers.linear import WalkingMPC
    from walkopt.simulation.closed_loop import simulate as run

    # The next footstep 12 cm ahead of the CoM: feasible at first, impossible once the swing foot
    # is about to land (30) while the CoM has moved on.
    ahead = constraint_set("ahead", lambda h: (h.footsteps[0, 0] - h.p.x_hat[0], 0.12, ca.inf))
    mpc = WalkingMPC(Params(), [ahead])
    r = run(Params(), mpc=mpc)
    assert r.failure is not None and r.ticks > 5
    com, feet = mpc.initial_state()
    c = mpc.timing.known(r.ticks)
    feet = type(feet)(r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[-1])
    x = r.states[r.ticks]
    plan = mpc.solve(r.ticks, type(com)(x[:, 0], x[:, 1]), feet)
    assert not plan.success
    assert "fallback: plan of sample" in plan.status
    assert np.all(np.isfinite(plan.jerk)) and np.any(plan.jerk != 0)


@pytest.mark.parametrize(
    "extra,fragment",
    [
        (["not a set"], "'not a set' is not a ConstraintSet"),
        ([constraint_set("text", lambda h: ("h.com[:, 1]", -0.1, 0.1))], "constraint set 'text'"),
        ([constraint_set("bound", lambda h: (h.com[:, 1], "low", 0.1))], "constraint set 'bound'"),
    ],
)
def test_a_bad_user_set_is_one_precise_error(extra, fragment):
    with pytest.raises(ConstraintSetError) as e:
        WalkingMPC(Params(), extra)
    assert fragment in str(e.value) and "\n" not in str(e.value)
