"""The push-tolerance studies of docs/reproduction.md: how large a push the fixed and the adaptive
footstep schemes recover from, and what that depends on.

A push tolerance is the largest instantaneous CoM velocity change Δv [m/s] after which the walk
does not fall (:func:`walkopt.analysis.push_tolerance.push_tolerance`, bisection on [0, DV_MAX]
to TOL), also given as the mass ratio r of the paper's ball, Δv = r v_b / (1 + r). Every study
keeps the base parameters except the one it varies, and pushes at 1.95 s (middle of the second
single support) unless it varies the push time:

1. ``defaults``: both schemes, push directions 90° (left) and 135° (left and backward);
2. ``push_time``: both schemes, 90°, pushes at 1.65 … 2.25 s and 2.45 … 3.05 s every 0.1 s,
   across the second and the third single supports;
3. ``push_side``: both schemes, 90° and 270° (right), at 1.95 s and 2.75 s;
4. ``gamma``: footstep weight γ (``weights.footstep``) 1e4 … 1e7, adaptive, 90° and 135°, with
   the footstep deviation of the unperturbed adaptive walk (a closed-loop run of ``walk``);
5. ``swing_speed``: ``footsteps.swing_speed`` next vs all, adaptive, 90° and 135°;
6. ``com_reference``: ``footsteps.com_reference`` reference (18) vs actual (17), adaptive, 90°;
7. ``swing_limit``: ``robot.max_swing_speed`` [0.43, 0.14] (default), [0.43, 0.28],
   [0.86, 0.28] m/s, both schemes, 90°;
8. ``step_timing``: fixed, adaptive and adaptive with step timing (controller kind ``timing``:
   ``gait.step_timing = adaptive``), lateral and diagonal pushes toward the swing side (90°, 135°)
   and the stance side (270°, 225°) at :data:`TIMING_TIMES` across the second single support, with
   the viability bound that also enumerates the next touchdown (``bound-timing``).

Each study is a list of :class:`~walkopt.analysis.points.Point` and all of them go through one
:func:`~walkopt.analysis.parallel.run_points`: they run in parallel, a bisection several studies
share runs once (an override equal to the base value is dropped, so that its point is the base
one), and an interrupted run resumes from ``out/studies_points.jsonl`` (points are matched by key
alone: use a fresh ``out`` for other base parameters).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from walkopt.analysis.parallel import load_done, run_points  # noqa: E402
from walkopt.analysis.points import (  # noqa: E402
    Point,  # noqa: E402
    code_version,
    point_key,
)
from walkopt.analysis.push_tolerance import DV_MAX, TOL  # noqa: E402
from walkopt.analysis.scenario_run import run_scenario  # noqa: E402
from walkopt.config import Params, parse_override  # noqa: E402
from walkopt.exceptions import ConfigError, UnknownNameError  # noqa: E402
from walkopt.gait.timing import GaitTiming  # noqa: E402
from walkopt.simulation.push import mass_ratio_of_dv  # noqa: E402

PUSH_TIME = 1.95  # s, middle of the second single support (push.time's default)
MODES = ("fixed", "adaptive")
DIRECTIONS = (90.0, 135.0)  # deg: left; left and backward
PUSH_TIMES = tuple(round(1.65 + 0.1 * i, 2) for i in range(7)) + tuple(
    round(2.45 + 0.1 * i, 2) for i in range(7)
)  # s, through single supports 2 and 3
SIDE_TIMES = (1.95, 2.75)  # s, middle of single supports 2 (right foot down) and 3 (left)
SIDES = {90.0: "left", 270.0: "right"}  # deg -> the side pushed toward
GAMMAS = ("1e4", "1e5", "3e5", "1e6", "1e7")
SWING_SPEEDS = ("next", "all")
COM_REFERENCES = ("reference", "actual")
SWING_LIMITS = ("[0.43,0.14]", "[0.43,0.28]", "[0.86,0.28]")  # m/s, [forward, lateral]
TIMING_TIMES = (1.65, 1.85, 1.95, 2.05, 2.15, 2.25)  # s, across single support 2 [1.6, 2.3]
TIMING_DIRECTIONS = {90.0: "lateral, swing side", 135.0: "diagonal, swing side",
                     270.0: "lateral, stance side", 225.0: "diagonal, stance side"}  # fmt: skip
TIMING_KINDS = ("fixed", "adaptive", "timing", "bound-timing")
GAMMA_LABEL = "footstep weight gamma = weights.footstep (jerk weight = 1)"
FIGURE_TIME = "push_tolerance_vs_time.png"
FIGURE_GAMMA = "push_tolerance_vs_gamma.png"


@dataclass(frozen=True)
class Row:
    """One row of a study's table: ``setting``, what the row varies (e.g. ``{"push_time_s":
    2.05}``), and ``cells``, the bisections it shows (column -> point)."""

    setting: dict[str, Any]
    cells: dict[str, Point]


def point(
    base: Params, kind: str, direction_deg: float, push_time: float, overrides: Sequence[str] = ()
) -> Point:
    """The point of controller ``kind``, without the overrides that leave ``base`` unchanged."""
    changed = tuple(o for o in overrides if base.with_overrides(dict([parse_override(o)])) != base)
    return Point(kind, direction_deg, push_time, changed)


def pair(
    base: Params, direction_deg: float, push_time: float, overrides: Sequence[str] = ()
) -> dict[str, Point]:
    """Both schemes' points, keyed by mode."""
    return {m: point(base, m, direction_deg, push_time, overrides) for m in MODES}


