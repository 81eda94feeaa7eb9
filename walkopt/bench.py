"""Benchmark: every QP backend on the same closed-loop QP sequence, and the full tick time.

The sequence is every tick of the paper's three scenarios with adaptive footsteps (pushes
included). Each backend solves each QP cold, from Python through CasADi; times are wall clock per
solve. Machines drift, so only ratios measured in the same run are meaningful.
"""

from __future__ import annotations

import platform
from collections.abc import Callable

import numpy as np

from walkopt.config import SOLVERS, Params
from walkopt.mpc import WalkingMPC
from walkopt.scenarios import PAPER_SCENARIOS, TURN_SCENARIOS, get_scenario, scenario_push
from walkopt.simulation.closed_loop import simulate
from walkopt.solvers import QPSolver


def closed_loop_qps(params: Params) -> tuple[WalkingMPC, list[dict], list[float]]:
    """(mpc, QPs of every tick of the three scenarios, full tick times [s])."""
    mpc = WalkingMPC(params)
    qps: list[dict] = []
    ticks: list[float] = []
    for name in PAPER_SCENARIOS:
        r = simulate(params, scenario_push(get_scenario(name), params), mpc=mpc, qp_log=qps)
        ticks += r.solve_times.tolist()
    return mpc, qps, ticks


def run_bench(
    params: Params | None = None, repeats: int = 3, progress: Callable[[str], None] = print
) -> dict:
    """Time each backend ``repeats`` times over the sequence; best of the repeats per QP."""
    params = params or Params()
    mpc, qps, ticks = closed_loop_qps(params)
    f = mpc.formulation
    reference = None
    rows = {}
    for name in SOLVERS:
        solver = QPSolver(name, f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
        best = np.full(len(qps), np.inf)
        xs, failures = [], 0
        for rep in range(repeats):
            for i, qp in enumerate(qps):
                r = solver.solve(qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
                best[i] = min(best[i], r.solve_time_s)
                if rep == 0:
                    xs.append(r.x)
                    failures += not r.success
        xs = np.array(xs)
        if reference is None:
            reference = xs
        rows[name] = {
            "median_us": float(np.median(best) * 1e6),
            "p99_us": float(np.percentile(best, 99) * 1e6),
            "failures": failures,
            "max_diff_to_qpoases": float(np.nanmax(np.abs(xs - reference))),
        }
        progress(
            f"  {name:8s} median {rows[name]['median_us']:8.1f} us  p99 {rows[name]['p99_us']:8.1f} us"
        )
    fastest = min(r["median_us"] for r in rows.values())
    for r in rows.values():
        r["ratio_to_fastest"] = r["median_us"] / fastest
        r["ratio_to_qpoases"] = r["median_us"] / rows["qpoases"]["median_us"]
    return {
        "qps": len(qps),
        "variables": f.n_variables,
        "rows": int(qps[0]["A"].shape[0]),
        "solvers": rows,
        "tick_median_us": float(np.median(ticks) * 1e6),
        "tick_p99_us": float(np.percentile(ticks, 99) * 1e6),
        "machine": f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}",
    }


def run_nonlinear_bench(progress: Callable[[str], None] = print) -> dict:
    """Per-tick wall time (schedule + NLP solve + plan) of the nonlinear MPC's SQP and ipopt in
    closed loop on the turning scenarios, N = 15."""
    from walkopt.runner import run_scenario
    from walkopt.scenarios import load_scenario_params

    rows: dict = {}
    for solver in ("sqp", "ipopt"):
        times: list[float] = []
        for name in TURN_SCENARIOS:
            p = load_scenario_params(
                name, overrides=["footsteps.mode=nonlinear", f"nonlinear.solver={solver}"]
            )
            r = run_scenario(p, name)
            times += r.solve_times.tolist()
        t = np.array(times)
        rows[solver] = {
            "ticks": len(t),
            "median_ms": float(np.median(t) * 1e3),
            "p99_ms": float(np.percentile(t, 99) * 1e3),
            "max_ms": float(t.max() * 1e3),
        }
        progress(
            f"  nonlinear {solver:5s} median {rows[solver]['median_ms']:.2f} ms  p99 {rows[solver]['p99_ms']:.2f} ms"
        )
    rows["ipopt_over_sqp"] = rows["ipopt"]["median_ms"] / rows["sqp"]["median_ms"]
    return rows


def nonlinear_table(rows: dict) -> str:
    """Markdown table of :func:`run_nonlinear_bench`."""
    lines = [
        "| nonlinear solver | ticks | median [ms] | p99 [ms] | max [ms] |",
        "|---|---|---|---|---|",
    ]
    for name in ("sqp", "ipopt"):
        r = rows[name]
        lines.append(
            f"| {name} | {r['ticks']} | {r['median_ms']:.2f} | {r['p99_ms']:.2f} | {r['max_ms']:.2f} |"
        )
    lines.append(f"\nipopt / SQP (median): {rows['ipopt_over_sqp']:.1f}x")
    return "\n".join(lines) + "\n"


def bench_table(result: dict) -> str:
    """Markdown table of :func:`run_bench`."""
    lines = [
        f"{result['qps']} closed-loop QPs ({result['variables']} variables, {result['rows']} rows); "
        f"full tick (schedule + QP assembly + qpOASES + plan) median {result['tick_median_us']:.0f} us, "
        f"p99 {result['tick_p99_us']:.0f} us.",
        "",
        "| solver | median [us] | p99 [us] | x median/fastest | x median/qpOASES | failures | max diff to qpOASES |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in result["solvers"].items():
        lines.append(
            f"| {name} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['ratio_to_fastest']:.2f} | "
            f"{r['ratio_to_qpoases']:.2f} | {r['failures']} | {r['max_diff_to_qpoases']:.1e} |"
        )
    return "\n".join(lines) + "\n"
