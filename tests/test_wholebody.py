"""Whole-body playback without a browser: the robot's LIPM parameters, swing feet, IK accuracy
over the paper's three scenarios, reported non-convergence, animation transforms, the view CLI."""

from __future__ import annotations

import argparse
import dataclasses
import functools

import numpy as np
import pytest

from walkopt.analysis.scenario_run import run_scenario
from walkopt.cli import main
from walkopt.cli.view import add_view_parser, parse_compare, view_params
from walkopt.config import Params
from walkopt.exceptions import ConfigError, UnknownNameError
from walkopt.gait.timing import GaitTiming
from walkopt.viz.meshcat_scene import decompose
from walkopt.wholebody.ik import Targets, WholeBodyIK
from walkopt.wholebody.robot import lipm_robot_params, load_humanoid
from walkopt.wholebody.swing import foot_trajectories, minimum_jerk, swing_height
from walkopt.wholebody.targets import targets_from_result


@functools.cache
def talos():
    return load_humanoid("talos")


@functools.cache
def talos_params() -> Params:
    return dataclasses.replace(Params(), robot=lipm_robot_params(talos()))


@functools.cache
def talos_run(scenario: str, mode: str):
    return run_scenario(talos_params(), scenario, mode)


@functools.cache
def talos_ik(scenario: str, mode: str):
    targets, feet = targets_from_result(talos_run(scenario, mode), rate_hz=50.0)
    return targets, feet, WholeBodyIK(talos()).solve(targets)


def test_talos_sets_the_lipm_parameters() -> None:
    r = talos_params().robot
    assert r.com_height == pytest.approx(0.877, abs=0.002)  # half-sitting CoM above the soles
    assert r.mass == pytest.approx(90.27, abs=0.05)
    # the sole from the ankle collision mesh's lowest vertices: 0.211 m x 0.124 m
    assert (r.foot_length, r.foot_width) == pytest.approx((0.211, 0.124), abs=0.002)
    poly = np.array(r.sole)
    assert poly.shape == (4, 2) and poly[:, 0].min() < 0 < poly[:, 0].max()


def test_posture_stands_on_the_ground_and_unknown_robot_is_named() -> None:
    p = talos().placements(talos().q_posture)
    assert p["left_sole"][2] == pytest.approx(0, abs=1e-9)
    assert p["left_sole"][1] - p["right_sole"][1] == pytest.approx(0.17, abs=1e-3)
    with pytest.raises(UnknownNameError, match="talos"):
        load_humanoid("hal9000")


def test_romeo_loads_with_meshes() -> None:
    romeo = load_humanoid("romeo")
    assert len(romeo.visual_model.geometryObjects) > 20
    r = lipm_robot_params(romeo)
    assert 0.5 < r.com_height < 0.8 and 30 < r.mass < 50


def test_swing_profile_is_smooth_and_flat_at_contact() -> None:
    s = np.linspace(0, 1, 2001)
    z = swing_height(s, 0.05)
    assert z.max() == pytest.approx(0.05) and s[np.argmax(z)] == pytest.approx(0.5)
    dz = np.gradient(z, s)
    assert abs(z[0]) < 1e-12 and abs(z[-1]) < 1e-12 and abs(dz[0]) < 1e-6 and abs(dz[-1]) < 1e-6
    w = minimum_jerk(s)
    assert w[0] == 0 and w[-1] == 1 and np.all(np.diff(w) >= 0)


def test_feet_follow_the_run() -> None:
    r = talos_run("lateral-push", "adaptive")
    feet = foot_trajectories(r, r.fine_times[::4], apex_height=0.07)
    # on the ground exactly when in contact, and in the air up to the apex between
    assert np.all(feet.position[feet.in_contact][:, 2] == 0)
    assert feet.position[..., 2].max() == pytest.approx(0.07, abs=2e-3)
    timing = GaitTiming.from_params(r.params.gait)
    # at every touchdown the foot is where the run says it landed
    for j in range(2, len(r.footsteps)):
        t = timing.touchdown(j) * timing.T
        i = int(np.argmin(np.abs(feet.times - t)))
        foot = 1 if j % 2 == 0 else 0
        np.testing.assert_allclose(feet.position[i, foot, :2], r.footsteps[j], atol=1e-9)


@pytest.mark.parametrize(
    ("scenario", "mode"),
    [
        ("walk", "adaptive"),
        ("lateral-push", "adaptive"),
        ("diagonal-push", "adaptive"),
        ("walk", "fixed"),
    ],
)
def test_ik_tracks_the_plan(scenario: str, mode: str) -> None:
    """Every 50 Hz frame (none skipped): feet within 1 mm, CoM within 5 mm, limits kept."""
    targets, _, traj = talos_ik(scenario, mode)
    s = traj.summary()
    print(scenario, mode, s)
    assert s["not_converged"] == 0
    assert traj.foot_position_error.max() < 1e-3
    assert traj.foot_orientation_error.max() < 1e-3
    assert traj.com_error.max() < 5e-3
    model = talos().model
    # joint limits checked here independently of the solver's own bookkeeping
    q = traj.q[:, 7:]
    assert np.all(q >= model.lowerPositionLimit[7:] - 1e-12)
    assert np.all(q <= model.upperPositionLimit[7:] + 1e-12)
    # and the errors are real: recompute the CoM of a few frames with Pinocchio
    import pinocchio as pin

    data = model.createData()
    for i in range(0, len(traj.q), 50):
        c = pin.centerOfMass(model, data, traj.q[i])
        assert np.linalg.norm(c - targets.com[i]) < 5e-3