def study_defaults(base: Params) -> list[Row]:
    """1. Both schemes, push at 1.95 s to the left and to the left and backward."""
    return [Row({"direction_deg": d}, pair(base, d, PUSH_TIME)) for d in DIRECTIONS]


def study_push_time(base: Params) -> list[Row]:
    """2. Both schemes, 90°, push time through single supports 2 and 3."""
    return [Row({"push_time_s": t}, pair(base, 90.0, t)) for t in PUSH_TIMES]


def study_push_side(base: Params) -> list[Row]:
    """3. Both schemes, pushed toward either side, in single supports 2 and 3."""
    return [
        Row({"push_time_s": t, "direction_deg": d}, pair(base, d, t))
        for t in SIDE_TIMES
        for d in SIDES
    ]


def per_direction(base: Params, kind: str, overrides: Sequence[str] = ()) -> dict[str, Point]:
    """``kind``'s points at 1.95 s toward each of :data:`DIRECTIONS`, keyed ``"kind deg"``."""
    return {f"{kind} {d:g}": point(base, kind, d, PUSH_TIME, overrides) for d in DIRECTIONS}


def study_gamma(base: Params) -> list[Row]:
    """4. Footstep weight γ: adaptive tolerance beside the fixed one with the base parameters."""
    return [
        Row(
            {"gamma": float(g)},
            {
                **per_direction(base, "adaptive", [f"weights.footstep={g}"]),
                **per_direction(base, "fixed"),
            },
        )
        for g in GAMMAS
    ]


def study_swing_speed(base: Params) -> list[Row]:
    """5. Swing-speed limit (30) on the next footstep only, or on every footstep of the horizon."""
    return [
        Row({"swing_speed": s}, per_direction(base, "adaptive", [f"footsteps.swing_speed={s}"]))
        for s in SWING_SPEEDS
    ]


def study_com_reference(base: Params) -> list[Row]:
    """6. CoM of the footstep cost: the reference (18) or the actual one (17)."""
    return [
        Row({"com_reference": c},
            {"adaptive": point(base, "adaptive", 90.0, PUSH_TIME, [f"footsteps.com_reference={c}"])})
        for c in COM_REFERENCES
    ]  # fmt: skip


def study_swing_limit(base: Params) -> list[Row]:
    """7. Swing-foot speed limit of (30), both schemes, 90°."""
    return [
        Row({"max_swing_speed": lim}, pair(base, 90.0, PUSH_TIME, [f"robot.max_swing_speed={lim}"]))
        for lim in SWING_LIMITS
    ]


def study_step_timing(base: Params) -> list[Row]:
    """8. Fixed, adaptive, adaptive with step timing; both sides, lateral and diagonal."""
    return [
        Row(
            {"push_time_s": t, "direction_deg": d},
            {k: point(base, k, d, t) for k in TIMING_KINDS},
        )
        for d in TIMING_DIRECTIONS
        for t in TIMING_TIMES
    ]


STUDIES: dict[str, Callable[[Params], list[Row]]] = {
    "defaults": study_defaults,
    "push_time": study_push_time,
    "push_side": study_push_side,
    "gamma": study_gamma,
    "swing_speed": study_swing_speed,
    "com_reference": study_com_reference,
    "swing_limit": study_swing_limit,
    "step_timing": study_step_timing,
}
QUICK = ("defaults",)


