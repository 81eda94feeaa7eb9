"""A study of your own: push tolerance against push time, both schemes, in parallel and resumable.

    python examples/push_time_study.py [--times 1.65,1.75,...] [--workers N] [--out DIR]

Each (controller, direction, push time) is a ``Point``; ``run_points`` evaluates them on the local
cores, appends each result to a JSON-lines file and, started again, skips those already there.
By default the pushes go to the left, once in every sampling interval of the second step cycle
(its single support, then the double support after it).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from walkopt import Params  # noqa: E402
from walkopt.analysis.parallel import run_points  # noqa: E402
from walkopt.analysis.points import Point  # noqa: E402
from walkopt.analysis.push_map import cycle_push_times  # noqa: E402

MODES = ("fixed", "adaptive")
DIRECTION_DEG = 90.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--times", default=None, help="push times [s], comma-separated")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    parser.add_argument("--out", default="out/examples/push_time_study")
    args = parser.parse_args()
    out = Path(args.out)
    params = Params()
    times = [float(t) for t in args.times.split(",")] if args.times else cycle_push_times(params, 2)

    points = [Point(mode, DIRECTION_DEG, t) for mode in MODES for t in times]
    rows = run_points(points, params, out / "points.jsonl", args.workers)
    dv = {(p.kind, p.push_time): r["max_dv_mps"] for p, r in zip(points, rows, strict=True)}

    print("push time [s] | fixed [m/s] | adaptive [m/s] | adaptive/fixed")
    for t in times:
        f, a = dv["fixed", t], dv["adaptive", t]
        print(f"{t:13.2f} | {f:11.4f} | {a:14.4f} | {a / f:.2f}")

    fig, ax = plt.subplots(figsize=(7, 4))
    for mode in MODES:
        ax.plot(times, [dv[mode, t] for t in times], "o-", label=f"{mode} footsteps")
    ax.set_xlabel("push time [s]")
    ax.set_ylabel("max recovered dv [m/s]")
    ax.set_title(f"push tolerance, direction {DIRECTION_DEG:g} deg")
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "push_time_study.png", dpi=120)
    print(f"wrote {out / 'push_time_study.png'}")


if __name__ == "__main__":
    main()
