"""Closed-loop speed: ticks per second of the three loops on one core, and the wall time of a map.

- ``python + casadi``: :func:`~walkopt.simulation.closed_loop.simulate` with the linear MPC solved
  by qpOASES through CasADi (the default parameters);
- ``python + c``: the same Python loop with ``solver.backend = c`` (the generated C MPC per tick);
- ``fast``: :class:`~walkopt.simulation.fast_loop.FastLoop`, the whole run in C, recorded and
  returned as the same :class:`SimulationResult`; ``fast, judged`` the runs a bisection makes (the
  fall judgement in C, stopped at the first fall, resumed from the run before the push).

Each loop runs the paper's scenarios (:data:`~walkopt.simulation.scenarios.PAPER_SCENARIOS`)
``repeats`` times in this process pinned to one core; a loop's figure is its total ticks over its
best total time. The largest differences of the fast loop from the two Python loops are reported
beside (it equals ``python + c`` bit for bit where numpy's products round as its C does).

:func:`run_map_bench` times ``walkopt map`` (:func:`~walkopt.analysis.push_map.run_map`) on the
default grid (16 directions × 8 push times) with the controllers and bounds given, and splits the
time between the kinds: the controllers' bisection runs and the bounds' LPs.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace

import numpy as np

from walkopt.analysis.push_map import cycle_push_times, run_map
from walkopt.analysis.push_tolerance import DV_MAX, TOL
from walkopt.config import Params
from walkopt.controllers import CMPC, WalkingMPC
from walkopt.exceptions import ConfigError
from walkopt.simulation.closed_loop import SimulationResult, simulate
from walkopt.simulation.fast_loop import FastLoop, fast_loop_unsupported
from walkopt.simulation.metrics import judge_fall, sole_distances
from walkopt.simulation.push import Push
from walkopt.simulation.scenarios import PAPER_SCENARIOS, get_scenario, scenario_push

LOOP_NAMES = ("python + casadi", "python + c", "fast", "fast, judged")
COMPARED = ("states", "jerks", "footsteps", "fine_com")


@contextlib.contextmanager
def pinned(core: int | None) -> Iterator[None]:
    """This process on ``core`` only (None: as it is) for the duration."""
    if core is None:
        yield
        return
    before = os.sched_getaffinity(0)
    if core not in before:
        raise ConfigError("--core", core, f"one of this process's cores {sorted(before)}")
    os.sched_setaffinity(0, {core})
    try:
        yield
    finally:
        os.sched_setaffinity(0, before)


def _difference(a: SimulationResult, b: SimulationResult) -> float:
    """Largest absolute difference [m, m/s, ...] of two runs' trajectories and footsteps."""
    if a.ticks != b.ticks or len(a.footsteps) != len(b.footsteps):
        return float("inf")
    return max(float(np.max(np.abs(getattr(a, n) - getattr(b, n)))) for n in COMPARED)