def unperturbed_deviations(base: Params, gamma: float) -> dict[str, float]:
    """Footstep deviations [m] of the unperturbed adaptive walk with ``weights.footstep = gamma``:
    max over the walking steps j of ‖F_j − F_j^ref‖, and the mean of their inward components."""
    s = run_scenario(base.with_overrides({"weights.footstep": gamma}), "walk", "adaptive").summary
    return {k: s[k] for k in ("max_footstep_deviation_m", "mean_inward_deviation_m")}


def measurement(row: dict, gravity: float) -> dict:
    """A point's result with the ball's mass ratio r = Δv / (v_b − Δv) and whether the
    bisection reached DV_MAX (then Δv is only a lower bound)."""
    dv = row["max_dv_mps"]
    return {**row, "mass_ratio": mass_ratio_of_dv(dv, gravity), "hit_dv_max": dv >= DV_MAX}


def run_studies(
    base: Params,
    out: Path,
    names: Iterable[str] = tuple(STUDIES),
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Path]:
    """Run the studies ``names`` (keys of :data:`STUDIES`) from ``base`` and write in ``out``
    ``results.json`` (every measurement), ``results.md`` (the tables) and the figures of the
    studies that ran (push_time: :data:`FIGURE_TIME`, gamma: :data:`FIGURE_GAMMA`).

    Args:
        workers: local processes (default: the number of cores; 1 runs in this process).

    Returns the paths written.
    """
    names = list(names)
    for n in names:
        if n not in STUDIES:
            raise UnknownNameError("study", n, list(STUDIES))
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")
    say = progress or (lambda m: None)
    started = time.perf_counter()
    rows = {n: STUDIES[n](base) for n in names}
    points = [p for n in names for r in rows[n] for p in r.cells.values()]
    out.mkdir(parents=True, exist_ok=True)
    points_file = out / "studies_points.jsonl"
    code, plain = code_version(), base.to_dict()
    resumed = len({point_key(p, plain, code) for p in points} & set(load_done(points_file)))
    measured = run_points(points, base, points_file, workers, progress=say)
    done = dict(zip(points, measured, strict=True))  # points are frozen: their own keys
    g = base.robot.gravity
    results: dict[str, list[dict]] = {
        n: [
            {**r.setting, **{c: measurement(done[p], g) for c, p in r.cells.items()}}
            for r in rows[n]
        ]
        for n in names
    }
    for r in results.get("gamma", []):
        say(f"unperturbed adaptive walk, gamma = {r['gamma']:g}")
        r["unperturbed"] = unperturbed_deviations(base, r["gamma"])
    meta = {
        "total_wall_s": time.perf_counter() - started,
        "distinct_bisections": len(done),
        "resumed_bisections": resumed,
        "studies": names,
        "workers": workers or os.cpu_count(),
        "dv_max_mps": DV_MAX,
        "tol_mps": TOL,
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "parameters": base.to_dict(),
    }
    json_path, md_path = out / "results.json", out / "results.md"
    json_path.write_text(json.dumps({"meta": meta, "studies": results}, indent=2) + "\n")
    md_path.write_text(markdown(results, list(done.values()), meta, base))
    written = [json_path, md_path]
    if "push_time" in results:
        written.append(plot_push_time(results["push_time"], base, out / FIGURE_TIME))
    if "gamma" in results:
        written.append(plot_gamma(results["gamma"], out / FIGURE_GAMMA))
    return written


# --- gait phases ---------------------------------------------------------------------------------


def single_support_at(timing: GaitTiming, t: float) -> int | None:
    """The single support q (on footstep F_q) during the sampling interval holding t [s], or
    None in a double support."""
    support = timing.interval_support(math.floor(t / timing.T + 1e-9))
    return None if support.is_double else support.footsteps[0]


def single_support_window(timing: GaitTiming, q: int) -> tuple[float, float]:
    """Start and end [s] of single support q >= 1."""
    start = timing.single_support_start(q)
    return start * timing.T, (start + timing.n_single) * timing.T


def support_foot(q: int) -> str:
    """The foot on the ground in single support q: F_0, F_2, … are right feet, F_1, F_3, … left."""
    return "right" if q % 2 == 0 else "left"


# --- markdown ------------------------------------------------------------------------------------


def num(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}f}"


def ratio(adaptive: dict, fixed: dict) -> str:
    """Δv_adaptive / Δv_fixed."""
    return f"{adaptive['max_dv_mps'] / fixed['max_dv_mps']:.3f}"


def table(header: Sequence[str], body: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in body]


