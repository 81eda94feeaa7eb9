"""A real headless Chromium (Debian's chromium + chromium-driver, installed by .ci/run) on the
exported HTML and on the live meshcat server page: meshes loaded, robot pixels where the model
says, hiding the robot removes them, two timeline positions differ, mirrored meshes drawn right.

Screenshots are kept in out/test-artifacts/browser/. Never skipped: a missing browser fails.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from walkopt.analysis.scenario_run import run_scenario
from walkopt.config import Params
from walkopt.viz.browser import Browser
from walkopt.viz.meshcat_scene import ROOT, SceneOptions, build_scene, prepare_playbacks, save_html
from walkopt.viz.meshcat_server import MeshcatServer
from walkopt.wholebody.robot import lipm_robot_params, load_humanoid

ARTIFACTS = Path(__file__).resolve().parents[1] / "out" / "test-artifacts" / "browser"
T1, T2 = 1.2, 6.0  # [s] two timeline positions: the start of the walk, and well into it


@pytest.fixture(scope="module")
def scene():
    humanoid = load_humanoid("talos")
    params = dataclasses.replace(Params(), robot=lipm_robot_params(humanoid))
    results = {m: run_scenario(params, "lateral-push", m) for m in ("fixed", "adaptive")}
    playbacks = prepare_playbacks(results, humanoid, SceneOptions())
    return humanoid, playbacks


@pytest.fixture
def browser():
    b = Browser(800, 600)
    yield b
    b.close()


def _robot_points(humanoid, q: np.ndarray) -> np.ndarray:
    """World positions (G, 3) of every visual mesh origin at q: where the robot must be drawn."""
    import pinocchio as pin

    model, vmodel = humanoid.model, humanoid.visual_model
    data, vdata = model.createData(), pin.GeometryData(vmodel)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, vmodel, vdata)
    return np.array([vdata.oMg[g].translation for g in range(len(vmodel.geometryObjects))])


def _q_at(pb, t: float) -> np.ndarray:
    i = min(int(round(t * pb.rate_hz)), len(pb.trajectory.q) - 1)  # a fall holds its last frame
    return pb.trajectory.q[i]


def _box(pixels: np.ndarray, shape: tuple[int, int], pad: int = 30) -> np.ndarray:
    """Boolean mask (H, W) of the padded bounding box of ``pixels`` (P, 2) [x, y]."""
    mask = np.zeros(shape, dtype=bool)
    x0, y0 = np.floor(pixels.min(axis=0)).astype(int) - pad
    x1, y1 = np.ceil(pixels.max(axis=0)).astype(int) + pad
    mask[max(y0, 0) : max(y1, 0), max(x0, 0) : max(x1, 0)] = True
    return mask


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 40


def _check_page(b: Browser, humanoid, playbacks, out: Path) -> None:
    n_meshes = len(humanoid.visual_model.geometryObjects) * len(playbacks)
    waited = b.wait_until_loaded(n_meshes)
    print(f"{out.name}: {n_meshes} meshes loaded in {waited:.1f} s")
    b.prepare()

    # Mirrored meshes: the matrix the browser built from the position/quaternion/scale tracks at
    # frame 0 is the one Pinocchio gives (scale (1, -1, 1) included).
    import pinocchio as pin

    pb = playbacks[-1]
    b.seek(0.0)
    vmodel = humanoid.visual_model
    data, vdata = humanoid.model.createData(), pin.GeometryData(vmodel)
    pin.forwardKinematics(humanoid.model, data, pb.trajectory.q[0])
    pin.updateGeometryPlacements(humanoid.model, data, vmodel, vdata)
    mirrored = [g for g, o in enumerate(vmodel.geometryObjects) if np.prod(o.meshScale) < 0]
    assert mirrored, "Talos has mirrored right-limb meshes"
    for g in mirrored:
        name = vmodel.geometryObjects[g].name
        path = ["meshcat", *ROOT.split("/"), pb.label, "robot", "visuals", name]
        shown = (
            np.array(
                b.js("return viewer.scene_tree.find(arguments[0]).object.matrix.elements;", path)
            )
            .reshape(4, 4)
            .T
        )  # three.js stores column-major
        expected = vdata.oMg[g].homogeneous @ np.diag([*vmodel.geometryObjects[g].meshScale, 1])
        np.testing.assert_allclose(shown, expected, atol=1e-5, err_msg=name)

    b.seek(T1)
    shot_t1 = b.screenshot(out / "t1.png")
    for pb in playbacks:
        b.set_visible(f"/meshcat/{ROOT}/{pb.label}/robot", False)
    hidden = b.screenshot(out / "t1_robots_hidden.png")
    for pb in playbacks:
        b.set_visible(f"/meshcat/{ROOT}/{pb.label}/robot", True)
    b.seek(T2)
    shot_t2 = b.screenshot(out / "t2.png")
    shape = shot_t1.shape[:2]

    robot = _changed(shot_t1, hidden)
    boxes = np.zeros(shape, dtype=bool)
    for pb in playbacks:
        frame = f"/meshcat/{ROOT}/{pb.label}"
        px = b.project(_robot_points(humanoid, _q_at(pb, T1)), frame)
        box = _box(px, shape)
        boxes |= box
        inside = int((robot & box).sum())
        print(f"{pb.label}: {inside} robot pixels inside the projected robot box")
        assert inside > 1500, f"{pb.label}: robot not drawn where the model is ({inside} px)"
    stray = int((robot & ~boxes).sum())
    assert stray < 0.02 * robot.sum(), f"hiding the robots changed {stray} px outside them"
    # Hiding removed the robot's own (dark) pixels inside its boxes.
    dark_t1 = int(((shot_t1.max(axis=2) < 50) & boxes).sum())
    dark_hidden = int(((hidden.max(axis=2) < 50) & boxes).sum())
    print(f"dark pixels in the robot boxes: {dark_t1} shown, {dark_hidden} hidden")
    assert dark_t1 > 1000 and dark_hidden < 0.05 * dark_t1

    # Another timeline position, another frame: the adaptive robot walked forward on screen.
    moved = _changed(shot_t1, shot_t2)
    assert moved.sum() > 2000, f"t = {T1} s and t = {T2} s look the same ({moved.sum()} px)"
    pb = playbacks[-1]
    frame = f"/meshcat/{ROOT}/{pb.label}"
    c1 = b.project(_robot_points(humanoid, _q_at(pb, T1)), frame).mean(axis=0)
    c2 = b.project(_robot_points(humanoid, _q_at(pb, T2)), frame).mean(axis=0)
    box2 = _box(b.project(_robot_points(humanoid, _q_at(pb, T2)), frame), shape)
    assert np.linalg.norm(c2 - c1) > 20, "the robot should have moved across the screen"
    assert (moved & box2).sum() > 1500, "the robot is not drawn at its t2 position"


def test_exported_html_in_chromium(scene, browser, tmp_path) -> None:
    humanoid, playbacks = scene
    out = ARTIFACTS / "static"
    html = save_html(playbacks, humanoid, out / "playback.html", progress=lambda _: None)
    size_mb = html.stat().st_size / 1e6
    print(f"static HTML: {size_mb:.1f} MB")
    assert "MeshCat.Viewer" in html.read_text()[:2_000_000] or size_mb > 1
    browser.open(html.as_uri())
    _check_page(browser, humanoid, playbacks, out)


def test_live_server_page_in_chromium(scene, browser) -> None:
    humanoid, playbacks = scene
    out = ARTIFACTS / "live"
    with MeshcatServer(out / "server.log") as server:
        build_scene(server.visualizer(), playbacks, humanoid, progress=lambda _: None)
        browser.open(server.web_url)
        _check_page(browser, humanoid, playbacks, out)
        pid = server.pid
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)  # the server's whole group is gone


def test_server_stopped_when_the_block_fails(tmp_path) -> None:
    with pytest.raises(RuntimeError, match="boom"), MeshcatServer(tmp_path / "log") as server:
        pid = server.pid
        assert server.running
        raise RuntimeError("boom")
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)