def test_ik_reports_the_fall_it_cannot_track() -> None:
    """Fixed footsteps fall after the lateral push: those frames are reported, not hidden."""
    _, _, traj = talos_ik("lateral-push", "fixed")
    s = traj.summary()
    assert s["not_converged"] > 0 and s["first_not_converged_time_s"] > 1.95  # after the push
    assert s["max_com_error_m"] > 5e-3
    assert s["max_limit_violation"] == 0.0  # limits kept even then


def test_ik_unreachable_target_is_not_converged() -> None:
    h = talos()
    p = h.placements(h.q_posture)
    feet = np.array([p["left_sole"], p["right_sole"]])[None]
    com = np.array([[1.0, 0.0, 0.88]])  # 1 m ahead of the feet
    traj = WholeBodyIK(h).solve(Targets(np.zeros(1), com, feet, np.zeros((1, 2))))
    assert not traj.converged[0] and traj.com_error[0] > 0.1


def test_mirrored_transform_decomposes_like_threejs() -> None:
    import pinocchio as pin

    R = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    T = np.eye(4)
    T[:3, :3] = R @ np.diag([1.0, -1.0, 1.0])
    T[:3, 3] = [0.1, 0.2, 0.3]
    p, q, s = decompose(T)
    x, y, z, w = q
    Rq = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(Rq @ np.diag(s), T[:3, :3], atol=1e-12)
    assert s[0] == pytest.approx(-1.0) and np.linalg.det(Rq) == pytest.approx(1.0)


