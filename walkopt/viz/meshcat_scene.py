"""Whole-body playback of closed-loop runs in meshcat: the robot on meshcat's timeline, the planned
and reference footprints, CoM and CoP traces, the support sole with its safety margin, the push.

Several runs (e.g. linear vs nonlinear MPC) are placed side by side, each under
``/meshcat/playback/<label>`` offset along y (or on top of each other with ``overlay``, the later
ones ghosted). Every animated node gets position, quaternion *and* scale tracks where they change:
Talos' right limbs are mirrored meshes (scale (1, -1, 1)), and a transform split into position and
quaternion alone would draw them wrong in every frame. The split follows three.js
(``Matrix4.decompose``: the x scale carries the sign of the determinant), so the browser rebuilds
exactly the matrix Pinocchio gives. Tracks that never change are dropped (the node's transform is
set once instead).

The scene is recorded as meshcat commands (:func:`scene_commands`), then sent to a live server or
written as one light HTML file (:mod:`walkopt.viz.static_html`). The page starts paused at t = 0
once everything is loaded, with a head-up display (run names, time, step, falls, IK failures:
:mod:`walkopt.viz.page`).

A fall is shown as a fall: the motion of a run is played up to its end (the simulation stops when
the CoM leaves the support) or up to its first IK frame that did not converge, whichever comes
first; from there the robot of a run that fell, frozen in that pose, tips over the edge of its
support polygon towards the CoM, turns red, and the display says "FELL at t". A run whose IK is
lost without a fall holds its last good pose, greyed, marked "IK lost at t: pose held".
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from walkopt.geometry.sole import Sole, rotation
from walkopt.simulation.closed_loop import SimulationResult
from walkopt.viz.page import META_PATH
from walkopt.wholebody.ik import IKSettings, IKTrajectory, WholeBodyIK
from walkopt.wholebody.robot import Humanoid, load_humanoid
from walkopt.wholebody.swing import FootTrajectories
from walkopt.wholebody.targets import targets_from_result

ROOT = "playback"
COLORS = {"fixed": 0xE07020, "adaptive": 0x2070E0, "linear": 0xE07020, "nonlinear": 0x20A050}
OTHER_COLORS = (0xA03090, 0x808020, 0x20A0A0)
REFERENCE_COLOR = 0x606060
COM_COLOR = 0xD02020
COP_COLOR = 0x111111  # black: readable on every footprint colour
PUSH_COLOR = 0xE0C000
MARGIN_COLOR = 0x00A000
PUSH_BEFORE_S, PUSH_AFTER_S = 0.1, 0.5  # the push arrow is drawn over [t - 0.1, t + 0.5] s
TIP_DURATION_S, TIP_ANGLE = 0.8, np.radians(80.0)  # a fallen robot tips over in 0.8 s to 80 deg
CAMERAS = ("auto", "behind", "above", "side")


@dataclass(frozen=True)
class Playback:
    """One run ready to draw.

    Attributes:
        label: its name in the scene (``linear``, ``nonlinear``, ``fixed``, ...).
        result: the closed-loop run.
        trajectory: its whole-body motion (IK) at ``rate_hz``.
        feet: the foot targets (swing trajectories and contacts) of ``trajectory``.
        offset: (3,) where its origin sits in the scene [m].
        rate_hz: playback frame rate [Hz].
        ghost: drawn translucent (``overlay``: the runs after the first).
    """

    label: str
    result: SimulationResult
    trajectory: IKTrajectory
    feet: FootTrajectories
    offset: np.ndarray
    rate_hz: float
    ghost: bool = False

    @property
    def fell_at(self) -> float | None:
        """When the run fell [s] (the simulation's fall), or None."""
        if self.result.diverged is not None:
            return float(self.result.diverged)
        return float(self.result.fine_times[-1]) if self.result.summary.get("fell") else None

    @property
    def ik_lost_at(self) -> float | None:
        """Time [s] of the first IK frame that did not converge, or None."""
        return self.trajectory.summary()["first_not_converged_time_s"]

    @property
    def shown_frames(self) -> int:
        """Frames of IK motion played: up to the first non-converged one (excluded)."""
        bad = np.flatnonzero(~self.trajectory.converged)
        return int(bad[0]) if len(bad) else len(self.trajectory.q)

    @property
    def tips_over(self) -> bool:
        """The run fell: the robot is shown tipping over after its last shown frame. (A run
        whose IK is lost without a fall holds its last good pose, marked in the scene.)"""
        return self.fell_at is not None


@dataclass(frozen=True)
class SceneOptions:
    """How the scene is built.

    Attributes:
        robot: key of :data:`walkopt.wholebody.robot.ROBOTS`.
        rate_hz: IK and animation frame rate [Hz] (50 or more).
        apex_height: swing-foot apex [m].
        spacing: lateral distance between the runs shown side by side [m].
        overlay: draw all runs at the same place, the later ones ghosted.
        camera: ``auto`` (behind for pushes, above for turns), ``behind``, ``above`` or ``side``.
        follow: the camera follows the robots.
        title: first line of the head-up display.
        notes: run label -> its numbers, shown in the head-up display.
        ik: IK settings.
    """

    robot: str = "talos"
    rate_hz: float = 50.0
    apex_height: float = 0.05
    spacing: float = 1.5
    overlay: bool = False
    camera: str = "auto"
    follow: bool = False
    title: str = ""
    notes: dict = field(default_factory=dict)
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
        offset = np.array([0.0, 0.0 if options.overlay else -i * options.spacing, 0.0])
        ghost = options.overlay and i > 0
        out.append(Playback(label, result, ik.solve(targets), feet, offset, options.rate_hz, ghost))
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


def _homogeneous(position, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = rotation(yaw)
    T[:3, 3] = position
    return T


def _f32(values) -> object:
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(values, dtype=np.float32).tobytes())


class Tracks:
    """Keyframes of many nodes: node path -> [(frame, T 4x4)], lowered to one meshcat animation
    command, constant tracks dropped (the node's transform is set once instead)."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.keys: dict[str, list[tuple[int, np.ndarray]]] = {}

    def add(self, path: str, frame: int, T: np.ndarray) -> None:
        self.keys.setdefault(path, []).append((frame, T))

    def commands(self, last_frame: int) -> tuple[list[dict], dict, dict]:
        """(``set_transform`` commands at frame 0, the ``set_animation`` command, counts)."""
        transforms, animations = [], []
        counts = {"nodes": 0, "tracks": 0, "dropped": 0}
        # an always-changing clock track: the timeline lasts to last_frame whatever else is dropped
        clock = {"name": ".position", "type": "vector3", "times": _f32([0, last_frame])}
        clock["values"] = _f32([[0, 0, 0], [last_frame, 0, 0]])
        animations.append({"path": f"/meshcat/{ROOT}/clock", "clip": _clip(self.fps, [clock])})
        for path, keys in self.keys.items():
            if keys[-1][0] < last_frame:  # a shorter run holds its last pose
                keys = [*keys, (last_frame, keys[-1][1])]
            frames = np.array([k[0] for k in keys], dtype=float)
            parts = [decompose(T) for _, T in keys]
            transforms.append(
                {"type": "set_transform", "path": f"/meshcat/{path}", "matrix": _f32(keys[0][1].T)}
            )
            tracks = []
            for k, (name, kind) in enumerate(
                (("position", "vector3"), ("quaternion", "quaternion"), ("scale", "vector3"))
            ):
                values = np.array([p[k] for p in parts])
                counts["tracks"] += 1
                if np.ptp(values, axis=0).max() < 1e-7:
                    counts["dropped"] += 1
                    continue
                tracks.append({"name": f".{name}", "type": kind, "times": _f32(frames)})
                tracks[-1]["values"] = _f32(values)
            counts["nodes"] += 1
            if tracks:
                animations.append({"path": f"/meshcat/{path}", "clip": _clip(self.fps, tracks)})
        animation = {
            "type": "set_animation",
            "path": "",
            "animations": animations,
            "options": {"play": False, "repetitions": 1},
        }
        return transforms, animation, counts


def _clip(fps: float, tracks: list[dict]) -> dict:
    return {"fps": fps, "name": "default", "tracks": tracks}


# --- scene elements -------------------------------------------------------------------------------


def _line(points: np.ndarray, color: int, loop: bool = False):
    import meshcat.geometry as mg

    pts = np.asarray(points, dtype=np.float32).T  # meshcat wants (3, P)
    material = mg.LineBasicMaterial(color=color)
    cls = mg.LineLoop if loop else mg.Line
    return cls(mg.PointsGeometry(pts), material)


def _polygon3(vertices: np.ndarray, z: float) -> np.ndarray:
    return np.column_stack([vertices, np.full(len(vertices), z)])


def _band(vis, path: str, vertices: np.ndarray, z: float, width: float, color: int) -> None:
    """A closed polygon drawn as flat boxes ``width`` wide (WebGL lines are one pixel thin)."""
    import meshcat.geometry as mg

    material = mg.MeshLambertMaterial(color=color)
    for e in range(len(vertices)):
        a, b = vertices[e], vertices[(e + 1) % len(vertices)]
        length = float(np.linalg.norm(b - a))
        node = vis[f"{path}/{e}"]
        node.set_object(mg.Box([length + width, width, 0.002]), material)
        yaw = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
        node.set_transform(_homogeneous([*(a + b) / 2, z], yaw))


def _add_robot(vis, humanoid: Humanoid, path: str, q0: np.ndarray) -> None:
    """Load the visual meshes under ``path``, placed at configuration ``q0`` (nq,)."""
    from pinocchio.visualize import MeshcatVisualizer

    viz = MeshcatVisualizer(humanoid.model, None, humanoid.visual_model)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=path)
    viz.display(q0)  # the pose before the timeline starts (else every mesh sits at the origin)


def _robot_tracks(tracks: Tracks, humanoid: Humanoid, pb: Playback, robot_path: str) -> None:
    import pinocchio as pin

    model, vmodel = humanoid.model, humanoid.visual_model
    data, vdata = model.createData(), pin.GeometryData(vmodel)
    for i, q in enumerate(pb.trajectory.q[: pb.shown_frames]):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, vmodel, vdata)
        for g, obj in enumerate(vmodel.geometryObjects):
            T = vdata.oMg[g].homogeneous @ np.diag([*obj.meshScale, 1.0])
            tracks.add(f"{robot_path}/visuals/{obj.name}", i, T)


def tip_over(pb: Playback, sole: Sole) -> tuple[np.ndarray, np.ndarray]:
    """(pivot (3,), direction (2,)) of the fall of ``pb``: the robot tips about the support edge
    farthest along the direction from the CoP to the CoM at its last shown frame."""
    i = pb.shown_frames - 1
    f, r = pb.feet, pb.result
    t = f.times[i]
    com = np.array([np.interp(t, r.fine_times, r.fine_com[:, 0, k]) for k in range(2)])
    cop = np.array([np.interp(t, r.fine_times, r.fine_cop[:, k]) for k in range(2)])
    d = com - cop
    if np.linalg.norm(d) < 1e-6:
        vel = np.array([np.interp(t, r.fine_times, r.fine_com[:, 1, k]) for k in range(2)])
        d = vel if np.linalg.norm(vel) > 1e-9 else np.array([1.0, 0.0])
    d = d / np.linalg.norm(d)
    contact = [k for k in range(2) if f.in_contact[i, k]] or [0, 1]
    verts = np.vstack([sole.world_vertices(f.position[i, k, :2], f.yaw[i, k]) for k in contact])
    reach = float((verts @ d).max())
    pivot = com + (reach - float(com @ d)) * d
    return np.array([*pivot, 0.0]), d


def _fall_tracks(tracks: Tracks, pb: Playback, sole: Sole, path: str) -> int:
    """The robot group's transform: identity, then tipping over after the last shown frame.
    Returns the last frame of the fall."""
    import pinocchio as pin

    end = pb.shown_frames - 1
    tracks.add(path, 0, np.eye(4))
    if not pb.tips_over:
        return end
    pivot, d = tip_over(pb, sole)
    axis = np.cross([0.0, 0.0, 1.0], [*d, 0.0])
    n = int(round(TIP_DURATION_S * pb.rate_hz))
    tracks.add(path, end, np.eye(4))
    for k in range(1, n + 1):
        s = k / n
        angle = TIP_ANGLE * s**2  # accelerating, as a falling body does
        R = np.eye(4)
        R[:3, :3] = pin.AngleAxis(angle, axis).matrix()
        T = _homogeneous(pivot) @ R @ _homogeneous(-pivot)
        tracks.add(path, end + k, T)
    return end + n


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
    material = mg.MeshLambertMaterial(color=color, opacity=0.45, transparent=True)
    shrink = 0.88  # consecutive footprints stay apart instead of merging into strips
    for j, (p, th) in enumerate(zip(r.footsteps, r.theta, strict=True)):
        node = vis[f"{base}/footprints/{j}"]
        node.set_object(mg.Box([(x1 - x0) * shrink, (y1 - y0) * shrink, 0.003]), material)
        node.set_transform(_homogeneous([*(p + rotation(th) @ centre), 0.0025], th))
        outline = _polygon3(sole.world_vertices(p, th), 0.005)
        vis[f"{base}/footprint_outlines/{j}"].set_object(_line(outline, color, loop=True))


def _add_traces(vis, pb: Playback, base: str) -> None:
    import meshcat.geometry as mg

    r = pb.result
    com = np.column_stack([r.fine_com[:, 0, :], np.full(len(r.fine_times), 0.007)])
    cop = np.column_stack([r.fine_cop, np.full(len(r.fine_times), 0.008)])
    vis[f"{base}/traces/com"].set_object(_line(com, COM_COLOR))
    vis[f"{base}/traces/cop"].set_object(_line(cop, COP_COLOR))
    # drawn over the robot (no depth test, transparent so after the opaque meshes): the CoM is
    # inside the torso
    over = {"depthTest": False, "transparent": True, "opacity": 0.95}
    vis[f"{base}/markers/com"].set_object(
        mg.Sphere(0.03), mg.MeshLambertMaterial(color=COM_COLOR, **over)
    )
    vis[f"{base}/markers/com_ground"].set_object(
        mg.Cylinder(0.004, 0.03), mg.MeshLambertMaterial(color=COM_COLOR)
    )
    vis[f"{base}/markers/cop"].set_object(
        mg.Cylinder(0.004, 0.02), mg.MeshLambertMaterial(color=COP_COLOR)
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
        _band(vis, f"{base}/support/{foot}/sole", sole.vertices, 0.0, 0.006, 0x000000)
        _band(vis, f"{base}/support/{foot}/margin", np.array(inner), 0.0, 0.004, MARGIN_COLOR)


def _support_tracks(tracks: Tracks, pb: Playback, base: str) -> None:
    f = pb.feet
    n = pb.shown_frames
    for i in range(n):
        for k, foot in enumerate(("left", "right")):
            T = _homogeneous([*f.position[i, k, :2], 0.009], f.yaw[i, k])
            if not f.in_contact[i, k]:  # a swinging foot supports nothing: shrink it away
                T[:3, :3] *= 1e-3
            tracks.add(f"{base}/support/{foot}", i, T)


def _marker_tracks(tracks: Tracks, pb: Playback, base: str) -> None:
    r, times = pb.result, pb.feet.times[: pb.shown_frames]
    ft = r.fine_times
    cx, cy = np.interp(times, ft, r.fine_com[:, 0, 0]), np.interp(times, ft, r.fine_com[:, 0, 1])
    px, py = np.interp(times, ft, r.fine_cop[:, 0]), np.interp(times, ft, r.fine_cop[:, 1])
    upright = np.eye(4)
    upright[:3, :3] = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])  # meshcat cylinders are along y
    h = r.params.robot.com_height
    for i in range(len(times)):
        tracks.add(f"{base}/markers/com", i, _homogeneous([cx[i], cy[i], h]))
        tracks.add(f"{base}/markers/com_ground", i, _homogeneous([cx[i], cy[i], 0.01]) @ upright)
        tracks.add(f"{base}/markers/cop", i, _homogeneous([px[i], py[i], 0.01]) @ upright)


def push_window(pb: Playback) -> tuple[float, float] | None:
    """[start, end] [s] of the timeline over which the push arrow of ``pb`` is drawn."""
    if pb.result.push is None:
        return None
    t = pb.result.push.time
    return t - PUSH_BEFORE_S, t + PUSH_AFTER_S


def _add_push_arrow(vis, tracks: Tracks, pb: Playback, base: str, last_frame: int) -> None:
    """An arrow at the CoM at the push time, along the velocity change, 3 m per 1 m/s (>= 0.5 m),
    drawn only around the push time (shrunk away elsewhere)."""
    import meshcat.geometry as mg
    from pinocchio.visualize.meshcat_visualizer import Cone

    r = pb.result
    if r.push is None:
        return
    dv = np.asarray(r.push.dv, dtype=float)
    direction = dv / np.linalg.norm(dv)
    length = max(0.5, float(np.linalg.norm(dv)) * 3.0)
    t = min(r.push.time, float(r.fine_times[-1]))
    com = [np.interp(t, r.fine_times, r.fine_com[:, 0, k]) for k in range(2)]
    tip = np.array([*com, r.params.robot.com_height])
    yaw = float(np.arctan2(direction[1], direction[0]))
    # meshcat's cylinder and cone run along their y axis; turn y onto the push direction
    R = np.eye(4)
    R[:2, :2] = rotation(yaw - np.pi / 2)
    over = {"depthTest": False, "transparent": True, "opacity": 0.95}
    material = mg.MeshLambertMaterial(color=PUSH_COLOR, **over)
    head = 0.14
    tail = tip - np.array([*direction, 0.0]) * length
    shaft_mid = (tail + tip - np.array([*direction, 0.0]) * head) / 2
    vis[f"{base}/push/arrow/shaft"].set_object(mg.Cylinder(length - head, 0.025), material)
    vis[f"{base}/push/arrow/shaft"].set_transform(_homogeneous(shaft_mid) @ R)
    vis[f"{base}/push/arrow/head"].set_object(Cone(head, 0.065), material)
    vis[f"{base}/push/arrow/head"].set_transform(
        _homogeneous(tip - np.array([*direction, 0.0]) * head / 2) @ R
    )
    t0, t1 = push_window(pb)
    f0, f1 = int(np.floor(t0 * pb.rate_hz)), int(np.ceil(t1 * pb.rate_hz))
    hidden = np.diag([1e-4, 1e-4, 1e-4, 1.0])
    path = f"{base}/push/arrow"
    # the shrink is applied about the arrow tip (its local origin stays at the group's)
    for frame, T in ((0, hidden), (f0 - 1, hidden), (f0, np.eye(4)), (f1, np.eye(4))):
        if frame >= 0:
            tracks.add(path, frame, T)
    if f1 + 1 <= last_frame:
        tracks.add(path, f1 + 1, hidden)
        tracks.add(path, last_frame, hidden)


# --- camera ---------------------------------------------------------------------------------------


def camera_preset(
    playbacks: list[Playback], camera: str = "auto"
) -> tuple[str, np.ndarray, np.ndarray]:
    """(preset name, eye (3,), target (3,)) in world coordinates [m].

    ``auto``: ``above`` when the runs turn (the footprint yaws span more than 0.3 rad), else
    ``behind`` (a lateral push is seen across, the sideways fall in view and the robots side by
    side); ``side`` looks along y at the walk."""
    pts = np.vstack([pb.result.footsteps + pb.offset[:2] for pb in playbacks])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    extent = float(np.max(hi - lo)) + 0.6
    if camera == "auto":
        yaws = np.concatenate([pb.result.theta for pb in playbacks])
        camera = "above" if np.ptp(yaws) > 0.3 else "behind"
    if camera == "above":
        target = np.array([*centre, 0.2])
        eye = target + np.array([-0.15 * extent, -0.45 * extent, 0.8 * extent + 0.8])
    elif camera == "side":
        target = np.array([*centre, 0.6])
        eye = target + np.array([0.0, -(1.1 * extent + 1.5), 0.6])
    elif camera == "behind":
        target = np.array([lo[0] + 1.0, centre[1], 0.55])
        eye = np.array([lo[0] - 2.0, centre[1] - 0.5, 1.7])
    else:
        raise ValueError(f"camera {camera!r}: one of {', '.join(CAMERAS)}")
    return camera, eye, target


def set_camera(vis, eye: np.ndarray) -> None:
    """Put meshcat's orbit camera at ``eye`` (3,) [m], world z up, looking at the origin (the
    plain meshcat page; walkopt's page also sets the orbit target). The camera node is y-up."""
    x, y, z = eye
    vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


# --- the scene ------------------------------------------------------------------------------------


def _css(color: int) -> str:
    return f"#{color:06x}"


def scene_meta(playbacks: list[Playback], options: SceneOptions, colors: list[int], camera) -> dict:
    """What the page's head-up display shows (JSON-able)."""
    name, eye, target = camera
    pushes = [push_window(pb) for pb in playbacks if pb.result.push is not None]
    push_time = playbacks[0].result.push.time if pushes else None
    steps = sorted({float(t) for pb in playbacks for t in pb.result.touchdown_times[2:]})
    runs = []
    for pb, color in zip(playbacks, colors, strict=True):
        runs.append(
            {
                "name": pb.label,
                "color": _css(color),
                "anchor_path": [*ROOT.split("/"), pb.label, "markers", "com"],
                "robot_path": [*ROOT.split("/"), pb.label, "robot"],
                "fell_at": pb.fell_at,
                "tip_from": float(pb.feet.times[pb.shown_frames - 1]) if pb.tips_over else None,
                "ik_fail_from": pb.ik_lost_at,
                "ghost": pb.ghost,
                "note": options.notes.get(pb.label, ""),
            }
        )
    return {
        "title": options.title,
        "step_starts": steps,
        "push_time": push_time,
        "push_window": [-PUSH_BEFORE_S, PUSH_AFTER_S],
        "runs": runs,
        "camera": {"preset": name, "eye": eye.tolist(), "target": target.tolist()},
        "follow": options.follow,
    }


def scene_commands(
    playbacks: list[Playback],
    humanoid: Humanoid,
    options: SceneOptions | None = None,
    progress: Callable[[str], None] = print,
) -> list[dict]:
    """The meshcat commands (lowered dicts) drawing ``playbacks`` with their timeline (last)."""
    from walkopt.viz.static_html import recording_visualizer

    options = options or SceneOptions()
    vis, window = recording_visualizer()
    vis[ROOT].delete()
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.85, 0.88, 0.92])
    vis["/Axes"].set_property("visible", False)
    fps = playbacks[0].rate_hz
    if any(abs(pb.rate_hz - fps) > 1e-9 for pb in playbacks):
        raise ValueError("all runs of one scene need the same frame rate")
    tracks = Tracks(fps)
    extra = iter(OTHER_COLORS)
    colors = [COLORS.get(pb.label) or next(extra, 0x808080) for pb in playbacks]
    last = max(len(pb.trajectory.times) for pb in playbacks) - 1
    ends = []
    for pb in playbacks:
        sole = Sole.from_robot(pb.result.params.robot)
        ends.append(_fall_tracks(tracks, pb, sole, f"{ROOT}/{pb.label}/robot"))
    last = max(last, *ends)
    for pb, color in zip(playbacks, colors, strict=True):
        base = f"{ROOT}/{pb.label}"
        progress(f"[view] {pb.label}: robot, footprints, traces ...")
        vis[base].set_transform(_homogeneous(pb.offset))
        robot_path = f"{base}/robot"
        _add_robot(vis, humanoid, robot_path, pb.trajectory.q[0])
        _robot_tracks(tracks, humanoid, pb, robot_path)
        sole = Sole.from_robot(pb.result.params.robot)
        if not (options.overlay and pb.ghost):
            _add_footprints(vis, pb, sole, base, color)
        _add_traces(vis, pb, base)
        _add_support_markers(vis, sole, pb.result.params.robot.safety_margin, base)
        _support_tracks(tracks, pb, base)
        _marker_tracks(tracks, pb, base)
        if not pb.ghost:
            _add_push_arrow(vis, tracks, pb, base, last)
    camera = camera_preset(playbacks, options.camera)
    set_camera(vis, camera[1])
    meta = scene_meta(playbacks, options, colors, camera)
    vis[META_PATH].set_property("json", json.dumps(meta))
    transforms, animation, counts = tracks.commands(last)
    progress(
        f"[view] timeline: {last / fps:.2f} s, {counts['nodes']} animated nodes, "
        f"{counts['dropped']} of {counts['tracks']} tracks constant (dropped)"
    )
    return [*window.commands, *transforms, animation]


