"""Parameter sweeps: the push tolerance of each controller over a grid of parameter values.

``--grid weights.footstep=1e5,1e6 --grid gait.horizon=15,20`` gives the Cartesian product of the
values (4 points per controller). Each point is evaluated by :mod:`walkopt.analysis.points` (in parallel,
resumable); the results go to a tidy CSV (one row per point) and a plot of the tolerance against
the first grid parameter, one line per controller and value of the others.
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from walkopt.analysis.controller_kinds import CONTROLLERS  # noqa: E402
from walkopt.analysis.parallel import run_points  # noqa: E402
from walkopt.analysis.points import Point  # noqa: E402
from walkopt.config import Params, parse_override  # noqa: E402
from walkopt.exceptions import ConfigError  # noqa: E402


def parse_grid(specs: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``["a.b=1,2", ...]`` -> ``[("a.b", ["1", "2"]), ...]`` (values stay text, parsed as TOML)."""
    grid = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        items = [v.strip() for v in values.split(",") if v.strip()]
        if not sep or "." not in key or not items:
            raise ConfigError("--grid", spec, "section.key=v1,v2,... e.g. weights.footstep=1e5,1e6")
        for v in items:
            parse_override(f"{key.strip()}={v}")
        grid.append((key.strip(), items))
    return grid


def run_sweep(
    params: Params,
    specs: Sequence[str],
    controllers: Sequence[str],
    direction_deg: float,
    push_time: float,
    out: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
    loop: str = "auto",
) -> dict:
    """Evaluate the grid; write ``sweep.csv``, ``sweep.png`` and the resumable results in ``out``.
    ``loop``: the closed loop of the runs (auto | fast | python); each row says which ran."""
    grid = parse_grid(specs)
    for c in controllers:
        if c not in CONTROLLERS:
            raise ConfigError("--controllers", c, " | ".join(CONTROLLERS))
    combos = list(itertools.product(*[values for _, values in grid]))
    points = []
    for combo in combos:
        overrides = tuple(f"{k}={v}" for (k, _), v in zip(grid, combo, strict=True))
        params.with_overrides(dict(parse_override(o) for o in overrides))  # validate early
        points += [Point(c, direction_deg, push_time, overrides, loop) for c in controllers]
    out.mkdir(parents=True, exist_ok=True)
    rows = run_points(points, params, out / "sweep_points.jsonl", workers, scheduler, progress)
    keys = [k for k, _ in grid]
    csv_path = out / "sweep.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*keys, "controller", "direction_deg", "push_time_s", "max_dv_mps", "seconds",
                    "loop"])  # fmt: skip
        for p, r in zip(points, rows, strict=True):
            values = [o.partition("=")[2] for o in p.overrides]
            w.writerow([*values, p.kind, p.direction_deg, p.push_time,
                        f"{r['max_dv_mps']:.6g}", f"{r['seconds']:.3f}", r.get("loop")])  # fmt: skip
    fig, ax = plt.subplots(figsize=(7, 4.5))
    first, others = grid[0], grid[1:]
    x = [float(parse_override(f"{first[0]}={v}")[1]) for v in first[1]]
    for c in controllers:
        for rest in itertools.product(*[values for _, values in others]):
            y = []
            for v in first[1]:
                want = tuple(f"{k}={val}" for (k, _), val in zip(grid, (v, *rest), strict=True))
                y.append(next(r["max_dv_mps"] for p, r in zip(points, rows, strict=True)
                              if p.kind == c and p.overrides == want))  # fmt: skip
            label = ", ".join(
                [c, *[f"{k}={val}" for (k, _), val in zip(others, rest, strict=True)]]
            )
            ax.plot(x, y, marker="o", label=label)
    ax.set_xlabel(first[0])
    if min(x) > 0 and max(x) / min(x) > 20:
        ax.set_xscale("log")
    ax.set_ylabel("max recovered dv [m/s]")
    ax.set_title(f"push tolerance, direction {direction_deg:g} deg at {push_time:g} s")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    png = out / "sweep.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    lines = ["| " + " | ".join([*keys, "controller", "max dv [m/s]", "loop"]) + " |",
             "|" + "---|" * (len(keys) + 3)]  # fmt: skip
    for p, r in zip(points, rows, strict=True):
        values = [o.partition("=")[2] for o in p.overrides]
        cells = [*values, p.kind, f"{r['max_dv_mps']:.4f}", str(r.get("loop"))]
        lines.append("| " + " | ".join(cells) + " |")
    return {"rows": rows, "table": "\n".join(lines) + "\n", "files": [csv_path, png]}
