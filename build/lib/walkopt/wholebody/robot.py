"""Humanoids from ``example-robot-data`` loaded with Pinocchio, and the LIPM parameters they give.

The data package (``example-robot-data`` on PyPI) only ships URDF/SRDF files and meshes under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots``; the robots are loaded here with
``pin.RobotWrapper.BuildFromURDF`` and a free flyer, without the separate loaders package (which
would pin the data to an older release). Each robot is described by one :class:`RobotSpec`; adding
a robot is adding one entry to :data:`ROBOTS` (docs/visualization.md).
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from walkopt.config import RobotParams
from walkopt.exceptions import UnknownNameError


@dataclass(frozen=True)
class RobotSpec:
    """Where a humanoid's files are and which frames the whole-body tasks use.

    Attributes:
        urdf: URDF path relative to the ``robots`` folder of example-robot-data.
        srdf: SRDF path (same folder) holding the posture ``posture``.
        posture: name of the reference configuration to start from (``half_sitting``).
        left_sole, right_sole: frames at the centre of each sole, z up in the posture [m].
        pelvis, torso: frames whose orientation follows the feet (the free-flyer body first).
        sole_geometry: collision geometry of the left foot whose lowest vertices give the sole
            polygon, or "" to use ``sole_size``.
        sole_size: (length, width) [m] of a centred sole rectangle when there is no geometry.
    """

    urdf: str
    srdf: str
    posture: str
    left_sole: str
    right_sole: str
    pelvis: str
    torso: str
    sole_geometry: str = ""
    sole_size: tuple[float, float] = (0.2, 0.1)


ROBOTS: dict[str, RobotSpec] = {
    "talos": RobotSpec(
        urdf="talos_data/robots/talos_reduced.urdf",
        srdf="talos_data/srdf/talos.srdf",
        posture="half_sitting",
        left_sole="left_sole_link",
        right_sole="right_sole_link",
        pelvis="base_link",
        torso="torso_2_link",
        sole_geometry="leg_left_6_link_0",
    ),
    "romeo": RobotSpec(
        urdf="romeo_description/urdf/romeo.urdf",
        srdf="romeo_description/srdf/romeo.srdf",
        posture="half_sitting",
        left_sole="l_sole",
        right_sole="r_sole",
        pelvis="body",
        torso="torso",
        sole_geometry="l_ankle_0",
    ),
}


def data_share_folder() -> Path:
    """``.../cmeel.prefix/share``: the package path prefix the URDF mesh names resolve against."""
    dist = importlib.metadata.distribution("example-robot-data")
    marker = "cmeel.prefix/share/example-robot-data/robots/"
    for f in dist.files or []:
        if str(f).startswith(marker):
            return Path(dist.locate_file(f)).parents[len(Path(str(f)).parts) - 3]
    raise FileNotFoundError("example-robot-data is installed but holds no robots folder")


@dataclass(frozen=True)
class Humanoid:
    """A loaded humanoid. Pinocchio objects are shared, never mutated after loading.

    Attributes:
        name: key in :data:`ROBOTS`.
        spec: its :class:`RobotSpec`.
        model: ``pin.Model`` with a free flyer (nq, nv).
        visual_model: ``pin.GeometryModel`` of the visual meshes.
        collision_model: ``pin.GeometryModel`` of the collision meshes.
        q_posture: (nq,) reference configuration, translated so the soles are at z = 0 and their
            midpoint at x = y = 0.
    """

    name: str
    spec: RobotSpec
    model: object
    visual_model: object
    collision_model: object
    q_posture: np.ndarray

    def frame_id(self, name: str) -> int:
        """Index of frame ``name``; raises UnknownNameError listing the model's frames."""
        fid = self.model.getFrameId(name)
        if fid >= self.model.nframes:
            raise UnknownNameError("frame", name, [f.name for f in self.model.frames])
        return fid

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def placements(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """World positions (3,) [m] of the soles, the pelvis and the CoM at ``q``."""
        import pinocchio as pin

        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        out = {
            key: data.oMf[self.frame_id(getattr(self.spec, key))].translation.copy()
            for key in ("left_sole", "right_sole", "pelvis")
        }
        out["com"] = pin.centerOfMass(self.model, data, q).copy()
        return out


def load_humanoid(name: str = "talos") -> Humanoid:
    """Load humanoid ``name`` (:data:`ROBOTS`) with its visual meshes and its posture."""
    import pinocchio as pin

    if name not in ROBOTS:
        raise UnknownNameError("robot", name, list(ROBOTS))
    spec = ROBOTS[name]
    share = data_share_folder()
    robots = share / "example-robot-data" / "robots"
    wrapper = pin.RobotWrapper.BuildFromURDF(
        str(robots / spec.urdf), [str(share)], pin.JointModelFreeFlyer()
    )
    model = wrapper.model
    pin.loadReferenceConfigurations(model, str(robots / spec.srdf), False)
    q = np.array(model.referenceConfigurations[spec.posture], dtype=float)
    humanoid = Humanoid(name, spec, model, wrapper.visual_model, wrapper.collision_model, q)
    # Put the soles on the ground, centred: the MPC's footsteps are sole centres on z = 0.
    p = humanoid.placements(q)
    mid = (p["left_sole"] + p["right_sole"]) / 2
    q = q.copy()
    q[:3] -= mid
    return replace(humanoid, q_posture=q)


def sole_polygon(humanoid: Humanoid, tolerance: float = 0.005) -> np.ndarray:
    """Counter-clockwise sole rectangle (4, 2) in the sole frame [m].

    With ``spec.sole_geometry``: the bounding rectangle of the collision-mesh vertices within
    ``tolerance`` [m] of the lowest one, expressed in the left sole frame (Talos: 0.211 m x
    0.124 m, 5 mm behind the frame). Otherwise the centred ``spec.sole_size`` rectangle.
    """
    spec = humanoid.spec
    if not spec.sole_geometry:
        a, b = spec.sole_size[0] / 2, spec.sole_size[1] / 2
        return np.array([[a, -b], [a, b], [-a, b], [-a, -b]])
    cm = humanoid.collision_model
    geom = cm.geometryObjects[cm.getGeometryId(spec.sole_geometry)]
    vertices = np.asarray(geom.geometry.vertices()) * geom.meshScale  # (V, 3) in the geometry frame
    # geometry placement and sole frame are both relative to the same parent joint
    sole = humanoid.model.frames[humanoid.frame_id(spec.left_sole)]
    to_sole = sole.placement.inverse() * geom.placement
    local = vertices @ to_sole.rotation.T + to_sole.translation
    low = local[local[:, 2] < local[:, 2].min() + tolerance]
    (x0, y0), (x1, y1) = low[:, :2].min(axis=0), low[:, :2].max(axis=0)
    return np.array([[x1, y0], [x1, y1], [x0, y1], [x0, y0]])


def lipm_robot_params(humanoid: Humanoid, base: RobotParams | None = None) -> RobotParams:
    """The MPC's robot parameters from the model: CoM height above the soles in the posture,
    total mass, and the sole (:func:`sole_polygon`); everything else from ``base``."""
    base = base or RobotParams()
    p = humanoid.placements(humanoid.q_posture)
    height = float(p["com"][2] - (p["left_sole"][2] + p["right_sole"][2]) / 2)
    poly = sole_polygon(humanoid)
    length, width = np.ptp(poly, axis=0)
    return replace(
        base,
        com_height=round(height, 4),
        mass=round(humanoid.mass, 2),
        foot_length=round(float(length), 4),
        foot_width=round(float(width), 4),
        sole=tuple((round(float(x), 4), round(float(y), 4)) for x, y in poly),
    )