def build_scene(
    vis,
    playbacks: list[Playback],
    humanoid: Humanoid,
    progress: Callable[[str], None] = print,
    options: SceneOptions | None = None,
) -> None:
    """Draw ``playbacks`` into the meshcat visualizer ``vis`` (a live server's) with the timeline."""
    from walkopt.viz.static_html import replay

    replay(scene_commands(playbacks, humanoid, options, progress), vis)


def write_playback_html(
    results: dict[str, SimulationResult],
    path: Path,
    options: SceneOptions | None = None,
    progress: Callable[[str], None] = print,
) -> Path:
    """One self-contained HTML file playing ``results`` (label -> run) offline: the IK of every
    run (:func:`prepare_playbacks`, reported by :func:`report_ik`), then :func:`save_html`."""
    options = options or SceneOptions()
    humanoid = load_humanoid(options.robot)
    playbacks = prepare_playbacks(results, humanoid, options)
    for pb in playbacks:
        report_ik(pb, progress)
    return save_html(playbacks, humanoid, path, progress, options)


def save_html(
    playbacks: list[Playback],
    humanoid: Humanoid,
    path: Path,
    progress: Callable[[str], None] = print,
    options: SceneOptions | None = None,
) -> Path:
    """Write the scene of ``playbacks`` as one self-contained HTML file (no server involved;
    each distinct mesh file embedded once)."""
    from walkopt.viz.static_html import write_html

    commands = scene_commands(playbacks, humanoid, options, progress)
    return write_html(
        commands, Path(path), (options.title if options else "") or "walkopt playback"
    )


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
            + (", the robot falls: shown tipping over from there)" if pb.tips_over else ")")
        )
    elif pb.tips_over:
        line += f"; fell at {pb.fell_at:.2f} s (shown tipping over)"
    if s["not_converged"] and not pb.tips_over:
        line += "; the robot holds its last good pose from there (marked in the scene)"
    progress(line)
