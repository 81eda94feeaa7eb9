"""Every CLI command runs; bad input gives one line on stderr and a non-zero exit, no traceback."""

import json
import subprocess
import sys

import pytest


def walkopt(*args, timeout=600):
    return subprocess.run(
        [sys.executable, "-m", "walkopt", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_simulate_writes_csv_json_and_plots(tmp_path):
    r = walkopt("simulate", "--scenario", "lateral-push", "--footsteps", "adaptive",
                "--push-mass-ratio", "0.03", "--out", str(tmp_path), "--json", str(tmp_path / "s.json"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    for key in ("fell", "fall_reason", "fall_time_s", "max_footstep_deviation_m",
                "first_recovery_step_deviation_m", "steps_to_recover", "cop_margin_violation_max_m",
                "cop_sole_violation_max_m", "solve_time_median_s", "ticks", "parameters"):  # fmt: skip
        assert key in s
    assert s["parameters"]["push"]["mass_ratio"] == 0.03
    head = (tmp_path / "trajectory.csv").read_text().splitlines()
    assert head[0].startswith("time_s,com_x_m,com_y_m,com_vx_mps")
    assert len(head) > 2000
    steps = (tmp_path / "footsteps.csv").read_text().splitlines()
    assert len(steps) == 1 + 13
    assert (tmp_path / "top_view.png").stat().st_size > 20_000


def test_push_tolerance_json(tmp_path):
    r = walkopt("push-tolerance", "--direction", "lateral", "--json", str(tmp_path / "t.json"))
    assert r.returncode == 0, r.stderr
    t = json.loads((tmp_path / "t.json").read_text())
    assert 0 < t["fixed_max_dv_mps"] < t["adaptive_max_dv_mps"]
    assert t["ratio"] == pytest.approx(t["adaptive_max_dv_mps"] / t["fixed_max_dv_mps"])
    # Adaptive footsteps and step timing (the baselines keep the nominal timing).
    assert t["adaptive_timing_max_dv_mps"] > t["adaptive_max_dv_mps"]
    assert t["ratio_adaptive_timing"] == pytest.approx(
        t["adaptive_timing_max_dv_mps"] / t["fixed_max_dv_mps"]
    )
    assert t["parameters"]["gait"]["step_timing"] == "fixed"
    assert 0 < t["fixed_mass_ratio"] < t["adaptive_mass_ratio"]
    assert "after" in r.stderr  # progress was shown


def test_push_tolerance_with_the_c_backend(tmp_path):
    """With solver.backend = c every scheme runs the generated C MPC (said in the output and the
    JSON) and finds the CasADi results."""
    args = ("push-tolerance", "--direction", "lateral", "--set", "gait.step_timing=adaptive")
    r = walkopt(*args, "--set", "solver.backend=c", "--json", str(tmp_path / "c.json"))
    assert r.returncode == 0, r.stderr
    c = json.loads((tmp_path / "c.json").read_text())
    assert c["fixed_backend"] == c["adaptive_backend"] == c["adaptive_timing_backend"] == "c"
    assert "MPC backend: fixed c, adaptive c, adaptive_timing c" in r.stdout
    assert c["fixed_loop"] == c["adaptive_loop"] == "fast"
    r = walkopt(*args, "--json", str(tmp_path / "p.json"))
    p = json.loads((tmp_path / "p.json").read_text())
    for key in ("fixed_max_dv_mps", "adaptive_max_dv_mps", "adaptive_timing_max_dv_mps"):
        assert c[key] == pytest.approx(p[key], abs=1e-9)


def test_demo(tmp_path):
    r = walkopt("demo", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    for name in ("walk", "lateral-push", "diagonal-push"):
        assert (tmp_path / name / "comparison.png").is_file()
        assert (tmp_path / name / "adaptive_time_series.png").is_file()
    assert "| lateral-push | adaptive |" in (tmp_path / "summary.md").read_text()
    assert str(tmp_path / "summary.md") in r.stdout


@pytest.mark.parametrize(
    "args,fragment",
    [
        (["simulate", "--set", "gait.sampling_period=-0.1"], "gait.sampling_period = -0.1"),
        (["simulate", "--set", "gait.horizon=0"], "gait.horizon = 0"),
        (["simulate", "--set", "gait.single_support=0.75"], "multiple of gait.sampling_period"),
        (
            ["simulate", "--set", "robot.sole=[[0.1,0.05],[0.1,-0.05],[-0.1,-0.05],[-0.1,0.05]]"],
            "clockwise",
        ),
        (["simulate", "--set", "solver.name=gurobi"], "unknown solver 'gurobi'"),
        (["simulate", "--scenario", "moonwalk"], "unknown scenario 'moonwalk'"),
        (["simulate", "--set", "horizon"], "section.key=value"),
        (["simulate", "--config", "/nonexistent.toml"], "--config"),
        (["simulate", "--scenario", "lateral-push", "--push-dv", "-1"], "push.dv = -1.0"),
        (["simulate", "--push-dv", "0.1"], "--scenario = 'walk'"),
        (["bogus"], "invalid choice"),
    ],
)
def test_bad_input_one_line(args, fragment):
    r = walkopt(*args)
    assert r.returncode != 0
    assert fragment in r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