def run_loop_bench(
    params: Params | None = None,
    repeats: int = 3,
    core: int | None = 1,
    scenarios: Sequence[str] = PAPER_SCENARIOS,
    progress: Callable[[str], None] = print,
) -> dict:
    """Ticks per second of each loop over ``scenarios`` (see the module doc), their ticks and
    best times, and the fast loop's largest differences from the Python loops."""
    params = params or Params()
    reason = fast_loop_unsupported(params)
    if reason is not None:
        raise ConfigError("bench loops", "fast", f"parameters the fast loop supports, not {reason}")
    p_c = replace(params, solver=replace(params.solver, backend="c"))
    mpc, mpc_c = WalkingMPC(params), CMPC(p_c)
    fast = FastLoop(p_c, mpc_c)
    pushes = [scenario_push(get_scenario(name), params) for name in scenarios]
    best = dict.fromkeys(LOOP_NAMES, float("inf"))
    ticks = dict.fromkeys(LOOP_NAMES, 0)
    diff_c, diff_casadi = 0.0, 0.0
    with pinned(core):
        for r in range(repeats):
            total = dict.fromkeys(LOOP_NAMES, 0.0)
            count = dict.fromkeys(LOOP_NAMES, 0)
            for push in pushes:
                runs = {}
                start = time.perf_counter()
                runs["python + casadi"] = simulate(params, push, mpc=mpc)
                total["python + casadi"] += time.perf_counter() - start
                start = time.perf_counter()
                runs["python + c"] = simulate(p_c, push, mpc=mpc_c)
                total["python + c"] += time.perf_counter() - start
                start = time.perf_counter()
                runs["fast"] = fast.simulate(push)
                total["fast"] += time.perf_counter() - start
                for n in ("python + casadi", "python + c", "fast"):
                    count[n] += runs[n].ticks
                if push is not None:  # a bisection's run: judged, from the copy before the push
                    fast.judge(push, runs["fast"])  # the copy is made once, outside the timing
                    start = time.perf_counter()
                    fast.judge(push, runs["fast"])
                    total["fast, judged"] += time.perf_counter() - start
                    count["fast, judged"] += fast.judged_ticks
                diff_c = max(diff_c, _difference(runs["fast"], runs["python + c"]))
                diff_casadi = max(diff_casadi, _difference(runs["fast"], runs["python + casadi"]))
            for n in LOOP_NAMES:
                if count[n] and total[n] < best[n]:
                    best[n], ticks[n] = total[n], count[n]
            rates = [f"{n} {count[n] / total[n]:,.0f} ticks/s" for n in LOOP_NAMES if count[n]]
            progress(f"  round {r + 1}/{repeats}: " + ", ".join(rates))
    return {
        "scenarios": list(scenarios),
        "core": core,
        "repeats": repeats,
        "loops": {
            n: {"ticks": ticks[n], "seconds": best[n], "ticks_per_s": ticks[n] / best[n]}
            for n in LOOP_NAMES
            if ticks[n]
        },
        "fast_max_diff_to_python_c": diff_c,
        "fast_max_diff_to_python_casadi": diff_casadi,
    }


BISECTIONS = ("fast, judged, from the copy before the push", "fast, judged, from the start",
              "fast, recorded, judge_fall in Python")  # fmt: skip


def run_bisection_bench(
    params: Params | None = None,
    directions: int = 16,
    core: int | None = 1,
    progress: Callable[[str], None] = print,
) -> dict:
    """The push tolerances of the adaptive scheme over a map grid (``directions`` × the push times
    of :func:`~walkopt.analysis.push_map.cycle_push_times`) by the same bisection, its runs made
    three ways (:data:`BISECTIONS`): seconds per bisection and per run of each, and whether the
    three agree on every tolerance."""
    params = params or Params()
    p_c = replace(params, solver=replace(params.solver, backend="c"))
    fast = FastLoop(p_c)
    unperturbed = fast.simulate()

    def fell(push: Push, how: str) -> bool:
        if how == BISECTIONS[0]:
            return fast.judge(push, unperturbed).fell
        if how == BISECTIONS[1]:
            return fast.judge(push, unperturbed, reuse=False).fell
        result = fast.simulate(push)
        return judge_fall(result, unperturbed, sole_distances(result)).fell

    points = [(360.0 * i / directions, t) for t in cycle_push_times(params)
              for i in range(directions)]  # fmt: skip
    out, values = {}, {}
    with pinned(core):
        for how in BISECTIONS:
            start, runs, found = time.perf_counter(), 0, []
            for direction, t in points:
                lo, hi = 0.0, DV_MAX
                runs += 1
                if fell(Push.from_direction(t, direction, hi), how):
                    while hi - lo > TOL:
                        mid = (lo + hi) / 2
                        runs += 1
                        if fell(Push.from_direction(t, direction, mid), how):
                            hi = mid
                        else:
                            lo = mid
                else:
                    lo = hi
                found.append(lo)
            seconds = time.perf_counter() - start
            values[how] = found
            out[how] = {"seconds": seconds, "runs": runs,
                        "ms_per_bisection": 1e3 * seconds / len(points),
                        "ms_per_run": 1e3 * seconds / runs}  # fmt: skip
            progress(f"  {how}: {1e3 * seconds / len(points):.2f} ms per bisection")
    same = all(values[h] == values[BISECTIONS[0]] for h in BISECTIONS)
    return {"points": len(points), "bisections": out, "identical_tolerances": same}


