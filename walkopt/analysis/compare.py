"""Linear (θ from the planner) versus nonlinear (θ free) MPC on one scenario, side by side.

For each controller: fell or not, footstep position and orientation deviations from the reference,
the CoP margin left (smallest distance of the true CoP to the true sole edge on the 5 ms grid), the
push tolerance for push scenarios (same bisection as the core), and the solve time per tick
(median, p99) for each solver: qpOASES for the linear MPC, SQP and ipopt for the nonlinear one,
and the generated nonlinear C MPC (``solver.backend = c``), converged and real-time iteration (RTI).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from walkopt.analysis.controller_kinds import controller_params as kind_params
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.analysis.scenario_run import run_scenario
from walkopt.config import Params
from walkopt.simulation.closed_loop import SimulationResult
from walkopt.simulation.scenarios import get_scenario, scenario_push
from walkopt.viz.plots import plot_comparison

CONTROLLERS = {
    "linear": ("adaptive", None),
    "nonlinear-sqp": ("nonlinear", "sqp"),
    "nonlinear-ipopt": ("nonlinear", "ipopt"),
    "nonlinear-c": ("nonlinear", "c"),
    "nonlinear-c-rti": ("nonlinear", "c-rti"),
}


def controller_params(params: Params, name: str) -> Params:
    """``params`` for one of :data:`CONTROLLERS`."""
    mode, solver = CONTROLLERS[name]
    p = kind_params(params, mode)
    if solver in ("c", "c-rti"):  # the generated C: SQP around wqp, converged or RTI
        mode = "rti" if solver == "c-rti" else "converged"
        return p.with_overrides(
            {"solver.backend": "c", "nonlinear.solver": "sqp", "nonlinear.c_mode": mode}
        )
    if solver is not None:
        p = replace(p, nonlinear=replace(p.nonlinear, solver=solver))
    return p


def _row(r: SimulationResult) -> dict:
    s = r.summary
    n = len(r.footsteps)
    dtheta = np.abs(r.theta - r.reference_theta[:n])
    return {
        "fell": s["fell"],
        "fall_reason": s["fall_reason"],
        "max_footstep_deviation_m": s["max_footstep_deviation_m"],
        "max_orientation_deviation_rad": float(dtheta[2:].max()) if n > 2 else 0.0,
        "cop_margin_left_m": -s["cop_sole_violation_max_m"],
        "cop_margin_violation_max_m": s["cop_margin_violation_max_m"],
        "solve_time_median_s": s["solve_time_median_s"],
        "solve_time_p99_s": s["solve_time_p99_s"],
        "ticks": s["ticks"],
    }


def compare(
    params: Params,
    scenario: str,
    out: Path | None = None,
    *,
    tolerance: bool = True,
    progress: Callable[[str], None] = print,
) -> dict:
    """Run every controller of :data:`CONTROLLERS` on ``scenario``; optionally plot to ``out``."""
    result: dict = {"scenario": scenario, "controllers": {}}
    runs = {}
    for name in CONTROLLERS:
        progress(f"[compare] {scenario}: {name} ...")
        r = run_scenario(controller_params(params, name), scenario)
        runs[name] = r
        result["controllers"][name] = _row(r)
    sc = get_scenario(scenario)
    push = scenario_push(sc, params)
    if tolerance and push is not None:
        direction = float(np.degrees(np.arctan2(push.dv[1], push.dv[0])))
        for name in ("linear", "nonlinear-sqp", "nonlinear-c", "nonlinear-c-rti"):
            progress(f"[compare] push tolerance, {name}:")
            tol = push_tolerance(
                controller_params(params, name), direction, push.time, progress=progress
            )
            result["controllers"][name]["push_tolerance_mps"] = tol.max_dv_mps
            result["controllers"][name]["push_tolerance_mass_ratio"] = tol.mass_ratio
        lin = result["controllers"]["linear"]["push_tolerance_mps"]
        nl = result["controllers"]["nonlinear-sqp"]["push_tolerance_mps"]
        result["push_tolerance_ratio_nonlinear_to_linear"] = nl / lin if lin else None
        result["push_direction_deg"] = direction
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        path = plot_comparison(
            {
                "linear (θ from the planner)": runs["linear"],
                "nonlinear (θ free, SQP)": runs["nonlinear-sqp"],
            },
            out / f"{scenario}_linear_vs_nonlinear.png",
            f"{scenario}: {sc.description}",
            side_by_side=True,
        )
        result["figure"] = str(path)
    result["parameters"] = params.to_dict()
    return result


COLUMNS = [
    ("fell", "{}"),
    ("fall_reason", "{}"),
    ("max_footstep_deviation_m", "{:.4f}"),
    ("max_orientation_deviation_rad", "{:.4f}"),
    ("cop_margin_left_m", "{:.4f}"),
    ("push_tolerance_mps", "{:.3f}"),
    ("solve_time_median_s", "{:.2e}"),
    ("solve_time_p99_s", "{:.2e}"),
]


def compare_table(result: dict) -> str:
    """Markdown table of :func:`compare`, one column per controller."""
    names = list(result["controllers"])
    lines = ["| | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for key, fmt in COLUMNS:
        cells = []
        for n in names:
            v = result["controllers"][n].get(key)
            cells.append("-" if v is None else fmt.format(v))
        lines.append(f"| {key} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
