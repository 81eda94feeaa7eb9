"""Push-recovery maps: push tolerance over push directions × push times, for several controllers,
beside the viability bound (:mod:`walkopt.analysis.viability`), with polar and phase plots."""

from __future__ import annotations

import csv
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from walkopt.analysis.controller_kinds import CONTROLLERS  # noqa: E402
from walkopt.analysis.parallel import run_points  # noqa: E402
from walkopt.analysis.points import BOUNDS, Point  # noqa: E402
from walkopt.config import Params  # noqa: E402
from walkopt.exceptions import ConfigError  # noqa: E402
from walkopt.gait.timing import GaitTiming  # noqa: E402

BOUND_OF = {"fixed": "bound-fixed", "adaptive": "bound-adaptive", "relaxed": "bound-adaptive"}


def map_points(
    kinds: Iterable[str],
    directions: int = 16,
    push_times: Iterable[float] = (),
    loop: str = "auto",
) -> list[Point]:
    """Points of a push-recovery map: ``directions`` evenly spread over 360°, each push time;
    ``loop`` the closed loop of the controllers' runs (auto | fast | python)."""
    kinds = list(kinds)
    for k in kinds:
        if k not in (*CONTROLLERS, *BOUNDS):
            raise ConfigError("--controllers", k, " | ".join((*CONTROLLERS, *BOUNDS)))
    if directions < 1:
        raise ConfigError("--directions", directions, "an integer >= 1")
    angles = [round(360.0 * i / directions, 6) for i in range(directions)]
    # Grouped by push time so that a worker reuses its cached long-horizon formulation.
    return [Point(k, a, t, loop=loop) for t in push_times for k in kinds for a in angles]


def cycle_push_times(params: Params, cycle: int = 2) -> list[float]:
    """One push time in every sampling interval of step cycle ``cycle`` (the middle of each)."""
    t = GaitTiming.from_params(params.gait)
    start = t.single_support_start(cycle)
    return [round((start + i + 0.5) * t.T, 9) for i in range(t.n_cycle)]


def run_map(
    params: Params,
    controllers: Sequence[str] = ("fixed", "adaptive"),
    directions: int = 16,
    push_times: Sequence[float] | None = None,
    *,
    bounds: bool = True,
    out: Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
    loop: str = "auto",
) -> dict:
    """Tolerance [m/s] of each controller (and the bounds) on the grid; tables and plots in ``out``.

    Returns a dict with ``directions_deg``, ``push_times_s``, ``grid[kind]`` (times × directions),
    the per-controller percentage of its bound, the ratio adaptive/fixed per direction, the wall
    time, ``loops`` (the closed loop each controller ran: fast | python, ``loop`` asking auto |
    fast | python), and per kind the seconds its points took (``seconds_by_kind``, summed over
    workers) and the closed-loop runs of its bisections (``runs_by_kind``).
    """
    times = list(push_times) if push_times else cycle_push_times(params)
    kinds = list(controllers)
    if bounds:
        kinds += sorted({BOUND_OF[c] for c in controllers if c in BOUND_OF})
    points = map_points(kinds, directions, times, loop)
    start = time.perf_counter()
    results_file = out / "map_points.jsonl" if out is not None else None
    rows = run_points(points, params, results_file, workers, scheduler, progress)
    wall = time.perf_counter() - start
    angles = sorted({p.direction_deg for p in points})
    grid = {k: np.full((len(times), len(angles)), np.nan) for k in kinds}
    for p, r in zip(points, rows, strict=True):
        grid[p.kind][times.index(p.push_time), angles.index(p.direction_deg)] = r["max_dv_mps"]
    result: dict = {
        "directions_deg": angles,
        "push_times_s": times,
        "grid": {k: v.tolist() for k, v in grid.items()},
        "wall_time_s": wall,
        "points": len(points),
        "loops": {
            c: "/".join(
                sorted(
                    {str(r.get("loop")) for p, r in zip(points, rows, strict=True) if p.kind == c}
                )
            )
            for c in controllers
        },
        "seconds_by_kind": {
            k: sum(r["seconds"] for p, r in zip(points, rows, strict=True) if p.kind == k)
            for k in kinds
        },
        "runs_by_kind": {
            k: sum(r.get("runs", 0) for p, r in zip(points, rows, strict=True) if p.kind == k)
            for k in kinds
        },
    }
    percent = {}
    for c in controllers:
        if c in BOUND_OF and BOUND_OF[c] in grid:
            pct = 100 * grid[c] / grid[BOUND_OF[c]]
            percent[c] = {
                "mean": float(np.nanmean(pct)),
                "min": float(np.nanmin(pct)),
                "max": float(np.nanmax(pct)),
            }
    result["percent_of_bound"] = percent
    if "fixed" in grid and "adaptive" in grid:
        ratio = grid["adaptive"] / grid["fixed"]
        result["ratio_adaptive_fixed_by_direction"] = np.nanmean(ratio, axis=0).tolist()
        result["ratio_adaptive_fixed_mean"] = float(np.nanmean(ratio))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        result["figures"] = [str(plot_polar(result, out / "map_polar.png")),
                             str(plot_phase(result, out / "map_phase.png"))]  # fmt: skip
        write_tidy_csv(points, rows, out / "map.csv")
        (out / "map.md").write_text(map_table(result))
    return result


