"""Viability bound, push-recovery maps, sweeps: serial = processes = Dask cluster, resumable."""

import json
import subprocess
import sys

import pytest

from walkopt.analysis.parallel import load_done, run_points
from walkopt.analysis.points import Point
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.analysis.viability import viability_bound
from walkopt.config import Params
from walkopt.simulation.scenarios import with_mode


@pytest.mark.parametrize("direction", [90.0, 135.0])
def test_bound_is_above_each_controller(direction):
    for mode, free in (("fixed", False), ("adaptive", True)):
        bound = viability_bound(Params(), direction, 1.95, footsteps_free=free)
        tol = push_tolerance(with_mode(Params(), mode), direction, 1.95)
        assert bound.status == "Optimal"
        assert tol.max_dv_mps <= bound.max_dv_mps + 1e-9, (mode, tol, bound)
        if mode == "fixed":  # with fixed steps there is little left to choose
            assert tol.max_dv_mps >= 0.95 * bound.max_dv_mps


def test_adaptive_bound_above_fixed_bound():
    assert (
        viability_bound(Params(), 90, 1.95, footsteps_free=True).max_dv_mps
        > viability_bound(Params(), 90, 1.95, footsteps_free=False).max_dv_mps
    )


POINTS = [Point("adaptive", a, 1.95) for a in (90.0, 270.0)] + [Point("bound-fixed", 90.0, 2.05)]


def test_processes_equal_serial_and_resume(tmp_path):
    serial = run_points(POINTS, Params(), workers=1, progress=lambda m: None)
    f = tmp_path / "points.jsonl"
    run_points(POINTS[:1], Params(), f, workers=1, progress=lambda m: None)
    with open(f, "a") as fh:
        fh.write('{"key": "cut by an interrupt')  # a half-written last line
    said = []
    parallel = run_points(POINTS, Params(), f, workers=2, progress=said.append)
    assert said[0].startswith("resuming: 1 of 3 points")
    assert [r["max_dv_mps"] for r in parallel] == [r["max_dv_mps"] for r in serial]
    assert len(load_done(f)) == 3


def test_dask_cluster_equals_serial():
    distributed = pytest.importorskip("distributed")  # the cluster extra; make test installs it
    serial = run_points(POINTS, Params(), workers=1, progress=lambda m: None)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,  # fmt: skip
    ):
        on_cluster = run_points(POINTS, Params(), scheduler=cluster.scheduler_address,
                                progress=lambda m: None)  # fmt: skip
    assert [r["max_dv_mps"] for r in on_cluster] == [r["max_dv_mps"] for r in serial]


def test_map_and_sweep_cli(tmp_path):
    def run(*args):
        out = subprocess.run([sys.executable, "-m", "walkopt", *args],
                             capture_output=True, text=True, timeout=900)  # fmt: skip
        assert out.returncode == 0, out.stderr
        return out

    run("map", "--directions", "4", "--times", "1.95", "--out", str(tmp_path / "m"),
        "--workers", "2", "--json", str(tmp_path / "m.json"))  # fmt: skip
    m = json.loads((tmp_path / "m.json").read_text())
    assert set(m["grid"]) == {"fixed", "adaptive", "bound-fixed", "bound-adaptive"}
    for c in ("fixed", "adaptive"):
        assert m["percent_of_bound"][c]["max"] <= 100 + 1e-6
    assert (tmp_path / "m" / "map_polar.png").is_file() and (tmp_path / "m" / "map.csv").is_file()
    run("sweep", "--grid", "weights.footstep=1e5,1e7", "--controllers", "adaptive",
        "--out", str(tmp_path / "s"), "--workers", "2")  # fmt: skip
    rows = (tmp_path / "s" / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("weights.footstep,controller") and len(rows) == 3


def test_bad_sweep_input_is_one_line():
    out = subprocess.run([sys.executable, "-m", "walkopt", "sweep", "--grid", "gamma"],
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 2 and "--grid" in out.stderr and "Traceback" not in out.stderr


def test_relaxed_variant_keeps_the_walk_and_nears_the_bound():
    from walkopt.analysis.controller_kinds import controller_params
    from walkopt.simulation.closed_loop import simulate

    relaxed = controller_params(Params(), "relaxed")
    assert relaxed.footsteps.relaxed_weight > 0
    a, b = simulate(Params()), simulate(relaxed)
    assert (a.states == b.states).all() and (a.footsteps == b.footsteps).all()  # unperturbed: same
    bound = viability_bound(Params(), 90, 1.95, footsteps_free=True).max_dv_mps
    adaptive = push_tolerance(with_mode(Params(), "adaptive"), 90, 1.95).max_dv_mps
    closer = push_tolerance(relaxed, 90, 1.95).max_dv_mps
    assert adaptive < closer <= bound + 1e-9
    assert closer >= 0.98 * bound
