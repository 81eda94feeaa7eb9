"""The push-tolerance studies of docs/reproduction.md (``walkopt studies``), and the examples."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from walkopt.analysis.paper_studies import (
    FIGURE_GAMMA,
    FIGURE_TIME,
    plot_gamma,
    plot_push_time,
    run_studies,
    unperturbed_deviations,
)
from walkopt.analysis.parallel import run_points
from walkopt.analysis.points import Point
from walkopt.config import Params

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
# Subprocesses import this checkout's walkopt, whatever else is installed.
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def walkopt(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "walkopt", *args],
                          capture_output=True, text=True, timeout=300, env=ENV)  # fmt: skip


def test_quick_study_writes_the_defaults_table(tmp_path):
    r = walkopt("studies", "--quick", "--workers", "1", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "results.json", "results.md", "studies_points.jsonl"]  # fmt: skip
    assert r.stdout.splitlines() == [
        f"wrote {tmp_path / n}" for n in ("results.json", "results.md")
    ]
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["meta"]["studies"] == ["defaults"] and data["meta"]["distinct_bisections"] == 4
    rows = data["studies"]["defaults"]
    assert [r["direction_deg"] for r in rows] == [90.0, 135.0]
    for row in rows:
        for mode in ("fixed", "adaptive"):
            m = row[mode]
            assert m["kind"] == mode and m["push_time"] == 1.95 and not m["hit_dv_max"]
            assert (m["max_dv_mps"] * 512 / 1.5).is_integer()  # a multiple of the resolution
    md = (tmp_path / "results.md").read_text().splitlines()
    table = md[md.index("## 1. Defaults (push time 1.95 s)") + 2 :]
    assert table[0].count("|") == 7 and table[1] == "|---|---|---|---|---|---|"
    # The numbers docs/reproduction.md quotes.
    assert table[2:4] == [
        "| 90 | 0.0879 | 0.0289 | 0.1260 | 0.0419 | 1.433 |",
        "| 135 | 0.1230 | 0.0409 | 0.1787 | 0.0605 | 1.452 |",
    ]


def without_timing(results: dict) -> dict:
    """The studies' measurements without their wall times."""
    studies = json.loads(json.dumps(results["studies"]))
    for rows in studies.values():
        for row in rows:
            for cell in row.values():
                if isinstance(cell, dict):
                    cell.pop("seconds", None)
    return studies


def test_a_point_shared_by_studies_runs_once(tmp_path):
    p = Point("adaptive", 90.0, 1.95)
    f = tmp_path / "points.jsonl"
    rows = run_points([p, p], Params().with_overrides({"gait.steps": 3}), f, workers=1,
                      progress=lambda m: None)  # fmt: skip
    assert rows[0] == rows[1] and len(f.read_text().splitlines()) == 2  # the header, one row


def test_tiny_study_serial_equals_two_workers_and_resumes(tmp_path):
    base = Params().with_overrides({"gait.steps": 3})  # short walks
    names = ("com_reference", "swing_speed")
    results = {}
    for workers in (1, 2):
        out = tmp_path / f"workers{workers}"
        assert [p.name for p in run_studies(base, out, names, workers)] == [
            "results.json", "results.md"]  # fmt: skip
        results[workers] = json.loads((out / "results.json").read_text())
    assert without_timing(results[1]) == without_timing(results[2])
    # adaptive 90 and 135 deg with the base, with com_reference = actual (90), swing_speed = all
    assert results[1]["meta"]["distinct_bisections"] == 5
    again = json.loads((run_studies(base, tmp_path / "workers2", names, 1)[0]).read_text())
    assert again["meta"]["resumed_bisections"] == 5
    assert without_timing(again) == without_timing(results[2])
    md = (tmp_path / "workers1" / "results.md").read_text()
    assert "| reference (default) |" in md and "| next (default) |" in md and "| all |" in md


def test_unperturbed_deviation_at_the_default_gamma():
    """docs/reproduction.md: 2.56 mm at most, 2.17 mm on average, inward, at γ = 10⁶."""
    d = unperturbed_deviations(Params(), 1e6)
    assert round(d["max_footstep_deviation_m"], 5) == 0.00256
    assert round(d["mean_inward_deviation_m"], 5) == 0.00217


def test_figures(tmp_path):
    def cell(dv: float) -> dict:
        return {"max_dv_mps": dv}

    times = [{"push_time_s": t, "fixed": cell(0.09), "adaptive": cell(0.12)} for t in (1.95, 2.75)]
    gammas = [
        {"gamma": g, "adaptive 90": cell(0.12), "adaptive 135": cell(0.18), "fixed 90": cell(0.09),
         "fixed 135": cell(0.12), "unperturbed": {"max_footstep_deviation_m": 1 / g,
                                                  "mean_inward_deviation_m": 0.8 / g}}
        for g in (1e4, 1e6)
    ]  # fmt: skip
    for path in (plot_push_time(times, Params(), tmp_path / FIGURE_TIME),
                 plot_gamma(gammas, tmp_path / FIGURE_GAMMA)):  # fmt: skip
        assert path.read_bytes().startswith(b"\x89PNG")


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["--workers", "0"], "--workers = 0 is invalid"),
        (["--workers", "two"], "invalid int value"),
        ([], "required: --out"),
    ],
)
def test_studies_bad_input_one_line(tmp_path, args, fragment):
    out = [] if not args else ["--out", str(tmp_path / "out")]
    r = walkopt("studies", *out, *args)
    assert r.returncode == 2
    assert fragment in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "out").exists()


# Small settings for each example (file name -> arguments), so that all of them run in seconds.
EXAMPLE_ARGS = {
    "playback.py": ["", "playback.html"],
    "push_time_study.py": ["--times", "1.95,2.25", "--workers", "1", "--out", "study"],
    "push_tolerance.py": ["--out", "."],
    "user_constraint.py": ["--out", "."],
}


def test_examples_are_short_and_listed():
    files = sorted(p.name for p in EXAMPLES.glob("*.py"))
    assert files == sorted(EXAMPLE_ARGS)
    long = {f: n for f in files if (n := len((EXAMPLES / f).read_text().splitlines())) > 80}
    assert long == {}


@pytest.mark.parametrize("name", sorted(EXAMPLE_ARGS))
def test_example_runs(tmp_path, name):
    r = subprocess.run([sys.executable, str(EXAMPLES / name), *EXAMPLE_ARGS[name]],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120, env=ENV)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout
