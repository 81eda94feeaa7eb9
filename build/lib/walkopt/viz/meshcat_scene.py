"""Whole-body playback of closed-loop runs in meshcat: the robot on meshcat's timeline, the planned
and reference footprints, CoM and CoP traces, the support sole with its safety margin, the push.

Several runs (fixed vs adaptive footsteps) are placed side by side, each under
``/meshcat/playback/<label>`` offset along y. Every animated node gets position, quaternion *and*
scale tracks: Talos' right limbs are mirrored meshes (scale (1, -1, 1)), and a transform split into
position and quaternion alone would draw them wrong in every frame. The split follows three.js
(``Matrix4.decompose``: the x scale carries the sign of the determinant), so the browser rebuilds
exactly the matrix Pinocchio gives.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from walkopt.geometry.sole import Sole, rotation
from walkopt.simulation.closed_loop import SimulationResult
from walkopt.wholebody.ik import IKSettings, IKTrajectory, WholeBodyIK
from walkopt.wholebody.robot import Humanoid, load_humanoid
from walkopt.wholebody.swing import FootTrajectories
from walkopt.wholebody.targets import targets_from_result

ROOT = "playback"
COLORS = {"fixed": 0xE07020, "adaptive": 0x2070E0, "nonlinear": 0x20A050}
OTHER_COLORS = (0xA03090, 0x808020, 0x20A0A0)
REFERENCE_COLOR = 0x606060
COM_COLOR = 0xD02020
COP_COLOR = 0x2040C0
PUSH_COLOR = 0xE0C000


@dataclass(frozen=True)
class Playback:
    """One run ready to draw.

    Attributes:
        label: its name in the scene (``fixed``, ``adaptive``, ...).
        result: the closed-loop run.
        trajectory: its whole-body motion (IK) at ``rate_hz``.
        feet: the foot targets (swing trajectories and contacts) of ``trajectory``.
        offset: (3,) where its origin sits in the scene [m].
        rate_hz: playback frame rate [Hz].
    """

    label: str
    result: SimulationResult
    trajectory: IKTrajectory
    feet: FootTrajectories
    offset: np.ndarray
    rate_hz: float


@dataclass(frozen=True)
class SceneOptions:
    """How the scene is built.

    Attributes:
        robot: key of :data:`walkopt.wholebody.robot.ROBOTS`.
        rate_hz: IK and animation frame rate [Hz] (50 or more).
        apex_height: swing-foot apex [m].
        spacing: lateral distance between the runs shown side by side [m].
        ik: IK settings.
    """

    robot: str = "talos"
    rate_hz: float = 50.0
    apex_height: float = 0.05
    spacing: float = 1.5
    ik: IKSettings = field(default_factory=IKSettings)


def prepare_playbacks(
    results: dict[str, SimulationResult],
    humanoid: Humanoid | None = None,
    options: SceneOptions | None = None,
) -> list[Playback]:
    """IK of every run in ``results`` (label -> run), offsets for side-by-side display."""
    options = options or SceneOptions()
    humanoid = humanoid or load_humanoid(options.robot)
    ik = WholeBodyIK(humanoid, options.ik)
    out = []
    for i, (label, result) in enumerate(results.items()):
        targets, feet = targets_from_result(result, options.rate_hz, options.apex_height)
        offset = np.array([0.0, -i * options.spacing, 0.0])
        out.append(Playback(label, result, ik.solve(targets), feet, offset, options.rate_hz))
    return out


# --- transforms and animation tracks -------------------------------------------------------------


def decompose(T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(position (3,), quaternion [x, y, z, w] (4,), scale (3,)) of a 4x4 ``T`` as three.js does."""
    import pinocchio as pin

    A = T[:3, :3]
    scale = np.linalg.norm(A, axis=0)
    if np.linalg.det(A) < 0:
        scale[0] = -scale[0]
    R = A / scale
    quat = pin.Quaternion(R).coeffs()  # x, y, z, w
    return T[:3, 3].copy(), np.array(quat), scale


