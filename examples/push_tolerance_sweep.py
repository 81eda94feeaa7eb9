"""Push-tolerance sweeps: how large a push the fixed and the adaptive footstep schemes recover from.

The push tolerance of a controller is the largest instantaneous CoM velocity change ``dv`` [m/s]
after which the walk does not fall, found by :func:`walkopt.analysis.push_tolerance.push_tolerance` (bisection
on [0, 1.5] m/s to 0.005 m/s, 10 closed-loop runs per bisection). It is also given as the mass
ratio of the ball that would cause it. The studies, all with the default parameters except the
one varied, and the push at 1.95 s (middle of the second single support) unless varied:

1. defaults: fixed vs adaptive footsteps, push directions 90 deg (left) and 135 deg (left and
   backward);
2. push time: direction 90 deg, push at 1.65 ... 2.25 s and 2.45 ... 3.05 s (every 0.1 s), i.e.
   across the second and the third single supports, both schemes;
3. push side: directions 90 deg and 270 deg (right) at 1.95 s and 2.75 s, both schemes;
4. footstep weight gamma (``weights.footstep``) in 1e4 ... 1e7: adaptive tolerance for 90 and
   135 deg, and the footstep deviation of the unperturbed adaptive walk (max and mean inward);
5. ``footsteps.swing_speed`` = next vs all (adaptive, 90 and 135 deg);
6. ``footsteps.com_reference`` = reference vs actual (adaptive, 90 deg);
7. ``robot.max_swing_speed`` = [0.43, 0.14] (default), [0.43, 0.28], [0.86, 0.28] m/s, both
   schemes, 90 deg.

A bisection result is the last recovered ``dv``, a multiple of 1.5/512 = 0.0029 m/s that sits up
to one such step below the true limit: differences of one step are at the resolution limit.
Identical (parameters, direction, push time) bisections are run once and reused across studies.

Run (the full set takes about a minute on two cores; ``--quick`` runs study 1 only):

    python examples/push_tolerance_sweep.py [--out DIR] [--quick]

Progress goes to stderr, one line per bisection. Written into ``--out`` (default ``out/sweeps``):
``results.json`` (every measurement), ``results.md`` (the tables), and, without ``--quick``,
``tolerance_vs_push_time.png`` (study 2) and ``tolerance_vs_gamma.png`` (study 4).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from walkopt.analysis.push_tolerance import push_tolerance  # noqa: E402
from walkopt.config import GaitParams, Params, load_params  # noqa: E402
from walkopt.simulation.closed_loop import simulate  # noqa: E402
from walkopt.simulation.metrics import summarize  # noqa: E402
from walkopt.simulation.scenarios import with_mode  # noqa: E402

DV_MAX = 1.5  # m/s, upper end of the bisection (push_tolerance's default)
TOL = 0.005  # m/s, bisection stops when the bracket is narrower (push_tolerance's default)
MODES = ("fixed", "adaptive")
PUSH_TIME = 1.95  # s, the middle of the second single support (push.time default)
DIRECTIONS = (90.0, 135.0)  # deg: left, left and backward
PUSH_TIMES = tuple(round(1.65 + 0.1 * i, 2) for i in range(7)) + tuple(
    round(2.45 + 0.1 * i, 2) for i in range(7)
)
SIDE_TIMES = (1.95, 2.75)  # s, middle of the second and of the third single support
SIDES = (90.0, 270.0)  # deg: left, right
GAMMAS = ("1e4", "1e5", "3e5", "1e6", "1e7")
SWING_SPEEDS = ("next", "all")
COM_REFERENCES = ("reference", "actual")
SWING_LIMITS = ("[0.43,0.14]", "[0.43,0.28]", "[0.86,0.28]")
GAMMA_LABEL = "footstep weight gamma = weights.footstep (jerk weight = 1)"

DEFAULTS = {
    "weights.footstep": "1e6",
    "footsteps.swing_speed": "next",
    "footsteps.com_reference": "reference",
    "robot.max_swing_speed": "[0.43,0.14]",
}


@dataclass(frozen=True)
class Measurement:
    """One push-tolerance bisection (units: m/s, s, deg)."""

    overrides: tuple[str, ...]
    mode: str
    direction_deg: float
    push_time_s: float
    max_dv_mps: float
    mass_ratio: float
    first_fall_reason: str | None
    runs: int
    hit_dv_max: bool
    wall_s: float


class Sweep:
    """Runs bisections and unperturbed walks, caching bisections by (params, direction, time)."""

    def __init__(self) -> None:
        self.t0 = time.perf_counter()
        self.cache: dict[tuple[Params, float, float], Measurement] = {}

    def log(self, message: str) -> None:
        """One progress line on stderr, prefixed with the elapsed time."""
        print(f"[{time.perf_counter() - self.t0:7.1f} s] {message}", file=sys.stderr, flush=True)

    def tolerance(
        self, overrides: Sequence[str], mode: str, direction_deg: float, push_time: float
    ) -> Measurement:
        """Push tolerance of ``mode`` with ``overrides`` for one push direction and time."""
        params = with_mode(load_params(overrides=list(overrides)), mode)
        key = (params, float(direction_deg), round(push_time, 6))
        if key not in self.cache:
            self.cache[key] = self._bisect(params, tuple(overrides), direction_deg, push_time)
        return replace(self.cache[key], overrides=tuple(overrides))

    def _bisect(
        self, params: Params, overrides: tuple[str, ...], direction_deg: float, push_time: float
    ) -> Measurement:
        start = time.perf_counter()
        r = push_tolerance(params, direction_deg, push_time=push_time, dv_max=DV_MAX, tol=TOL)
        m = Measurement(
            overrides=overrides,
            mode=params.footsteps.mode,
            direction_deg=float(direction_deg),
            push_time_s=push_time,
            max_dv_mps=r.max_dv_mps,
            mass_ratio=r.mass_ratio,
            first_fall_reason=r.first_fall_reason,
            runs=r.runs,
            hit_dv_max=r.max_dv_mps >= DV_MAX,
            wall_s=time.perf_counter() - start,
        )
        self.log(
            f"{m.mode:8s} dir {direction_deg:5.1f} deg, push at {push_time:.2f} s"
            f"{' ' + ' '.join(overrides) if overrides else ''}: max dv {m.max_dv_mps:.4f} m/s, "
            f"fall {m.first_fall_reason}, {m.runs} runs, {m.wall_s:.1f} s"
        )
        return m

    def pair(
        self, overrides: Sequence[str], direction_deg: float, push_time: float
    ) -> dict[str, Measurement]:
        """Push tolerance of both schemes, keyed by mode."""
        return {mode: self.tolerance(overrides, mode, direction_deg, push_time) for mode in MODES}

    def unperturbed(self, overrides: Sequence[str]) -> dict[str, float]:
        """Footstep deviations [m] of the unperturbed adaptive walk with ``overrides``."""
        start = time.perf_counter()
        s = summarize(simulate(with_mode(load_params(overrides=list(overrides)), "adaptive")))
        out = {
            "max_footstep_deviation_m": s["max_footstep_deviation_m"],
            "mean_inward_deviation_m": s["mean_inward_deviation_m"],
        }
        self.log(
            f"unperturbed adaptive {' '.join(overrides)}: max footstep deviation "
            f"{out['max_footstep_deviation_m']:.5f} m, mean inward "
            f"{out['mean_inward_deviation_m']:.5f} m, {time.perf_counter() - start:.1f} s"
        )
        return out


# --- the studies ---------------------------------------------------------------------------------


def study_defaults(sweep: Sweep) -> list[dict[str, Any]]:
    """1. Both schemes with the default parameters, push at 1.95 s."""
    return [{"direction_deg": d, **sweep.pair([], d, PUSH_TIME)} for d in DIRECTIONS]


def study_push_time(sweep: Sweep) -> list[dict[str, Any]]:
    """2. Both schemes, direction 90 deg, push time varied."""
    return [{"push_time_s": t, **sweep.pair([], 90.0, t)} for t in PUSH_TIMES]


def study_push_side(sweep: Sweep) -> list[dict[str, Any]]:
    """3. Both schemes, push to the left and to the right, in two single supports."""
    return [
        {"push_time_s": t, "direction_deg": d, **sweep.pair([], d, t)}
        for t in SIDE_TIMES
        for d in SIDES
    ]


def study_gamma(sweep: Sweep) -> dict[str, Any]:
    """4. Footstep weight gamma: adaptive tolerance and unperturbed footstep deviation."""
    fixed = {str(d): sweep.tolerance([], "fixed", d, PUSH_TIME) for d in DIRECTIONS}
    rows = []
    for g in GAMMAS:
        ov = [f"weights.footstep={g}"]
        adaptive = {str(d): sweep.tolerance(ov, "adaptive", d, PUSH_TIME) for d in DIRECTIONS}
        rows.append({"gamma": float(g), "adaptive": adaptive, "unperturbed": sweep.unperturbed(ov)})
    return {"fixed": fixed, "rows": rows}


def study_swing_speed(sweep: Sweep) -> list[dict[str, Any]]:
    """5. Swing-speed limit (30) on the next footstep only or on every footstep of the horizon."""
    return [
        {
            "swing_speed": s,
            **{
                str(d): sweep.tolerance([f"footsteps.swing_speed={s}"], "adaptive", d, PUSH_TIME)
                for d in DIRECTIONS
            },
        }
        for s in SWING_SPEEDS
    ]


def study_com_reference(sweep: Sweep) -> list[dict[str, Any]]:
    """6. CoM used in the footstep cost: the reference (18) or the actual one (17)."""
    return [
        {
            "com_reference": c,
            "adaptive": sweep.tolerance(
                [f"footsteps.com_reference={c}"], "adaptive", 90.0, PUSH_TIME
            ),
        }
        for c in COM_REFERENCES
    ]


def study_swing_limit(sweep: Sweep) -> list[dict[str, Any]]:
    """7. Swing-foot speed limit robot.max_swing_speed, both schemes, direction 90 deg."""
    return [
        {"max_swing_speed": lim, **sweep.pair([f"robot.max_swing_speed={lim}"], 90.0, PUSH_TIME)}
        for lim in SWING_LIMITS
    ]


def run_studies(sweep: Sweep, quick: bool) -> dict[str, Any]:
    """All studies (only study 1 when ``quick``), keyed by name."""
    results: dict[str, Any] = {"defaults": study_defaults(sweep)}
    if quick:
        return results
    results["push_time"] = study_push_time(sweep)
    results["push_side"] = study_push_side(sweep)
    results["gamma"] = study_gamma(sweep)
    results["swing_speed"] = study_swing_speed(sweep)
    results["com_reference"] = study_com_reference(sweep)
    results["swing_limit"] = study_swing_limit(sweep)
    return results


# --- gait phases ---------------------------------------------------------------------------------


def single_support_window(gait: GaitParams, q: int) -> tuple[float, float]:
    """Start and end [s] of single support q >= 1."""
    start = gait.initial_double_support + (q - 1) * (gait.single_support + gait.double_support)
    return start, start + gait.single_support


def single_support_at(gait: GaitParams, t: float) -> int | None:
    """The single support q containing time t [s], or None in a double support."""
    cycle = gait.single_support + gait.double_support
    q = math.floor((t - gait.initial_double_support) / cycle + 1e-9) + 1
    if q < 1:
        return None
    start, end = single_support_window(gait, q)
    return q if start - 1e-9 <= t <= end + 1e-9 else None


def support_foot(q: int) -> str:
    """The foot on the ground in single support q (F_0 is right, F_1 left, steps alternate)."""
    return "right" if q % 2 == 0 else "left"


# --- markdown ------------------------------------------------------------------------------------


def num(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}f}"


def ratio(pair: dict[str, Measurement]) -> str:
    """adaptive / fixed tolerance."""
    return f"{pair['adaptive'].max_dv_mps / pair['fixed'].max_dv_mps:.3f}"


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def default_mark(name: str, value: str) -> str:
    return f"{value} (default)" if DEFAULTS.get(name) == value else value


def measurements(sweep: Sweep) -> list[Measurement]:
    return list(sweep.cache.values())


def md_header(sweep: Sweep, meta: dict[str, Any]) -> list[str]:
    """Title, machine, and the method with its resolution, dv_max hits and fall reasons."""
    steps = math.ceil(math.log2(DV_MAX / TOL))
    ms = measurements(sweep)
    hits = sum(m.hit_dv_max for m in ms)
    reasons = Counter(str(m.first_fall_reason) for m in ms if not m.hit_dv_max)
    reason_text = ", ".join(f"`{r}` ({n})" for r, n in reasons.most_common())
    hit_text = (
        "No bisection reached dv_max."
        if hits == 0
        else f"{hits} bisections reached dv_max (their value is a lower bound)."
    )
    return [
        "# walkopt push-tolerance sweeps",
        "",
        f"Machine: nproc = {meta['nproc']}, {meta['platform']}, Python {meta['python']}. "
        f"Total wall time: **{meta['total_wall_s']:.1f} s** "
        f"({meta['distinct_bisections']} distinct bisections"
        f"{', quick: study 1 only' if meta['quick'] else ''}).",
        "",
        f"Method: `walkopt.analysis.push_tolerance.push_tolerance` with dv_max = {DV_MAX} m/s, tol = {TOL} m/s, "
        f"so each bisection has {steps + 1} runs and the result is a multiple of "
        f"{DV_MAX}/{2**steps} = {DV_MAX / 2**steps:.5f} m/s (the last recovered value, so it sits "
        f"up to {DV_MAX / 2**steps:.4f} m/s below the true limit). Differences of one step are at "
        f"the resolution limit. {hit_text} Fall reason of the smallest failing push, by "
        f"bisection: {reason_text}.",
    ]


def md_defaults(rows: list[dict[str, Any]]) -> list[str]:
    header = [
        "direction [deg]",
        "fixed max dv [m/s]",
        "fixed mass ratio",
        "adaptive max dv [m/s]",
        "adaptive mass ratio",
        "ratio adaptive/fixed",
    ]
    body = [
        [
            f"{r['direction_deg']:g}",
            num(r["fixed"].max_dv_mps),
            num(r["fixed"].mass_ratio),
            num(r["adaptive"].max_dv_mps),
            num(r["adaptive"].mass_ratio),
            ratio(r),
        ]
        for r in rows
    ]
    return [f"## 1. Defaults (push time {PUSH_TIME} s)", "", *table(header, body)]


def phase_label(gait: GaitParams, t: float) -> str:
    q = single_support_at(gait, t)
    return "double support" if q is None else f"SS{q} ({support_foot(q)} support)"


def md_push_time(rows: list[dict[str, Any]], gait: GaitParams) -> list[str]:
    qs = sorted({q for r in rows if (q := single_support_at(gait, r["push_time_s"])) is not None})
    windows = "; ".join(
        "SS{} = [{:.1f}, {:.1f}] s on the {} foot".format(
            q, *single_support_window(gait, q), support_foot(q)
        )
        for q in qs
    )
    header = [
        "push time [s]",
        "phase",
        "fixed max dv [m/s]",
        "adaptive max dv [m/s]",
        "ratio adaptive/fixed",
        "fixed fall",
        "adaptive fall",
    ]
    body = [
        [
            f"{r['push_time_s']:.2f}",
            phase_label(gait, r["push_time_s"]),
            num(r["fixed"].max_dv_mps),
            num(r["adaptive"].max_dv_mps),
            ratio(r),
            str(r["fixed"].first_fall_reason),
            str(r["adaptive"].first_fall_reason),
        ]
        for r in rows
    ]
    return ["## 2. Push time (direction 90 = left)", "", windows + ".", "", *table(header, body)]


def md_push_side(rows: list[dict[str, Any]], gait: GaitParams) -> list[str]:
    header = [
        "push time [s]",
        "support foot",
        "direction [deg]",
        "fixed max dv [m/s]",
        "adaptive max dv [m/s]",
        "ratio adaptive/fixed",
    ]
    body = []
    for r in rows:
        q = single_support_at(gait, r["push_time_s"])
        support = "double support" if q is None else f"{support_foot(q)} (SS{q})"
        side = {90.0: "left", 270.0: "right"}.get(r["direction_deg"], "")
        body.append(
            [
                f"{r['push_time_s']:.2f}",
                support,
                f"{r['direction_deg']:g} ({side})",
                num(r["fixed"].max_dv_mps),
                num(r["adaptive"].max_dv_mps),
                ratio(r),
            ]
        )
    return ["## 3. Push side", "", *table(header, body)]


def md_gamma(study: dict[str, Any]) -> list[str]:
    fixed = study["fixed"]
    header = ["gamma"]
    for d in DIRECTIONS:
        header += [f"adaptive dir {d:g} [m/s]", f"ratio {d:g}"]
    header += ["unperturbed max footstep deviation [m]", "unperturbed mean inward deviation [m]"]
    body = []
    for r in study["rows"]:
        cells = [f"{r['gamma']:.0e}" + (" (default)" if r["gamma"] == 1e6 else "")]
        for d in DIRECTIONS:
            ad = r["adaptive"][str(d)]
            cells += [num(ad.max_dv_mps), f"{ad.max_dv_mps / fixed[str(d)].max_dv_mps:.3f}"]
        u = r["unperturbed"]
        cells += [num(u["max_footstep_deviation_m"], 5), num(u["mean_inward_deviation_m"], 5)]
        body.append(cells)
    fixed_text = ", ".join(f"dir {d:g} = {num(fixed[str(d)].max_dv_mps)} m/s" for d in DIRECTIONS)
    return [
        f"## 4. Footstep weight gamma (weights.footstep), push time {PUSH_TIME} s",
        "",
        f"Fixed scheme (default parameters; ratios are adaptive/fixed): {fixed_text}.",
        "",
        *table(header, body),
    ]


def md_swing_speed(rows: list[dict[str, Any]]) -> list[str]:
    header = ["swing_speed"] + [f"dir {d:g} [m/s]" for d in DIRECTIONS]
    body = [
        [default_mark("footsteps.swing_speed", r["swing_speed"])]
        + [num(r[str(d)].max_dv_mps) for d in DIRECTIONS]
        for r in rows
    ]
    title = f"## 5. Swing-speed interpretation (footsteps.swing_speed), adaptive, {PUSH_TIME} s"
    return [title, "", *table(header, body)]


def md_com_reference(rows: list[dict[str, Any]]) -> list[str]:
    header = ["com_reference", "max dv [m/s]", "mass ratio"]
    body = [
        [
            default_mark("footsteps.com_reference", r["com_reference"]),
            num(r["adaptive"].max_dv_mps),
            num(r["adaptive"].mass_ratio),
        ]
        for r in rows
    ]
    title = f"## 6. CoM reference (footsteps.com_reference), adaptive, dir 90, {PUSH_TIME} s"
    return [title, "", *table(header, body)]


def md_swing_limit(rows: list[dict[str, Any]]) -> list[str]:
    header = [
        "max_swing_speed [fwd, lat] m/s",
        "fixed max dv [m/s]",
        "adaptive max dv [m/s]",
        "ratio adaptive/fixed",
    ]
    body = [
        [
            default_mark("robot.max_swing_speed", r["max_swing_speed"]),
            num(r["fixed"].max_dv_mps),
            num(r["adaptive"].max_dv_mps),
            ratio(r),
        ]
        for r in rows
    ]
    title = (
        f"## 7. Swing-speed limit robot.max_swing_speed (sensitivity only), dir 90, {PUSH_TIME} s"
    )
    return [title, "", *table(header, body)]


def markdown(results: dict[str, Any], sweep: Sweep, meta: dict[str, Any], gait: GaitParams) -> str:
    """results.md: the header, then one section per study that was run."""
    sections = [md_header(sweep, meta), md_defaults(results["defaults"])]
    if "push_time" in results:
        sections += [
            md_push_time(results["push_time"], gait),
            md_push_side(results["push_side"], gait),
            md_gamma(results["gamma"]),
            md_swing_speed(results["swing_speed"]),
            md_com_reference(results["com_reference"]),
            md_swing_limit(results["swing_limit"]),
        ]
    return "\n\n".join("\n".join(s) for s in sections) + "\n"


# --- figures -------------------------------------------------------------------------------------


def plot_push_time(rows: list[dict[str, Any]], gait: GaitParams, path: Path) -> Path:
    """Study 2: tolerance of both schemes against push time, single supports shaded."""
    fig, ax = plt.subplots(figsize=(8, 4.5))
    by_phase: dict[int | None, list[dict[str, Any]]] = {}
    for r in rows:
        by_phase.setdefault(single_support_at(gait, r["push_time_s"]), []).append(r)
    for i, q in enumerate(q for q in by_phase if q is not None):
        a, b = single_support_window(gait, q)
        label = f"SS{q} ({support_foot(q)} foot support)"
        ax.axvspan(a, b, alpha=0.12, color=f"C{2 + i}", label=label)
    for i, phase_rows in enumerate(by_phase.values()):
        times = [r["push_time_s"] for r in phase_rows]
        for mode, marker, color in (("fixed", "o-", "C0"), ("adaptive", "s-", "C1")):
            dv = [r[mode].max_dv_mps for r in phase_rows]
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


def plot_gamma(study: dict[str, Any], path: Path) -> Path:
    """Study 4: adaptive tolerance (fixed as reference lines) and unperturbed deviation vs gamma."""
    rows = study["rows"]
    gammas = [r["gamma"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for i, d in enumerate(DIRECTIONS):
        dv = [r["adaptive"][str(d)].max_dv_mps for r in rows]
        ax1.semilogx(gammas, dv, "s-", color=f"C{i}", label=f"adaptive, {d:g} deg")
        fixed = study["fixed"][str(d)].max_dv_mps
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


# --- output --------------------------------------------------------------------------------------


def to_json(value: Any) -> Any:
    """``value`` with every Measurement turned into a plain dict."""
    if isinstance(value, Measurement):
        return asdict(value)
    if isinstance(value, dict):
        return {k: to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_json(v) for v in value]
    return value


def metadata(sweep: Sweep, quick: bool) -> dict[str, Any]:
    return {
        "total_wall_s": time.perf_counter() - sweep.t0,
        "distinct_bisections": len(sweep.cache),
        "quick": quick,
        "dv_max_mps": DV_MAX,
        "tol_mps": TOL,
        "nproc": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


def write_outputs(results: dict[str, Any], sweep: Sweep, quick: bool, out: Path) -> list[Path]:
    """results.json, results.md and (unless quick) the two figures; returns the paths."""
    gait = load_params().gait
    meta = metadata(sweep, quick)
    json_path, md_path = out / "results.json", out / "results.md"
    json_path.write_text(json.dumps(to_json({"meta": meta, **results}), indent=2) + "\n")
    md_path.write_text(markdown(results, sweep, meta, gait))
    paths = [json_path, md_path]
    if not quick:
        paths.append(plot_push_time(results["push_time"], gait, out / "tolerance_vs_push_time.png"))
        paths.append(plot_gamma(results["gamma"], out / "tolerance_vs_gamma.png"))
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/sweeps", help="output folder (default out/sweeps)")
    parser.add_argument("--quick", action="store_true", help="run study 1 (defaults) only")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sweep = Sweep()
    results = run_studies(sweep, args.quick)
    for path in write_outputs(results, sweep, args.quick, out):
        print(f"wrote {path}")
    sweep.log(f"done, {len(sweep.cache)} distinct bisections")


if __name__ == "__main__":
    main()
