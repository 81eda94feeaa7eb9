"""Fixed vs adaptive footsteps: the largest push each scheme recovers from, and one push between.

    python examples/push_tolerance.py [--direction DEG] [--time S] [--out DIR]

Bisects the push tolerance of both schemes (by default a push to the left in the middle of the
second single support, as in the paper's Fig. 2), then gives both the push the adaptive scheme
just recovers from and plots the two walks: the fixed scheme falls, the adaptive one moves its
next footsteps and recovers. ``walkopt studies`` runs the full set of such studies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from walkopt import Params, Push, simulate
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.simulation.metrics import summarize
from walkopt.simulation.scenarios import with_mode
from walkopt.viz.plots import plot_comparison

MODES = ("fixed", "adaptive")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--direction", type=float, default=90.0, help="deg, 0 = forward, 90 = left")
    parser.add_argument("--time", type=float, default=1.95, help="push time [s]")
    parser.add_argument("--out", default="out/examples")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    params = Params()

    # Largest instantaneous CoM velocity change dv [m/s] after which the walk does not fall.
    tolerance = {m: push_tolerance(with_mode(params, m), args.direction, args.time) for m in MODES}
    for mode, t in tolerance.items():
        print(
            f"{mode:8s} recovers up to dv = {t.max_dv_mps:.4f} m/s (ball of {t.mass_ratio:.2%} of "
            f"the robot's mass); a larger push ends in {t.first_fall_reason}"
        )
    ratio = tolerance["adaptive"].max_dv_mps / tolerance["fixed"].max_dv_mps
    print(f"adaptive / fixed = {ratio:.2f}")

    push = Push.from_direction(args.time, args.direction, tolerance["adaptive"].max_dv_mps)
    runs = {}
    for mode in MODES:
        p = with_mode(params, mode)
        r = simulate(p, push)
        r.summary = summarize(r, simulate(p))  # a fall is judged against the unperturbed walk
        runs[f"{mode} footsteps"] = r
    title = f"push of {push.magnitude:.4f} m/s toward {args.direction:g} deg at {args.time:g} s"
    print(f"wrote {plot_comparison(runs, out / 'push_tolerance.png', title)}")


if __name__ == "__main__":
    main()