def _homogeneous(position: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = rotation(yaw)
    T[:3, 3] = position
    return T


class _Tracks:
    """Keyframes of many nodes: node path -> [(frame, T 4x4)], written as one meshcat Animation."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.keys: dict[str, list[tuple[int, np.ndarray]]] = {}

    def add(self, path: str, frame: int, T: np.ndarray) -> None:
        self.keys.setdefault(path, []).append((frame, T))

    def animation(self, last_frame: int):
        import meshcat.animation as ma

        anim = ma.Animation(default_framerate=self.fps)
        for path, keys in self.keys.items():
            if keys[-1][0] < last_frame:  # a shorter run (a fall) holds its last pose
                keys = [*keys, (last_frame, keys[-1][1])]
            clip = ma.AnimationClip(fps=self.fps)
            pos = ma.AnimationTrack("position", "vector3")
            quat = ma.AnimationTrack("quaternion", "quaternion")
            scl = ma.AnimationTrack("scale", "vector3")
            for frame, T in keys:
                p, q, s = decompose(T)
                pos.frames.append(frame)
                pos.values.append(p.tolist())
                quat.frames.append(frame)
                quat.values.append(q.tolist())
                scl.frames.append(frame)
                scl.values.append(s.tolist())
            clip.tracks = {"position": pos, "quaternion": quat, "scale": scl}
            anim.clips[_meshcat_path(path)] = clip
        return anim


def _meshcat_path(path: str):
    from meshcat.path import Path as MeshcatPath

    return MeshcatPath(("meshcat", *path.split("/")))


# --- scene elements -------------------------------------------------------------------------------


def _line(points: np.ndarray, color: int, loop: bool = False):
    import meshcat.geometry as mg

    pts = np.asarray(points, dtype=np.float32).T  # meshcat wants (3, P)
    material = mg.LineBasicMaterial(color=color)
    cls = mg.LineLoop if loop else mg.Line
    return cls(mg.PointsGeometry(pts), material)


def _polygon3(vertices: np.ndarray, z: float) -> np.ndarray:
    return np.column_stack([vertices, np.full(len(vertices), z)])


def _add_robot(vis, humanoid: Humanoid, path: str, q0: np.ndarray) -> None:
    """Load the visual meshes under ``path``, placed at configuration ``q0`` (nq,)."""
    from pinocchio.visualize import MeshcatVisualizer

    viz = MeshcatVisualizer(humanoid.model, None, humanoid.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=path)
    viz.display(q0)  # the pose before the timeline starts (else every mesh sits at the origin)


def _robot_tracks(tracks: _Tracks, humanoid: Humanoid, pb: Playback, robot_path: str) -> None:
    import pinocchio as pin

    model, vmodel = humanoid.model, humanoid.visual_model
    data, vdata = model.createData(), pin.GeometryData(vmodel)
    for i, q in enumerate(pb.trajectory.q):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, vmodel, vdata)
        for g, obj in enumerate(vmodel.geometryObjects):
            T = vdata.oMg[g].homogeneous @ np.diag([*obj.meshScale, 1.0])
            tracks.add(f"{robot_path}/visuals/{obj.name}", i, T)


def _add_footprints(vis, pb: Playback, sole: Sole, base: str, color: int) -> None:
    import meshcat.geometry as mg

    r = pb.result
    for j, (p, th) in enumerate(zip(r.reference_positions, r.reference_theta, strict=True)):
        outline = _polygon3(sole.world_vertices(p, th), 0.002)
        vis[f"{base}/reference_footprints/{j}"].set_object(
            _line(outline, REFERENCE_COLOR, loop=True)
        )
    (x0, y0), (x1, y1) = sole.vertices.min(axis=0), sole.vertices.max(axis=0)
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    material = mg.MeshLambertMaterial(color=color, opacity=0.55, transparent=True)
    for j, (p, th) in enumerate(zip(r.footsteps, r.theta, strict=True)):
        node = vis[f"{base}/footprints/{j}"]
        node.set_object(mg.Box([x1 - x0, y1 - y0, 0.004]), material)
        node.set_transform(_homogeneous([*(p + rotation(th) @ centre), 0.002], th))


def _add_traces(vis, pb: Playback, base: str) -> None:
    import meshcat.geometry as mg

    r = pb.result
    com = np.column_stack([r.fine_com[:, 0, :], np.full(len(r.fine_times), 0.006)])
    cop = np.column_stack([r.fine_cop, np.full(len(r.fine_times), 0.006)])
    vis[f"{base}/traces/com"].set_object(_line(com, COM_COLOR))
    vis[f"{base}/traces/cop"].set_object(_line(cop, COP_COLOR))
    vis[f"{base}/markers/com"].set_object(mg.Sphere(0.025), mg.MeshLambertMaterial(color=COM_COLOR))
    vis[f"{base}/markers/com_ground"].set_object(
        mg.Cylinder(0.004, 0.02), mg.MeshLambertMaterial(color=COM_COLOR)
    )
    vis[f"{base}/markers/cop"].set_object(
        mg.Cylinder(0.006, 0.02), mg.MeshLambertMaterial(color=COP_COLOR)
    )


def _add_support_markers(vis, sole: Sole, margin: float, base: str) -> None:
    """Per foot: its sole outline and the outline shrunk by the margin (shown while in contact)."""
    inner = []
    for e in range(len(sole.vertices)):  # vertex e is where edges e-1 and e meet
        n1, n2 = sole.normals[e - 1], sole.normals[e]
        A = np.array([n1, n2])
        b = np.array([sole.offsets[e - 1] - margin, sole.offsets[e] - margin])
        inner.append(np.linalg.solve(A, b))
    for foot in ("left", "right"):
        vis[f"{base}/support/{foot}/sole"].set_object(
            _line(_polygon3(sole.vertices, 0.0), 0x000000, loop=True)
        )
        vis[f"{base}/support/{foot}/margin"].set_object(
            _line(_polygon3(np.array(inner), 0.0), 0x00A000, loop=True)
        )


def _support_tracks(tracks: _Tracks, pb: Playback, base: str) -> None:
    f = pb.feet
    for i in range(len(f.times)):
        for k, foot in enumerate(("left", "right")):
            T = _homogeneous([*f.position[i, k, :2], 0.008], f.yaw[i, k])
            if not f.in_contact[i, k]:  # a swinging foot supports nothing: shrink it away
                T[:3, :3] *= 1e-3
            tracks.add(f"{base}/support/{foot}", i, T)


def _marker_tracks(tracks: _Tracks, pb: Playback, base: str) -> None:
    r, times = pb.result, pb.feet.times
    ft = r.fine_times
    cx, cy = np.interp(times, ft, r.fine_com[:, 0, 0]), np.interp(times, ft, r.fine_com[:, 0, 1])
    px, py = np.interp(times, ft, r.fine_cop[:, 0]), np.interp(times, ft, r.fine_cop[:, 1])
    upright = np.eye(4)
    upright[:3, :3] = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # meshcat cylinders are along y
    h = r.params.robot.com_height
    for i in range(len(times)):
        tracks.add(f"{base}/markers/com", i, _homogeneous([cx[i], cy[i], h]))
        tracks.add(f"{base}/markers/com_ground", i, _homogeneous([cx[i], cy[i], 0.008]) @ upright)
        tracks.add(f"{base}/markers/cop", i, _homogeneous([px[i], py[i], 0.008]) @ upright)


def _add_push_arrow(vis, pb: Playback, base: str) -> None:
    """An arrow at the CoM at the push time, along the velocity change, 1 m per 1 m/s (>= 0.2 m)."""
    import meshcat.geometry as mg
    from pinocchio.visualize.meshcat_visualizer import Cone

    r = pb.result
    if r.push is None:
        return
    dv = np.asarray(r.push.dv, dtype=float)
    direction = dv / np.linalg.norm(dv)
    length = max(0.2, float(np.linalg.norm(dv)))
    t = min(r.push.time, float(r.fine_times[-1]))
    com = [np.interp(t, r.fine_times, r.fine_com[:, 0, k]) for k in range(2)]
    tip = np.array([*com, r.params.robot.com_height])
    yaw = float(np.arctan2(direction[1], direction[0]))
    # meshcat's cylinder and cone run along their y axis; turn y onto the push direction
    R = np.eye(4)
    R[:2, :2] = rotation(yaw - np.pi / 2)
    material = mg.MeshLambertMaterial(color=PUSH_COLOR)
    head = 0.08
    tail = tip - np.array([*direction, 0.0]) * length
    shaft_mid = (tail + tip - np.array([*direction, 0.0]) * head) / 2
    vis[f"{base}/push/shaft"].set_object(mg.Cylinder(length - head, 0.015), material)
    vis[f"{base}/push/shaft"].set_transform(_homogeneous(shaft_mid) @ R)
    vis[f"{base}/push/head"].set_object(Cone(head, 0.04), material)
    vis[f"{base}/push/head"].set_transform(
        _homogeneous(tip - np.array([*direction, 0.0]) * head / 2) @ R
    )


def set_camera(vis, eye: np.ndarray) -> None:
    """Put meshcat's orbit camera at ``eye`` (3,) [m], world z up, looking at the origin.

    (pin's setCameraPosition/Target fail with meshcat 0.3.2, and the orbit target stays at the
    origin: the scene is moved instead, see :func:`build_scene`.) The camera node is y-up.
    """
    x, y, z = eye
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def build_scene(
    vis, playbacks: list[Playback], humanoid: Humanoid, progress: Callable[[str], None] = print
) -> None:
    """Draw ``playbacks`` into the meshcat visualizer ``vis`` and set the timeline animation."""
    vis[ROOT].delete()
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.85, 0.88, 0.92])
    fps = playbacks[0].rate_hz
    if any(abs(pb.rate_hz - fps) > 1e-9 for pb in playbacks):
        raise ValueError("all runs of one scene need the same frame rate")
    tracks = _Tracks(fps)
    last = max(len(pb.trajectory.times) for pb in playbacks) - 1
    extra = iter(OTHER_COLORS)
    for pb in playbacks:
        base = f"{ROOT}/{pb.label}"
        color = COLORS.get(pb.label) or next(extra, 0x808080)
        progress(f"[view] {pb.label}: robot, footprints, traces ...")
        vis[base].set_transform(_homogeneous(pb.offset))
        robot_path = f"{base}/robot"
        _add_robot(vis, humanoid, robot_path, pb.trajectory.q[0])
        _robot_tracks(tracks, humanoid, pb, robot_path)
        sole = Sole.from_robot(pb.result.params.robot)
        _add_footprints(vis, pb, sole, base, color)
        _add_traces(vis, pb, base)
        _add_support_markers(vis, sole, pb.result.params.robot.safety_margin, base)
        _support_tracks(tracks, pb, base)
        _marker_tracks(tracks, pb, base)
        _add_push_arrow(vis, pb, base)
    # The orbit camera looks at the origin: move the middle of the runs there.
    xs = np.concatenate([pb.result.footsteps[:, 0] for pb in playbacks])
    ys = [pb.offset[1] for pb in playbacks]
    centre = np.array([(xs.min() + xs.max()) / 2, (min(ys) + max(ys)) / 2, 0.5])
    vis[ROOT].set_transform(_homogeneous(-centre))
    set_camera(vis, np.array([0.5, -1.6 - 0.6 * len(playbacks), 0.9]))
    vis.set_animation(tracks.animation(last), play=True)


def write_playback_html(
    results: dict[str, SimulationResult],
    path: Path,
    options: SceneOptions | None = None,
    progress: Callable[[str], None] = print,
) -> Path:
    """One self-contained HTML file (meshcat ``static_html``) playing ``results`` offline.

    ``results`` maps a label (``fixed``, ``adaptive``) to a run. Runs the IK of every run
    (:func:`prepare_playbacks`, reported by :func:`report_ik`), builds the scene in a meshcat
    server started and stopped here, and writes the page (about 30 MB for two Talos runs: the
    meshes are embedded once per robot).
    """
    options = options or SceneOptions()
    humanoid = load_humanoid(options.robot)
    playbacks = prepare_playbacks(results, humanoid, options)
    for pb in playbacks:
        report_ik(pb, progress)
    return save_html(playbacks, humanoid, path, progress)


def save_html(
    playbacks: list[Playback],
    humanoid: Humanoid,
    path: Path,
    progress: Callable[[str], None] = print,
) -> Path:
    """Build the scene of ``playbacks`` in a private meshcat server and write its static HTML."""
    from walkopt.viz.meshcat_server import MeshcatServer

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    log = path.with_name(path.name + ".server.log")
    with MeshcatServer(log) as server:
        vis = server.visualizer()
        build_scene(vis, playbacks, humanoid, progress)
        page = vis.static_html()
    path.write_text(page, encoding="utf-8")
    log.unlink(missing_ok=True)  # kept only when something went wrong
    return path


def report_ik(pb: Playback, progress: Callable[[str], None] = print) -> None:
    """One line on how well the IK of ``pb`` tracked its targets (non-convergence included)."""
    s = pb.trajectory.summary()
    line = (
        f"[view] {pb.label}: IK over {s['frames']} frames, feet within "
        f"{s['max_foot_position_error_m'] * 1e3:.3f} mm, CoM within {s['max_com_error_m'] * 1e3:.3f} mm"
    )
    if s["not_converged"]:
        line += (
            f"; {s['not_converged']} frames did NOT converge (from "
            f"{s['first_not_converged_time_s']:.2f} s"
            + (", the robot falls)" if pb.result.summary.get("fell") else ")")
        )
    progress(line)