def write_tidy_csv(points: list[Point], rows: list[dict], path: Path) -> Path:
    """One row per point: kind, direction, push time, overrides, max dv [m/s], seconds."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["kind", "direction_deg", "push_time_s", "overrides", "max_dv_mps", "seconds"])
        for p, r in zip(points, rows, strict=True):
            w.writerow([p.kind, p.direction_deg, p.push_time, ";".join(p.overrides),
                        f"{r['max_dv_mps']:.6g}", f"{r['seconds']:.3f}"])  # fmt: skip
    return path


def map_table(result: dict) -> str:
    """Markdown: per direction, each kind's tolerance averaged over push times, and the ratio."""
    kinds = list(result["grid"])
    grid = {k: np.array(v) for k, v in result["grid"].items()}
    head = "| direction [deg] | " + " | ".join(f"{k} [m/s]" for k in kinds)
    has_ratio = "ratio_adaptive_fixed_by_direction" in result
    head += " | adaptive/fixed |" if has_ratio else " |"
    lines = [head, "|---|" + "---|" * (len(kinds) + has_ratio)]
    for j, a in enumerate(result["directions_deg"]):
        cells = [f"{np.nanmean(grid[k][:, j]):.3f}" for k in kinds]
        if has_ratio:
            cells.append(f"{result['ratio_adaptive_fixed_by_direction'][j]:.2f}")
        lines.append(f"| {a:g} | " + " | ".join(cells) + " |")
    lines.append("")
    for c, pct in result["percent_of_bound"].items():
        lines.append(
            f"- {c}: {pct['mean']:.1f} % of its bound on average (min {pct['min']:.1f} %, "
            f"max {pct['max']:.1f} %)"
        )
    lines.append(f"- {result['points']} points in {result['wall_time_s']:.0f} s")
    for k, loop in result.get("loops", {}).items():
        lines.append(f"- {k}: {loop} loop")
    return "\n".join(lines) + "\n"


def plot_polar(result: dict, path: Path) -> Path:
    """Tolerance versus push direction (mean over push times), one curve per kind."""
    angles = np.radians(result["directions_deg"] + result["directions_deg"][:1])
    fig = plt.figure(figsize=(6.5, 6.5))
    ax = fig.add_subplot(projection="polar")
    for k, v in result["grid"].items():
        mean = np.nanmean(np.array(v), axis=0)
        style = "--" if k.startswith("bound") else "-"
        ax.plot(angles, np.append(mean, mean[0]), style, marker="o", ms=3, label=k)
    ax.set_title(
        "push tolerance [m/s] by direction\n(mean over push times; 0° = forward, 90° = left)"
    )
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.15), fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_phase(result: dict, path: Path) -> Path:
    """Per kind, tolerance [m/s] as a map over push time (rows) and direction (columns)."""
    kinds = list(result["grid"])
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.2 * len(kinds), 3.8), squeeze=False)
    vmax = max(np.nanmax(np.array(v)) for v in result["grid"].values())
    for ax, k in zip(axes[0], kinds, strict=True):
        im = ax.imshow(np.array(result["grid"][k]), aspect="auto", origin="lower", vmin=0, vmax=vmax,
                       extent=[-0.5, len(result["directions_deg"]) - 0.5, -0.5, len(result["push_times_s"]) - 0.5])  # fmt: skip
        ax.set_title(k)
        ax.set_xlabel("direction [deg]")
        step = max(1, len(result["directions_deg"]) // 4)
        ax.set_xticks(range(0, len(result["directions_deg"]), step))
        ax.set_xticklabels([f"{a:g}" for a in result["directions_deg"][::step]])
        ax.set_yticks(range(len(result["push_times_s"])))
        ax.set_yticklabels([f"{t:.2f}" for t in result["push_times_s"]])
        ax.set_ylabel("push time [s]")
    fig.colorbar(im, ax=axes[0].tolist(), label="max recovered dv [m/s]")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path
