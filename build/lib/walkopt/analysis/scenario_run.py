"""Runs as a user starts them: one scenario, or the demo (three scenarios, both schemes), with
their figures, CSV files and summaries written to a folder."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from walkopt.config import Params
from walkopt.controllers import make_mpc
from walkopt.formulation.constraints import ConstraintSet
from walkopt.simulation.closed_loop import SimulationResult, simulate
from walkopt.simulation.metrics import summarize
from walkopt.simulation.run_files import write_footsteps_csv, write_trajectory_csv
from walkopt.simulation.scenarios import (
    get_scenario,
    scenario_push,
    with_mode,
)
from walkopt.viz.plots import plot_time_series, plot_top_view


def run_scenario(
    params: Params,
    scenario: str,
    mode: str | None = None,
    extra_constraints: Sequence[ConstraintSet] = (),
) -> SimulationResult:
    """Simulate ``scenario`` with ``footsteps.mode = mode`` (default: from ``params``).

    A push scenario also runs the unperturbed walk, against which recovery is judged. The
    summary (:func:`walkopt.simulation.metrics.summarize`) is in ``result.summary``.
    """
    sc = get_scenario(scenario)
    if mode is not None:
        params = with_mode(params, mode)
    mpc = make_mpc(params, extra_constraints)
    push = scenario_push(sc, params)
    result = simulate(params, push, mpc=mpc)
    unperturbed = simulate(params, mpc=mpc) if push is not None else None
    result.summary = summarize(result, unperturbed)
    result.summary["scenario"] = scenario
    result.summary["push_mass_ratio"] = _mass_ratio(result)
    result.summary["parameters"] = params.to_dict()
    return result


def _mass_ratio(result: SimulationResult) -> float | None:
    from walkopt.simulation.push import ball_speed, mass_ratio_of_dv

    if result.push is None or result.push.magnitude >= ball_speed(result.params.robot.gravity):
        return None
    return mass_ratio_of_dv(result.push.magnitude, result.params.robot.gravity)


def write_run(result: SimulationResult, out: Path, stem: str = "") -> list[Path]:
    """Top view, time series, ``trajectory.csv`` and ``footsteps.csv`` of a run, in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    prefix = f"{stem}_" if stem else ""
    title = f"{result.summary.get('scenario', '')} — {result.params.footsteps.mode} footsteps"
    return [
        plot_top_view(result, out / f"{prefix}top_view.png", title),
        plot_time_series(result, out / f"{prefix}time_series.png", title),
        write_trajectory_csv(result, out / f"{prefix}trajectory.csv"),
        write_footsteps_csv(result, out / f"{prefix}footsteps.csv"),
    ]


SUMMARY_COLUMNS = [
    ("scenario", "{}"),
    ("footsteps_mode", "{}"),
    ("push_mass_ratio", "{:.3f}"),
    ("fell", "{}"),
    ("fall_reason", "{}"),
    ("max_footstep_deviation_m", "{:.4f}"),
    ("first_recovery_step_deviation_m", "{:.4f}"),
    ("steps_to_recover", "{}"),
    ("cop_margin_violation_max_m", "{:.2e}"),
    ("cop_sole_violation_max_m", "{:.4f}"),
    ("solve_time_median_s", "{:.2e}"),
]


def summary_table(rows: list[dict]) -> str:
    """A Markdown table of run summaries."""

    def cell(row: dict, key: str, fmt: str) -> str:
        v = row.get(key)
        return "-" if v is None else fmt.format(v)

    head = "| " + " | ".join(k for k, _ in SUMMARY_COLUMNS) + " |"
    rule = "|" + "---|" * len(SUMMARY_COLUMNS)
    body = ["| " + " | ".join(cell(r, k, f) for k, f in SUMMARY_COLUMNS) + " |" for r in rows]
    return "\n".join([head, rule, *body]) + "\n"
