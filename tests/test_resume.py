"""Resumable results never serve stale ones (docs/guarantees.md, "Resumable results"): the key of a
point covers its complete resolved parameters and the code version; a file written for other
parameters or code is refused; a corrupt line is reported by number; a cut last line is removed
and its point computed again. The points are computed by a stand-in here (the file logic is the
subject); tests/test_robustness.py resumes real ones."""

import json
import subprocess
import sys

import pytest

from walkopt.analysis import parallel
from walkopt.analysis.parallel import StaleResultsError, load_done, run_points
from walkopt.analysis.points import Point, point_key, resolved_params
from walkopt.config import Params
from walkopt.exceptions import ConfigError

POINTS = [
    Point("adaptive", 90.0, 1.95),
    Point("fixed", 90.0, 1.95),
    Point("bound-fixed", 90.0, 1.95),
]


@pytest.fixture
def computed(monkeypatch):
    """Replace the computation by a function of the resolved parameters; list what it computed."""
    calls = []

    def evaluate(point, base):
        calls.append(point)
        p = resolved_params(point, base)
        value = p.gait.step_length + p.weights.footstep * 1e-9 + len(point.kind) * 1e-3
        return {"kind": point.kind, "direction_deg": point.direction_deg,
                "push_time": point.push_time, "overrides": list(point.overrides),
                "max_dv_mps": value, "seconds": 0.0}  # fmt: skip

    monkeypatch.setattr(parallel, "evaluate", evaluate)
    return calls


def quiet(message):
    pass


def test_key_covers_the_resolved_parameters_controller_overrides_and_code():
    base = Params().to_dict()
    key = point_key(POINTS[0], base, "v1")
    other = Params().with_overrides({"gait.step_length": 0.12}).to_dict()
    assert point_key(POINTS[0], other, "v1") != key  # a base parameter
    assert point_key(Point("relaxed", 90.0, 1.95), base, "v1") != key  # the controller
    assert point_key(Point("adaptive", 90.0, 1.95, ("weights.footstep=1e6",)), base, "v1") != key
    assert point_key(POINTS[0], base, "v2") != key  # the code
    assert point_key(POINTS[0], Params().to_dict(), "v1") == key  # deterministic
    # Resolved: the controller's settings are in the key (relaxed sets footsteps.relaxed_weight).
    assert resolved_params(Point("relaxed", 90.0, 1.95), base).footsteps.relaxed_weight > 0


