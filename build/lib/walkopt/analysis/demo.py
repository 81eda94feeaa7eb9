"""``walkopt demo``: the paper's three scenarios with fixed and adaptive footsteps (figures, CSV,
summary) and the linear vs nonlinear MPC on the push during a turn."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from walkopt.analysis.compare import compare, compare_table
from walkopt.analysis.scenario_run import run_scenario, summary_table, write_run
from walkopt.config import Params
from walkopt.simulation.run_files import write_json
from walkopt.simulation.scenarios import PAPER_SCENARIOS, SCENARIOS, load_scenario_params
from walkopt.viz.plots import plot_comparison


def run_demo(
    params: Params, out: Path, progress: Callable[[str], None] = print
) -> dict[str, list[Path]]:
    """The paper's three scenarios with fixed and adaptive footsteps (figures, CSV, summary), and
    the linear vs nonlinear MPC on the push during a turn."""
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[Path]] = {}
    rows = []
    for name in PAPER_SCENARIOS:
        results = {}
        for mode in ("fixed", "adaptive"):
            progress(f"[demo] {name}: {mode} footsteps ...")
            r = run_scenario(params, name, mode)
            results[mode] = r
            rows.append(r.summary)
            written[f"{name}-{mode}"] = write_run(r, out / name, mode)
            write_json(r.summary, out / name / f"{mode}_summary.json")
        written[f"{name}-comparison"] = [
            plot_comparison(
                {f"{m} footsteps": r for m, r in results.items()},
                out / name / "comparison.png",
                f"{name}: {SCENARIOS[name].description}",
            )
        ]
    progress("[demo] turn-push: linear vs nonlinear MPC ...")
    turn = compare(
        load_scenario_params("turn-push"),
        "turn-push",
        out / "turn-push",
        tolerance=False,
        progress=progress,
    )
    written["turn-push-linear-vs-nonlinear"] = [Path(turn["figure"])]
    table = summary_table(rows) + "\nturn-push, linear vs nonlinear MPC:\n\n" + compare_table(turn)
    (out / "summary.md").write_text(table)
    write_json({"runs": rows}, out / "summary.json")
    written["summary"] = [out / "summary.md", out / "summary.json"]
    return written