def marked(base: Params, override: str, label: str) -> str:
    """``label``, marked as the default when ``override`` leaves ``base`` unchanged."""
    default = base.with_overrides(dict([parse_override(override)])) == base
    return f"{label} (default)" if default else label


def md_header(measured: list[dict], meta: dict[str, Any]) -> list[str]:
    """Title, machine, and the method: resolution, bisections at DV_MAX, fall reasons."""
    halvings = math.ceil(math.log2(DV_MAX / TOL))  # DV_MAX / 2^halvings <= TOL
    step = DV_MAX / 2**halvings  # m/s, the resolution: results are multiples of it
    bisections = [m for m in measured if "fall_reason_above" in m]  # not the viability LPs
    hits = sum(m["max_dv_mps"] >= DV_MAX for m in bisections)
    reasons = Counter(str(m["fall_reason_above"]) for m in bisections if m["max_dv_mps"] < DV_MAX)
    reason_text = ", ".join(f"`{r}` ({n})" for r, n in reasons.most_common())
    hit_text = (
        "No bisection reached dv_max."
        if hits == 0
        else f"{hits} bisections reached dv_max (their value is a lower bound)."
    )
    resumed = (
        f", {meta['resumed_bisections']} read back from studies_points.jsonl"
        if meta["resumed_bisections"]
        else ""
    )
    return [
        "# walkopt push-tolerance studies",
        "",
        f"Machine: nproc = {meta['nproc']}, {meta['platform']}, Python {meta['python']}, "
        f"workers = {meta['workers']}. Total wall time: **{meta['total_wall_s']:.1f} s** "
        f"({meta['distinct_bisections']} distinct bisections{resumed}; studies: "
        f"{', '.join(meta['studies'])}).",
        "",
        f"Method: `walkopt.analysis.push_tolerance.push_tolerance` with dv_max = {DV_MAX} m/s, "
        f"tol = {TOL} m/s, so each bisection has {halvings + 1} runs and the result is a multiple "
        f"of {DV_MAX}/{2**halvings} = {step:.5f} m/s (the last recovered value, so it sits up to "
        f"{step:.4f} m/s below the true limit). Differences of one step are at the resolution "
        f"limit. {hit_text} Fall reason of the smallest failing push, by bisection: {reason_text}.",
    ]


def md_defaults(rows: list[dict]) -> list[str]:
    header = ["direction [deg]", "fixed max dv [m/s]", "fixed mass ratio",
              "adaptive max dv [m/s]", "adaptive mass ratio", "ratio adaptive/fixed"]  # fmt: skip
    body = [
        [
            f"{r['direction_deg']:g}",
            num(r["fixed"]["max_dv_mps"]),
            num(r["fixed"]["mass_ratio"]),
            num(r["adaptive"]["max_dv_mps"]),
            num(r["adaptive"]["mass_ratio"]),
            ratio(r["adaptive"], r["fixed"]),
        ]  # fmt: skip
        for r in rows
    ]
    return [f"## 1. Defaults (push time {PUSH_TIME} s)", "", *table(header, body)]


def phase_label(timing: GaitTiming, t: float) -> str:
    q = single_support_at(timing, t)
    return "double support" if q is None else f"SS{q} ({support_foot(q)} support)"


def md_push_time(rows: list[dict], timing: GaitTiming) -> list[str]:
    qs = sorted({q for r in rows if (q := single_support_at(timing, r["push_time_s"])) is not None})
    windows = "; ".join(
        "SS{} = [{:.1f}, {:.1f}] s on the {} foot".format(
            q, *single_support_window(timing, q), support_foot(q)
        )
        for q in qs
    )
    header = ["push time [s]", "phase", "fixed max dv [m/s]", "adaptive max dv [m/s]",
              "ratio adaptive/fixed", "fixed fall", "adaptive fall"]  # fmt: skip
    body = [
        [
            f"{r['push_time_s']:.2f}",
            phase_label(timing, r["push_time_s"]),
            num(r["fixed"]["max_dv_mps"]),
            num(r["adaptive"]["max_dv_mps"]),
            ratio(r["adaptive"], r["fixed"]),
            str(r["fixed"]["fall_reason_above"]),
            str(r["adaptive"]["fall_reason_above"]),
        ]  # fmt: skip
        for r in rows
    ]
    return ["## 2. Push time (direction 90 = left)", "", windows + ".", "", *table(header, body)]