def test_view_cli_rejects_bad_input(capsys) -> None:
    with pytest.raises(ConfigError, match="--compare"):
        parse_compare("fixed,sideways")
    with pytest.raises(ConfigError, match="--compare"):
        parse_compare("linear,adaptive")  # one run under two names
    assert parse_compare("linear, nonlinear") == ["linear", "nonlinear"]
    assert main(["view", "--scenario", "lateral-push", "--compare", "fixed,fixed"]) == 2
    assert main(["view", "--scenario", "moonwalk", "--html", "x.html"]) == 2
    assert main(["view", "--scenario", "walk", "--robot", "hal9000", "--html", "x.html"]) == 2
    assert main(["view", "--scenario", "walk", "--apex", "2", "--html", "x.html"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and all(line.startswith("walkopt: error: ") for line in err)


def test_view_parser_registers_on_any_subparsers() -> None:
    parser = argparse.ArgumentParser()
    add_view_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["view", "--scenario", "walk", "--html", "a.html", "--set", "a.b=1"])
    assert (args.scenario, args.compare, str(args.html), args.set) == (
        "walk",
        "fixed,linear",
        "a.html",
        ["a.b=1"],
    )


def test_view_params_robot_from_model_unless_set() -> None:
    p = view_params(None, ["gait.steps=4"], talos())
    assert p.robot.com_height == talos_params().robot.com_height and p.gait.steps == 4
    p = view_params(None, ["robot.com_height=0.8", "robot.foot_length=0.25"], talos())
    assert p.robot.com_height == 0.8 and p.robot.foot_length == 0.25 and p.robot.sole == ()
    assert p.robot.mass == talos_params().robot.mass


def test_view_html_written(tmp_path, capsys) -> None:
    import json
    import re

    out = tmp_path / "walk.html"
    argv = ["view", "--scenario", "walk", "--compare", "linear,nonlinear", "--html", str(out)]
    assert main(argv + ["--set", "gait.steps=2", "--camera", "side", "--follow"]) == 0
    page = out.read_text()
    assert out.stat().st_size > 3e6 and "<script src=" not in page  # self-contained
    assert "wrote" in capsys.readouterr().out
    # the summaries of the very runs played, with their parameters
    summary = json.loads((tmp_path / "walk.summary.json").read_text())
    assert set(summary["runs"]) == {"linear", "nonlinear"}
    assert summary["runs"]["linear"]["parameters"]["robot"]["com_height"] == pytest.approx(
        talos_params().robot.com_height
    )
    # each distinct mesh file once: two robots, one table of meshes
    table = json.loads(re.search(r"const WALKOPT_MESHES = (\[.*?\]);\n", page).group(1))
    distinct = {m[1] for m in table}
    assert len(table) == len(distinct) <= len(set(mesh_files())) < len(mesh_files())
    assert "_meshfile" in page or "WALKOPT_COMMANDS" in page


def mesh_files() -> list[str]:
    return [o.meshPath for o in talos().visual_model.geometryObjects]


def test_view_rejects_bad_options(tmp_path) -> None:
    base = ["view", "--scenario", "walk", "--html", str(tmp_path / "x.html")]
    assert main([*base, "--camera", "fisheye"]) == 2
    assert main([*base, "--video", "x.avi"]) == 2
    assert main([*base, "--video", "x.gif", "--video-size", "10x10"]) == 2
    assert not list(tmp_path.iterdir())  # refused before any work


def test_view_help_lists_every_scenario(capsys) -> None:
    from walkopt.simulation.scenarios import SCENARIOS

    assert main(["view", "--help"]) == 0
    text = "".join(capsys.readouterr().out.split())  # argparse wraps lines at hyphens
    assert all(name in text for name in SCENARIOS)


def test_constant_tracks_dropped_and_labels_kept() -> None:
    from walkopt.viz.meshcat_scene import SceneOptions, prepare_playbacks, scene_commands

    results = {"linear": talos_run("walk", "adaptive")}
    pbs = prepare_playbacks(results, talos(), SceneOptions())
    cmds = scene_commands(pbs, talos(), SceneOptions(), progress=lambda _: None)
    anim = cmds[-1]
    assert anim["type"] == "set_animation" and anim["options"]["play"] is False
    names = [t["name"] for a in anim["animations"] for t in a["clip"]["tracks"]]
    # Talos' meshes never change scale while walking: no scale track but the support markers'
    scaled = [
        a["path"]
        for a in anim["animations"]
        if any(t["name"] == ".scale" for t in a["clip"]["tracks"])
    ]
    assert scaled and all("/support/" in p for p in scaled), scaled
    assert names.count(".position") > 50
    meta = next(c for c in cmds if c.get("path") == "/walkopt_meta")
    assert '"name": "linear"' in meta["value"]


def test_view_serves_until_stopped_and_stops_its_server(tmp_path) -> None:
    import signal
    import subprocess
    import sys
    import urllib.error
    import urllib.request

    argv = [sys.executable, "-m", "walkopt", "view", "--scenario", "walk"]
    argv += ["--compare", "adaptive", "--set", "gait.steps=2"]
    with open(tmp_path / "stderr", "wb") as err:
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=err, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("serving http://127.0.0.1:"), (tmp_path / "stderr").read_text()
        url = line.split()[1]
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"meshcat" in page.read().lower()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    with pytest.raises(urllib.error.URLError):  # the server went with it
        urllib.request.urlopen(url, timeout=5)


def test_contrast_figure_and_outcomes(tmp_path) -> None:
    from walkopt.viz.plots import outcome, plot_contrast

    walk = talos_run("walk", "adaptive")
    pushed = talos_run("lateral-push", "fixed")
    assert outcome(walk) == "walked"  # not "recovered": nothing was pushed
    assert outcome(pushed).startswith("fell at ")
    assert outcome(talos_run("lateral-push", "adaptive")) == "recovered from the push"
    path = plot_contrast(
        {"fixed": pushed, "linear": talos_run("lateral-push", "adaptive")}, tmp_path / "c.png"
    )
    assert path.stat().st_size > 20_000


def test_camera_presets_and_what_a_fall_looks_like() -> None:
    from walkopt.geometry.sole import Sole
    from walkopt.viz.meshcat_scene import SceneOptions, camera_preset, prepare_playbacks, tip_over

    runs = {
        "fixed": talos_run("lateral-push", "fixed"),
        "linear": talos_run("lateral-push", "adaptive"),
    }
    pbs = prepare_playbacks(runs, talos(), SceneOptions())
    assert camera_preset(pbs)[0] == "behind"  # a lateral push is seen from behind
    fixed, linear = pbs
    assert fixed.tips_over and fixed.fell_at == pytest.approx(runs["fixed"].diverged)
    assert not linear.tips_over and linear.fell_at is None
    assert fixed.shown_frames < len(fixed.trajectory.q)  # the IK's lost frames are not played
    pivot, d = tip_over(fixed, Sole.from_robot(fixed.result.params.robot))
    assert d[1] > 0.5 and pivot[2] == 0  # pushed to the left, it tips over a left edge
    turn = view_params(None, [], talos(), "sharp-turn")
    pbs = prepare_playbacks({"linear": run_scenario(turn, "sharp-turn", "adaptive")}, talos())
    assert camera_preset(pbs)[0] == "above"  # a turn is seen from above


def test_overlay_puts_the_runs_on_one_spot_ghosted() -> None:
    import json

    from walkopt.viz.meshcat_scene import SceneOptions, prepare_playbacks, scene_commands

    options = SceneOptions(overlay=True)
    runs = {"linear": talos_run("walk", "adaptive"), "fixed": talos_run("walk", "fixed")}
    pbs = prepare_playbacks(runs, talos(), options)
    assert [pb.ghost for pb in pbs] == [False, True]
    np.testing.assert_array_equal(pbs[0].offset, pbs[1].offset)
    cmds = scene_commands(pbs, talos(), options, progress=lambda _: None)
    meta = json.loads(next(c for c in cmds if c.get("path") == "/walkopt_meta")["value"])
    assert [r["ghost"] for r in meta["runs"]] == [False, True]
    footprints = {c["path"].split("/")[3] for c in cmds if "/footprints/" in c.get("path", "")}
    assert footprints == {"linear"}  # one set of footprints
