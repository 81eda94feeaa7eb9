"""A real headless Chromium (Debian's chromium + chromium-driver, installed by .ci/run) on the
exported contrast playback (diagonal push between the two push tolerances: linear MPC falls,
nonlinear recovers) and on the live meshcat server page.

What a user sees is checked in pixels and in the page's own scene graph: the first frame is the
t = 0 pose, paused, within 5 s; the soles lie on the drawn floor; the two robots do not hide each
other; the push arrow is drawn at the push and gone 1 s later; the fallen robot lies down (red,
labelled); mirrored meshes are drawn right; the page is under 12 MB; the video has its frames.

Screenshots are kept in out/test-artifacts/browser/. Never skipped: a missing browser fails.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from walkopt.analysis.scenario_run import run_scenario
from walkopt.cli.view import MODES, view_params
from walkopt.viz.browser import Browser
from walkopt.viz.meshcat_scene import (
    ROOT,
    SceneOptions,
    build_scene,
    prepare_playbacks,
    push_window,
    save_html,
)
from walkopt.viz.meshcat_server import MeshcatServer
from walkopt.wholebody.robot import load_humanoid

ARTIFACTS = Path(__file__).resolve().parents[1] / "out" / "test-artifacts" / "browser"
CONTRAST = ["push.time=2.15", "push.dv=0.154"]  # diagonal-push, between the two tolerances


@pytest.fixture(scope="module")
def scene():
    humanoid = load_humanoid("talos")
    params = view_params(None, CONTRAST, humanoid, "diagonal-push")
    results = {n: run_scenario(params, "diagonal-push", MODES[n]) for n in ("linear", "nonlinear")}
    assert results["linear"].summary["fell"] and not results["nonlinear"].summary["fell"]
    options = SceneOptions(title="diagonal-push: linear vs nonlinear")
    playbacks = prepare_playbacks(results, humanoid, options)
    html = save_html(playbacks, humanoid, ARTIFACTS / "static" / "playback.html", lambda _: None)
    return humanoid, playbacks, options, html


@pytest.fixture(scope="module")
def page(scene):
    """The exported page open in Chromium, ready; the time to its first frame [s]."""
    b = Browser(800, 600)
    try:
        b.open(scene[3].as_uri())
        ready_s = b.wait_until_ready()
        b.prepare()
        yield b, ready_s
    finally:
        b.close()


def _visual_placements(humanoid, q: np.ndarray) -> list[np.ndarray]:
    import pinocchio as pin

    model, vmodel = humanoid.model, humanoid.visual_model
    data, vdata = model.createData(), pin.GeometryData(vmodel)
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, vmodel, vdata)
    return [
        vdata.oMg[g].homogeneous @ np.diag([*o.meshScale, 1.0])
        for g, o in enumerate(vmodel.geometryObjects)
    ]


def _node_matrix(b: Browser, path: list[str]) -> np.ndarray:
    e = b.js("return viewer.scene_tree.find(arguments[0]).object.matrix.elements;", path)
    return np.array(e).reshape(4, 4).T  # three.js stores column-major


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).sum(axis=2) > 40


def _robot_mask(b: Browser, label: str, shot: np.ndarray, name: str) -> np.ndarray:
    """Pixels of robot ``label`` in ``shot``: those that change when it is hidden."""
    b.set_visible(f"/meshcat/{ROOT}/{label}/robot", False)
    hidden = b.screenshot(ARTIFACTS / "static" / f"{name}_{label}_hidden.png")
    b.set_visible(f"/meshcat/{ROOT}/{label}/robot", True)
    return _changed(shot, hidden)


def _bbox(mask: np.ndarray) -> tuple[int, int]:
    """(width, height) [px] of the pixels in ``mask``."""
    ys, xs = np.nonzero(mask)
    return int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


def test_first_frame_is_t0_paused_and_fast(scene, page) -> None:
    humanoid, playbacks, _, _ = scene
    b, ready_s = page
    print(f"first frame after {ready_s:.2f} s (page time)")
    assert ready_s < 5.0, f"first frame after {ready_s:.1f} s"
    assert b.time() == 0.0
    duration = b.duration()
    assert duration == pytest.approx(
        (max(len(pb.trajectory.q) for pb in playbacks) - 1) / 50, abs=0.021
    )
    scrubber = b.js(
        "return [viewer.animator.time_scrubber.__min, viewer.animator.time_scrubber.__max];"
    )
    assert scrubber == pytest.approx([0.0, duration])
    first = b.screenshot(ARTIFACTS / "static" / "first_frame.png")
    # not playing: a second later it is the same picture
    time.sleep(1.0)
    b.settle()
    again = b.screenshot(ARTIFACTS / "static" / "first_frame_again.png")
    assert _changed(first, again).sum() < 50, "the page is playing on its own"
    # every mesh where Pinocchio puts it at q0, mirrored ones included
    for pb in playbacks:
        expected = _visual_placements(humanoid, pb.trajectory.q[0])
        for g, o in enumerate(humanoid.visual_model.geometryObjects):
            path = ["meshcat", *ROOT.split("/"), pb.label, "robot", "visuals", o.name]
            np.testing.assert_allclose(
                _node_matrix(b, path), expected[g], atol=1e-5, err_msg=o.name
            )
    assert any(np.prod(o.meshScale) < 0 for o in humanoid.visual_model.geometryObjects)
    # and t = 2 s is another picture
    b.seek(2.0)
    later = b.screenshot(ARTIFACTS / "static" / "t2.png")
    assert _changed(first, later).sum() > 2000
    b.seek(0.0)
    back = b.screenshot(ARTIFACTS / "static" / "t0_sought.png")
    assert _changed(first, back).sum() < 50


def test_soles_on_the_drawn_floor(scene, page) -> None:
    humanoid, playbacks, _, _ = scene
    b, _ = page
    b.seek(0.0)
    # the lowest point of every robot's meshes and the grid's plane, in meshcat's z-up world
    heights = b.js(
        """
        const root = viewer.scene_tree.find(["meshcat"]).object;
        root.updateMatrixWorld(true);
        const inv = root.matrixWorld.clone().invert();
        const out = {};
        const V = viewer.camera.position.constructor;
        const grid = viewer.scene_tree.find(["Grid"]).object;
        grid.updateMatrixWorld(true);
        out.grid = new V(0, 0, 0).applyMatrix4(grid.matrixWorld).applyMatrix4(inv).z;
        out.grid_visible = grid.visible && viewer.scene_tree.find(["Grid"]).object.visible;
        for (const label of arguments[0]) {
          let low = 1e9;
          viewer.scene_tree.find(["meshcat", "playback", label, "robot"]).object.traverse(o => {
            if (!o.isMesh) return;
            const pos = o.geometry.attributes.position;
            for (let i = 0; i < pos.count; i += 7) {
              const v = new V().fromBufferAttribute(pos, i).applyMatrix4(o.matrixWorld).applyMatrix4(inv);
              low = Math.min(low, v.z);
            }
          });
          out[label] = low;
        }
        return out;
        """,
        [pb.label for pb in playbacks],
    )
    print(heights)
    assert heights["grid_visible"]
    for pb in playbacks:
        assert abs(heights[pb.label] - heights["grid"]) < 0.01, heights


def test_robots_do_not_hide_each_other(scene, page) -> None:
    _, playbacks, _, _ = scene
    b, _ = page
    for t in (0.0, 2.1, 6.0):
        b.seek(t)
        shot = b.screenshot(ARTIFACTS / "static" / f"both_{t:.1f}.png")
        masks = [_robot_mask(b, pb.label, shot, f"t{t:.1f}") for pb in playbacks]
        sizes = [int(m.sum()) for m in masks]
        overlap = int((masks[0] & masks[1]).sum())
        print(f"t = {t}: robot pixels {sizes}, overlap {overlap}")
        assert min(sizes) > 1500, f"t = {t}: a robot is (almost) not drawn: {sizes}"
        assert overlap < 0.01 * min(sizes), f"t = {t}: the robots overlap on {overlap} px"


def test_push_arrow_only_around_the_push(scene, page) -> None:
    _, playbacks, _, _ = scene
    b, _ = page
    pb = playbacks[0]
    t_push = pb.result.push.time
    assert push_window(pb)[1] < t_push + 1.0
    arrow = f"/meshcat/{ROOT}/{pb.label}/push/arrow"
    drawn, huds = [], []
    for t in (t_push, t_push + 1.0):
        b.seek(t)
        huds.append(b.js("return document.getElementById('walkopt-hud').textContent;"))
        shot = b.screenshot(ARTIFACTS / "static" / f"push_{t:.2f}.png")
        b.set_visible(arrow, False)
        hidden = b.screenshot(ARTIFACTS / "static" / f"push_{t:.2f}_hidden.png")
        b.set_visible(arrow, True)
        arrow_px = _changed(shot, hidden)
        yellow = (shot[..., 0] > 180) & (shot[..., 1] > 150) & (shot[..., 2] < 90)
        drawn.append((int(arrow_px.sum()), int((arrow_px & yellow).sum())))
    print("arrow pixels (all, yellow) at the push and 1 s later:", drawn)
    assert drawn[0][0] > 300 and drawn[0][1] > 0.5 * drawn[0][0], "no push arrow at the push"
    assert drawn[1][0] < 10, "the push arrow is still drawn 1 s later"
    assert "PUSH" in huds[0].splitlines()[1] and "PUSH" not in huds[1].splitlines()[1], huds


def test_fall_is_shown_as_a_fall(scene, page) -> None:
    _, playbacks, _, _ = scene
    b, _ = page
    fallen = next(pb for pb in playbacks if pb.tips_over)
    b.seek(1.0)
    standing = b.screenshot(ARTIFACTS / "static" / "standing.png")
    up = _robot_mask(b, fallen.label, standing, "standing")
    b.seek(b.duration())
    down_shot = b.screenshot(ARTIFACTS / "static" / "fallen.png")
    down = _robot_mask(b, fallen.label, down_shot, "fallen")
    (w_up, h_up), (w_down, h_down) = _bbox(up), _bbox(down)
    print(f"{fallen.label}: standing {w_up}x{h_up} px, fallen {w_down}x{h_down} px")
    assert h_down < 0.6 * h_up, "the fallen robot does not lie down"
    # tinted red: its pixels are redder than when it stood
    red = lambda shot, m: float((shot[m][:, 0].astype(int) - shot[m][:, 1:].mean(axis=1)).mean())  # noqa: E731
    assert red(down_shot, down) > red(standing, up) + 30
    labels = b.js(
        "return [...document.querySelectorAll('.walkopt-label')].map(e => e.textContent);"
    )
    assert any(f"{fallen.label}  FELL at" in s for s in labels), labels


def test_html_is_light(scene) -> None:
    html = scene[3]
    size_mb = html.stat().st_size / 1e6
    print(f"contrast HTML: {size_mb:.1f} MB")
    assert size_mb < 12.0
    text = html.read_text()
    assert "<script src=" not in text and "http://" not in text.replace("http://www.w3.org", "")


def test_video_has_its_frames(scene, page, tmp_path) -> None:
    from walkopt.viz.video import count_frames, record_video

    humanoid, playbacks, options, _ = scene
    path = tmp_path / "playback.mp4"
    n = record_video(playbacks, humanoid, path, options, 2.0, 320, 192, lambda _: None)
    expected = int(np.floor(page[0].duration() * 2.0 + 1e-6)) + 1  # 0, 0.5, ... s, the end included
    print(f"video: {n} frames written, {count_frames(path)} in the file, {expected} expected")
    assert n == expected and count_frames(path) == expected


def test_live_server_page_in_chromium(scene) -> None:
    humanoid, playbacks, options, _ = scene
    with MeshcatServer() as server, Browser(800, 600) as b:
        build_scene(server.visualizer(), playbacks, humanoid, lambda _: None, options)
        b.open(server.page_url)
        ready_s = b.wait_until_ready()
        print(f"live page: first frame after {ready_s:.2f} s")
        assert ready_s < 5.0, f"live page: first frame after {ready_s:.1f} s"
        assert b.time() == 0.0
        b.prepare()
        shot = b.screenshot(ARTIFACTS / "live" / "t0.png")
        for pb in playbacks:
            assert _robot_mask(b, pb.label, shot, "live").sum() > 1500
        pb = playbacks[-1]
        path = ["meshcat", *ROOT.split("/"), pb.label, "robot", "visuals"]
        name = humanoid.visual_model.geometryObjects[0].name
        np.testing.assert_allclose(
            _node_matrix(b, [*path, name]),
            _visual_placements(humanoid, pb.trajectory.q[0])[0],
            atol=1e-5,
        )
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