def md_push_side(rows: list[dict], timing: GaitTiming) -> list[str]:
    header = ["push time [s]", "support foot", "direction [deg]", "fixed max dv [m/s]",
              "adaptive max dv [m/s]", "ratio adaptive/fixed"]  # fmt: skip
    body = []
    for r in rows:
        q = single_support_at(timing, r["push_time_s"])
        support = "double support" if q is None else f"{support_foot(q)} (SS{q})"
        body.append(
            [
                f"{r['push_time_s']:.2f}",
                support,
                f"{r['direction_deg']:g} ({SIDES[r['direction_deg']]})",
                num(r["fixed"]["max_dv_mps"]),
                num(r["adaptive"]["max_dv_mps"]),
                ratio(r["adaptive"], r["fixed"]),
            ]  # fmt: skip
        )
    return ["## 3. Push side", "", *table(header, body)]


def md_gamma(rows: list[dict], base: Params) -> list[str]:
    header = ["gamma"]
    for d in DIRECTIONS:
        header += [f"adaptive dir {d:g} [m/s]", f"ratio {d:g}"]
    header += ["unperturbed max footstep deviation [m]", "unperturbed mean inward deviation [m]"]
    body = []
    for r in rows:
        cells = [marked(base, f"weights.footstep={r['gamma']}", f"{r['gamma']:.0e}")]
        for d in DIRECTIONS:
            a, f = r[f"adaptive {d:g}"], r[f"fixed {d:g}"]
            cells += [num(a["max_dv_mps"]), ratio(a, f)]
        u = r["unperturbed"]
        cells += [num(u["max_footstep_deviation_m"], 5), num(u["mean_inward_deviation_m"], 5)]
        body.append(cells)
    fixed_text = ", ".join(
        f"dir {d:g} = {num(rows[0][f'fixed {d:g}']['max_dv_mps'])} m/s" for d in DIRECTIONS
    )
    return [
        f"## 4. Footstep weight gamma (weights.footstep), push time {PUSH_TIME} s",
        "",
        f"Fixed scheme (base parameters; ratios are adaptive/fixed): {fixed_text}.",
        "",
        *table(header, body),
    ]


def md_swing_speed(rows: list[dict], base: Params) -> list[str]:
    header = ["swing_speed"] + [f"dir {d:g} [m/s]" for d in DIRECTIONS]
    body = [
        [marked(base, f"footsteps.swing_speed={r['swing_speed']}", r["swing_speed"])]
        + [num(r[f"adaptive {d:g}"]["max_dv_mps"]) for d in DIRECTIONS]
        for r in rows
    ]
    title = f"## 5. Swing-speed interpretation (footsteps.swing_speed), adaptive, {PUSH_TIME} s"
    return [title, "", *table(header, body)]


def md_com_reference(rows: list[dict], base: Params) -> list[str]:
    header = ["com_reference", "max dv [m/s]", "mass ratio"]
    body = [
        [
            marked(base, f"footsteps.com_reference={r['com_reference']}", r["com_reference"]),
            num(r["adaptive"]["max_dv_mps"]),
            num(r["adaptive"]["mass_ratio"]),
        ]  # fmt: skip
        for r in rows
    ]
    title = f"## 6. CoM reference (footsteps.com_reference), adaptive, dir 90, {PUSH_TIME} s"
    return [title, "", *table(header, body)]


def md_swing_limit(rows: list[dict], base: Params) -> list[str]:
    header = ["max_swing_speed [fwd, lat] m/s", "fixed max dv [m/s]", "adaptive max dv [m/s]",
              "ratio adaptive/fixed"]  # fmt: skip
    body = [
        [
            marked(base, f"robot.max_swing_speed={r['max_swing_speed']}", r["max_swing_speed"]),
            num(r["fixed"]["max_dv_mps"]),
            num(r["adaptive"]["max_dv_mps"]),
            ratio(r["adaptive"], r["fixed"]),
        ]  # fmt: skip
        for r in rows
    ]
    title = (
        f"## 7. Swing-speed limit robot.max_swing_speed (sensitivity only), dir 90, {PUSH_TIME} s"
    )
    return [title, "", *table(header, body)]