def bisection_table(result: dict) -> str:
    """Markdown: seconds per bisection and per run of each way of making the runs."""
    lines = [f"{result['points']} bisections (adaptive, the map's grid), identical tolerances: "
             f"{result['identical_tolerances']}", "",
             "| runs made by | ms per bisection | ms per run |", "|---|---|---|"]  # fmt: skip
    for how, r in result["bisections"].items():
        lines.append(f"| {how} | {r['ms_per_bisection']:.2f} | {r['ms_per_run']:.3f} |")
    return "\n".join(lines) + "\n"


def loop_table(result: dict) -> str:
    """Markdown: ticks per second of each loop, and the fast loop's differences."""
    lines = ["| loop | ticks | best time [s] | ticks/s |", "|---|---|---|---|"]
    for n, r in result["loops"].items():
        lines.append(f"| {n} | {r['ticks']} | {r['seconds']:.4f} | {r['ticks_per_s']:,.0f} |")
    lines.append(
        f"\nfast loop vs python + c: max difference {result['fast_max_diff_to_python_c']:.3g}; "
        f"vs python + casadi (qpOASES): {result['fast_max_diff_to_python_casadi']:.3g}"
    )
    return "\n".join(lines) + "\n"


def run_map_bench(
    params: Params | None = None,
    controllers: Sequence[str] = ("fixed", "adaptive", "relaxed"),
    workers: int = 2,
    directions: int = 16,
    push_times: Sequence[float] | None = None,
    loop: str = "auto",
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Wall time of the map (bounds included) and its split per kind: points, the seconds they
    took (summed over workers), the closed-loop runs of the bisections and seconds per run."""
    params = params or Params()
    start = time.perf_counter()
    result = run_map(params, controllers, directions, push_times, workers=workers,
                     progress=progress, loop=loop)  # fmt: skip
    wall = time.perf_counter() - start
    n_points = len(result["directions_deg"]) * len(result["push_times_s"])
    kinds = {}
    for k, seconds in result["seconds_by_kind"].items():
        runs = result["runs_by_kind"][k]
        kinds[k] = {"points": n_points, "seconds": seconds, "runs": runs,
                    "seconds_per_run": seconds / runs if runs else None,
                    "loop": result["loops"].get(k, "python (LP; unperturbed run)")}  # fmt: skip
    return {"wall_time_s": wall, "workers": workers, "points": result["points"],
            "directions": directions, "push_times_s": result["push_times_s"], "kinds": kinds,
            "grid": result["grid"]}  # fmt: skip


def map_bench_table(result: dict) -> str:
    """Markdown: the map's wall time, and per kind its points, seconds, runs and loop."""
    lines = [
        f"map: {result['points']} points ({result['directions']} directions × "
        f"{len(result['push_times_s'])} push times) in {result['wall_time_s']:.1f} s on "
        f"{result['workers']} workers",
        "",
        "| kind | points | seconds (all workers) | bisection runs | ms per run | loop |",
        "|---|---|---|---|---|---|",
    ]
    for k, r in result["kinds"].items():
        per = f"{1e3 * r['seconds_per_run']:.2f}" if r["seconds_per_run"] else "-"
        cells = [k, str(r["points"]), f"{r['seconds']:.1f}", str(r["runs"] or "-"), per, r["loop"]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