def test_resume_skips_done_points(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    first = run_points(POINTS, Params(), f, workers=1, progress=quiet)
    said = []
    again = run_points(POINTS, Params(), f, workers=1, progress=said.append)
    assert len(computed) == 3 and again == first
    assert said[0] == f"resuming: 3 of 3 points already in {f}"
    header = json.loads(f.read_text().splitlines()[0])
    assert header["params"] == Params().to_dict() and header["code"]


def test_other_base_parameters_are_refused_not_resumed(tmp_path, computed):
    """Before: 'resuming: 24 of 24' and the old numbers after a change of base parameter."""
    f = tmp_path / "points.jsonl"
    run_points(POINTS, Params(), f, workers=1, progress=quiet)
    changed = Params().with_overrides({"gait.step_length": 0.12})
    with pytest.raises(StaleResultsError) as e:
        run_points(POINTS, changed, f, workers=1, progress=quiet)
    message = str(e.value)
    assert "\n" not in message and str(f) in message and "other parameters" in message
    assert "gait.step_length = 0.1 there, 0.12 now" in message
    assert len(computed) == 3  # nothing computed, nothing served
    fresh = run_points(POINTS, changed, tmp_path / "fresh.jsonl", workers=1, progress=quiet)
    assert fresh[0]["max_dv_mps"] == pytest.approx(0.12 + changed.weights.footstep * 1e-9 + 8e-3)


def test_other_code_is_refused(tmp_path, computed, monkeypatch):
    f = tmp_path / "points.jsonl"
    run_points(POINTS, Params(), f, workers=1, progress=quiet)
    monkeypatch.setattr(parallel, "code_version", lambda: "0123456789abcdef")
    with pytest.raises(StaleResultsError, match="other code"):
        run_points(POINTS, Params(), f, workers=1, progress=quiet)


def test_a_file_without_header_is_refused(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    f.write_text(json.dumps({"key": "old", "max_dv_mps": 0.126}) + "\n")
    with pytest.raises(StaleResultsError, match="older walkopt"):
        run_points(POINTS, Params(), f, workers=1, progress=quiet)


def test_overrides_and_controllers_resume_separately(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    run_points(POINTS[:1], Params(), f, workers=1, progress=quiet)
    more = [*POINTS[:1], Point("adaptive", 90.0, 1.95, ("weights.footstep=1e7",))]
    rows = run_points(more, Params(), f, workers=1, progress=quiet)
    assert len(computed) == 2 and rows[1]["max_dv_mps"] != rows[0]["max_dv_mps"]


def test_corrupt_line_is_reported_with_its_number(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    run_points(POINTS, Params(), f, workers=1, progress=quiet)
    lines = f.read_text().splitlines(keepends=True)
    lines.insert(2, '{"key": "x", broken\n')
    f.write_text("".join(lines))
    for call in (lambda: run_points(POINTS, Params(), f, workers=1, progress=quiet),
                 lambda: load_done(f)):  # fmt: skip
        with pytest.raises(ConfigError) as e:
            call()
        assert e.value.name == f"{f}, line 3" and "broken" in str(e.value)
    f.write_text("".join([*lines[:2], '["not", "a", "row"]\n']))
    with pytest.raises(ConfigError, match="line 3"):
        load_done(f)


def test_cut_last_line_is_recomputed_and_removed(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    run_points(POINTS, Params(), f, workers=1, progress=quiet)
    text = f.read_text()
    last = text.splitlines(keepends=True)[-1]
    f.write_text(text[: len(text) - len(last)] + last[: len(last) // 2])  # killed mid-write
    assert len(load_done(f)) == 2
    rows = run_points(POINTS, Params(), f, workers=1, progress=quiet)
    assert len(computed) == 4 and computed[-1] == POINTS[-1]
    assert [json.loads(line) for line in f.read_text().splitlines()]  # every line whole
    assert f.read_text().endswith("\n") and len(f.read_text().splitlines()) == 4
    assert rows == run_points(POINTS, Params(), f, workers=1, progress=quiet)


def test_workers_below_one_are_refused(computed):
    for workers in (0, -2, 1.5):
        with pytest.raises(ConfigError) as e:
            run_points(POINTS, Params(), workers=workers, progress=quiet)
        assert e.value.name == "--workers" and ">= 1" in str(e.value)
    assert computed == []


def test_a_point_outside_the_walk_is_refused_first(tmp_path, computed):
    f = tmp_path / "points.jsonl"
    for bad in (Point("adaptive", 90.0, 12.0), Point("bound-fixed", 90.0, -0.5)):
        with pytest.raises(ConfigError) as e:
            run_points([*POINTS, bad], Params(), f, workers=1, progress=quiet)
        assert e.value.name == "push.time" and e.value.value == bad.push_time
    with pytest.raises(ConfigError, match="direction_deg"):
        run_points([Point("fixed", float("nan"), 1.95)], Params(), f, workers=1, progress=quiet)
    assert computed == [] and not f.exists()


def test_sweep_with_another_base_parameter_is_refused_in_one_line(tmp_path):
    """End to end, the case of the issue: the same --out, another --set."""

    def sweep(*extra):
        args = ["-m", "walkopt", "sweep", "--grid", "weights.footstep=1e6", "--controllers",
                "fixed", "--workers", "1", "--out", str(tmp_path), *extra]  # fmt: skip
        return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600)

    first = sweep()
    assert first.returncode == 0, first.stderr
    again = sweep()
    assert again.returncode == 0 and "resuming: 1 of 1 points" in again.stderr
    other = sweep("--set", "gait.step_length=0.12")
    assert other.returncode == 2 and other.stderr.count("\n") == 1, other.stderr
    assert "gait.step_length = 0.1 there, 0.12 now" in other.stderr
    assert "Traceback" not in other.stderr


def test_pool_tasks_group_the_bounds_of_one_push_time_and_kind():
    points = [Point(k, a, t) for t in (1.65, 1.75) for k in ("adaptive", "bound-fixed")
              for a in (0.0, 90.0)]  # fmt: skip
    todo = [(str(i), p) for i, p in enumerate(points)]
    tasks = parallel.tasks(todo)
    assert [[p.kind for _, p in task] for task in tasks] == [
        ["adaptive"], ["adaptive"], ["bound-fixed", "bound-fixed"],
        ["adaptive"], ["adaptive"], ["bound-fixed", "bound-fixed"],
    ]  # fmt: skip
    assert sorted(k for task in tasks for k, _ in task) == sorted(k for k, _ in todo)
    assert {p.push_time for _, p in tasks[2]} == {1.65}