def md_step_timing(rows: list[dict], timing: GaitTiming) -> list[str]:
    header = ["direction [deg]", "push time [s]", "phase", "fixed [m/s]", "adaptive [m/s]",
              "adaptive + timing [m/s]", "adaptive/fixed", "adaptive + timing/fixed",
              "adaptive + timing fall", "LP bound with timing [m/s]", "% of bound"]  # fmt: skip
    body = [
        [
            f"{r['direction_deg']:g} ({TIMING_DIRECTIONS[r['direction_deg']]})",
            f"{r['push_time_s']:.2f}",
            phase_label(timing, r["push_time_s"]),
            num(r["fixed"]["max_dv_mps"]),
            num(r["adaptive"]["max_dv_mps"]),
            num(r["timing"]["max_dv_mps"]),
            ratio(r["adaptive"], r["fixed"]),
            ratio(r["timing"], r["fixed"]),
            str(r["timing"]["fall_reason_above"]),
            num(r["bound-timing"]["max_dv_mps"]),
            f"{100 * r['timing']['max_dv_mps'] / r['bound-timing']['max_dv_mps']:.1f}",
        ]  # fmt: skip
        for r in rows
    ]
    return ["## 8. Step timing (gait.step_timing = adaptive)", "", *table(header, body)]


def markdown(
    results: dict[str, list[dict]], measured: list[dict], meta: dict[str, Any], base: Params
) -> str:
    """results.md: the header, then one section per study that ran, in :data:`STUDIES` order."""
    timing = GaitTiming.from_params(base.gait)
    tables: dict[str, Callable[[list[dict]], list[str]]] = {
        "defaults": md_defaults,
        "push_time": lambda rows: md_push_time(rows, timing),
        "push_side": lambda rows: md_push_side(rows, timing),
        "gamma": lambda rows: md_gamma(rows, base),
        "swing_speed": lambda rows: md_swing_speed(rows, base),
        "com_reference": lambda rows: md_com_reference(rows, base),
        "swing_limit": lambda rows: md_swing_limit(rows, base),
        "step_timing": lambda rows: md_step_timing(rows, timing),
    }
    sections = [md_header(measured, meta)]
    sections += [tables[n](results[n]) for n in STUDIES if n in results]
    return "\n\n".join("\n".join(s) for s in sections) + "\n"


# --- figures -------------------------------------------------------------------------------------


def plot_push_time(rows: list[dict], base: Params, path: Path) -> Path:
    """Study 2: both schemes' tolerance against push time, single supports shaded."""
    timing = GaitTiming.from_params(base.gait)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    by_phase: dict[int | None, list[dict]] = {}
    for r in rows:
        by_phase.setdefault(single_support_at(timing, r["push_time_s"]), []).append(r)
    for i, q in enumerate(q for q in by_phase if q is not None):
        a, b = single_support_window(timing, q)
        ax.axvspan(
            a, b, alpha=0.12, color=f"C{2 + i}", label=f"SS{q} ({support_foot(q)} foot support)"
        )
    for i, phase_rows in enumerate(by_phase.values()):
        times = [r["push_time_s"] for r in phase_rows]
        for mode, marker, color in (("fixed", "o-", "C0"), ("adaptive", "s-", "C1")):
            dv = [r[mode]["max_dv_mps"] for r in phase_rows]
            ax.plot(times, dv, marker, color=color, label=mode if i == 0 else None)
    ax.set_xlabel("push time [s]")
    ax.set_ylabel("max recovered dv [m/s]")
    ax.set_title("Push tolerance vs push time, direction 90 deg (left)")
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_gamma(rows: list[dict], path: Path) -> Path:
    """Study 4: adaptive tolerance (fixed as reference lines) and unperturbed deviation vs γ."""
    gammas = [r["gamma"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for i, d in enumerate(DIRECTIONS):
        dv = [r[f"adaptive {d:g}"]["max_dv_mps"] for r in rows]
        ax1.semilogx(gammas, dv, "s-", color=f"C{i}", label=f"adaptive, {d:g} deg")
        fixed = rows[0][f"fixed {d:g}"]["max_dv_mps"]
        ax1.axhline(fixed, color=f"C{i}", ls="--", label=f"fixed, {d:g} deg")
    ax1.set_xlabel(GAMMA_LABEL)
    ax1.set_ylabel("max recovered dv [m/s]")
    ax1.set_title(f"Push tolerance vs gamma (push at {PUSH_TIME} s)")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    for key, label in (
        ("max_footstep_deviation_m", "max footstep deviation"),
        ("mean_inward_deviation_m", "mean inward deviation"),
    ):
        ax2.loglog(gammas, [r["unperturbed"][key] for r in rows], "o-", label=label)
    ax2.set_xlabel(GAMMA_LABEL)
    ax2.set_ylabel("unperturbed footstep deviation [m]")
    ax2.set_title("Unperturbed adaptive walk: footstep deviation")
    ax2.grid(alpha=0.3, which="both")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
