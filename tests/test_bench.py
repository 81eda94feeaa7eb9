"""`walkopt bench` runs and reports every backend on the same QPs (timings are not asserted)."""

import json
import subprocess
import sys


def test_bench_cli(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "walkopt", "bench", "--repeats", "1", "--horizons", "15", "--c-repeats", "2", "--rounds", "1", "--json", str(tmp_path / "b.json")],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    b = json.loads((tmp_path / "b.json").read_text())
    assert b["qps"] == 333 and b["variables"] == 34 and b["rows"] == 36
    assert set(b["solvers"]) == {"qpoases", "osqp", "daqp", "highs", "proxqp"}
    for r in b["solvers"].values():
        assert r["failures"] == 0 and r["max_diff_to_qpoases"] < 1e-6 and r["median_us"] > 0
    assert b["nonlinear"]["sqp"]["ticks"] == 333 and b["nonlinear"]["ipopt"]["median_ms"] > 0
    assert "Polishing" not in out.stdout
    c = b["c"]["horizons"]["15"]
    assert c["ours_failures"] == 0 and c["ours_max_diff_to_qpoases"] < 1e-8
    assert c["daqp_max_diff_to_qpoases"] < 1e-6 and c["ours_median_us"] > 0 < c["daqp_median_us"]
    assert 0 < c["ours_solve_median_us"] < c["ours_median_us"]  # the solve alone, without assembly
    assert c["timing_failures"] == 0 and c["timing_max_diff_to_qpoases"] < 1e-8  # adaptive timing
    for mode in ("converged", "rti"):  # the nonlinear C: replayed ticks equal the closed loop's
        r = b["c_nonlinear"][mode]
        assert r["ticks"] == 333 and r["failures"] == 0 and r["max_diff_to_closed_loop"] == 0
    assert b["c_nonlinear"]["rti"]["sqp_iterations_median"] == 1
    assert not any(d["rti_fell"] for d in b["c_nonlinear"]["rti_vs_converged"].values())
    assert set(b["peers"]) == {"quadprog (python call)"}
    loops = b["loops"]["loops"]
    assert set(loops) == {"python + casadi", "python + c", "fast", "fast, judged"}
    assert all(r["ticks_per_s"] > 0 for r in loops.values())
    assert b["loops"]["fast_max_diff_to_python_c"] <= 1e-12
