"""Per-tick wall time of the nonlinear MPC (SQP and ipopt) in closed loop on the turns."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from walkopt.analysis.scenario_run import run_scenario
from walkopt.simulation.scenarios import TURN_SCENARIOS, load_scenario_params


def run_nonlinear_bench(progress: Callable[[str], None] = print) -> dict:
    """Per-tick wall time (schedule + NLP solve + plan) of the nonlinear MPC's SQP and ipopt in
    closed loop on the turning scenarios, N = 15."""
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
