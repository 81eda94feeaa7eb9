"""Every QP backend of CasADi on the recorded QP sequence, cold, from Python; and the full
Python tick time."""

from __future__ import annotations

import platform
from collections.abc import Callable

import numpy as np

from walkopt.analysis.bench.recording import Recording, record_ticks
from walkopt.config import SOLVERS, Params
from walkopt.solvers import QPSolver


def run_bench(
    params: Params | None = None,
    repeats: int = 3,
    progress: Callable[[str], None] = print,
    recording: Recording | None = None,
) -> dict:
    """Time each backend ``repeats`` times over the sequence; best of the repeats per QP."""
    recording = recording or record_ticks(params or Params())
    qps, ticks = recording.qps, recording.tick_times
    f = recording.mpc.formulation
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
