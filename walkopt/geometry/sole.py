"""A convex sole polygon in the foot frame and the CoP inequalities (26) it gives.

The sole is ``{d : n_e · d ≤ b_e}`` for its edges e, with d the CoP relative to the foot centre in
the foot frame, n_e the outward unit normals and b_e > 0 the edge offsets. For a foot at p with
orientation θ, (26) reads ``n_e(θ) · (z − p) ≤ b_e`` with ``n_e(θ) = R(θ) n_e``: linear in p and z,
nonlinear in θ. Antiparallel edges (a rectangle's two pairs) are merged into one two-sided row
``−b_e' ≤ n_e · d ≤ b_e``, which halves the rows a solver sees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from walkopt.exceptions import ConfigError

if TYPE_CHECKING:
    from walkopt.config import RobotParams


def rotation(theta: float) -> np.ndarray:
    """2-D rotation matrix (2, 2) of yaw ``theta`` [rad]: world = R @ foot frame."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Sole:
    """Convex polygon, counter-clockwise vertices in the foot frame [m], shape (V, 2).

    Attributes:
        vertices: (V, 2) vertices, counter-clockwise, the foot centre strictly inside.
        normals: (V, 2) outward unit normal of edge e (from vertex e to e + 1).
        offsets: (V,) b_e [m].
        rows: two-sided rows ``(edge, opposite edge or -1)``: the row is n_edge · d in
            [-b_opposite, b_edge] (or (-inf, b_edge] without an opposite edge).
    """

    vertices: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    rows: tuple[tuple[int, int], ...]

    @staticmethod
    def from_vertices(vertices: np.ndarray, name: str = "robot.sole") -> Sole:
        """Validate (convex, counter-clockwise, centre inside) and build the half-spaces."""
        v = np.asarray(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.all(np.isfinite(v)):
            raise ConfigError(name, v.tolist(), "at least 3 finite [x, y] vertices")
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.linalg.norm(edges, axis=1)
        if np.any(lengths < 1e-9):
            raise ConfigError(name, v.tolist(), "distinct consecutive vertices")
        cross = (
            edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
            - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        )
        if np.all(cross < -1e-12):
            raise ConfigError(name, v.tolist(), "counter-clockwise vertices (these are clockwise)")
        if not np.all(cross > 1e-12):
            raise ConfigError(name, v.tolist(), "a strictly convex polygon (this one is not)")
        normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / lengths[:, None]
        offsets = np.einsum("ij,ij->i", normals, v)
        if np.any(offsets <= 0):
            raise ConfigError(name, v.tolist(), "a polygon containing the foot centre (0, 0)")
        rows, used = [], set()
        for e in range(len(v)):
            if e in used:
                continue
            opp = next(
                (
                    f
                    for f in range(e + 1, len(v))
                    if f not in used and np.dot(normals[e], normals[f]) < -1 + 1e-12
                ),
                -1,
            )
            used |= {e, opp}
            rows.append((e, opp))
        return Sole(v, normals, offsets, tuple(rows))

    @staticmethod
    def rectangle(length: float, width: float) -> Sole:
        """Rectangle centred on the foot, ``length`` along the foot's x axis [m]."""
        a, b = length / 2, width / 2
        return Sole.from_vertices(np.array([[a, -b], [a, b], [-a, b], [-a, -b]]))

    @staticmethod
    def from_robot(robot: RobotParams) -> Sole:
        """The robot's sole (``robot.sole`` if given, else the foot rectangle), margin checked."""
        sole = (
            Sole.from_vertices(np.array(robot.sole))
            if robot.sole
            else Sole.rectangle(robot.foot_length, robot.foot_width)
        )
        if np.any(sole.offsets <= robot.safety_margin):
            raise ConfigError(
                "robot.safety_margin",
                robot.safety_margin,
                f"< {sole.offsets.min():.4f} m, the distance from the foot centre to the nearest sole edge",
            )
        return sole

    @property
    def n_rows(self) -> int:
        """Number of (two-sided) CoP rows per sample."""
        return len(self.rows)

    def double_support_extension(self, v: np.ndarray | ca.SX) -> np.ndarray | ca.SX:
        """Offsets to add, (V,), so that the polygon around the midpoint holds both feet.

        For two feet of the same orientation whose centres differ by ``v`` (foot frame, (2,)), the
        polygon ``n_e · (z − (p_a + p_b)/2) ≤ b_e + |n_e · v| / 2`` is exactly their convex hull
        when the sole has two edges parallel to ``v`` (a rectangle with the feet side by side, the
        start and stop postures). Otherwise it would be larger than the hull, so no extension is
        added: the sole centred on the midpoint lies inside the hull (conservative).

        One expression serves numbers (a (V,) array) and CasADi symbols (the generated C's tick
        parameters, :mod:`walkopt.gait.schedule`).
        """
        if isinstance(v, (ca.SX, ca.MX)):
            return self._extension_expression(v)
        return np.array(self._extension(np.asarray(v, dtype=float))).ravel()

    @cached_property
    def _extension(self) -> ca.Function:
        v = ca.SX.sym("v", 2)
        return ca.Function("double_support_extension", [v], [self._extension_expression(v)])

    def _extension_expression(self, v: ca.SX) -> ca.SX:
        norm = ca.sqrt(v[0] ** 2 + v[1] ** 2)
        along = ca.mtimes(ca.DM(self.normals), v)  # n_e · v
        side = ca.mtimes(ca.DM(self.normals), ca.vertcat(-v[1], v[0]))  # n_e · v⟂
        # Both sides need an edge parallel to v: edges whose normals are +w and -w, w ⟂ v.
        pos, neg = 0, 0
        for e in range(len(self.offsets)):
            parallel = ca.fabs(along[e]) < 1e-9 * norm
            pos = ca.logic_or(pos, ca.logic_and(parallel, side[e] > 0))
            neg = ca.logic_or(neg, ca.logic_and(parallel, side[e] < 0))
        extend = ca.logic_and(ca.logic_and(pos, neg), norm >= 1e-12)
        return ca.if_else(extend, ca.fabs(along) / 2, ca.SX.zeros(len(self.offsets)))

    def world_vertices(self, position: np.ndarray, theta: float) -> np.ndarray:
        """Vertices (V, 2) of the sole placed at ``position`` (2,) [m] with yaw ``theta`` [rad]."""
        return np.asarray(position) + self.vertices @ rotation(theta).T

    def shrunk(self, margin: float) -> np.ndarray:
        """Offsets (V,) of the sole shrunk by ``margin`` [m] on every edge."""
        return self.offsets - margin

    def row_normals(self, theta: ca.SX | float) -> list[tuple[ca.SX, ca.SX]]:
        """For each row, the world-frame normal (n_x, n_y) of its edge rotated by ``theta``.

        Works on numbers and on CasADi symbols (the nonlinear MPC frees θ).
        """
        c, s = ca.cos(theta), ca.sin(theta)
        out = []
        for e, _ in self.rows:
            nx, ny = self.normals[e]
            out.append((c * nx - s * ny, s * nx + c * ny))
        return out

    def row_bounds(self, offsets: np.ndarray | ca.SX) -> list[tuple[object, object]]:
        """(lower, upper) of each row for per-edge ``offsets`` (V,)."""
        return [(-offsets[o] if o >= 0 else -ca.inf, offsets[e]) for e, o in self.rows]


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of points (P, 2) -> vertices (H, 2)."""
    pts = sorted(map(tuple, np.asarray(points, dtype=float)))

    def half(seq: list) -> list:
        out: list = []
        for p in seq:
            while (
                len(out) >= 2
                and (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                <= 1e-15
            ):
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def signed_distances(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """:func:`signed_distance` of many points (P, 2) at once -> (P,) [m]."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    offsets = np.einsum("ij,ij->i", normals, polygon)
    return np.max(np.asarray(points) @ normals.T - offsets, axis=1)


def signed_distance(point: np.ndarray, polygon: np.ndarray) -> float:
    """Largest signed edge distance of ``point`` (2,) to a CCW convex ``polygon`` (V, 2) [m].

    Negative inside (minus the distance to the nearest edge), positive outside (the largest
    half-space violation, exact except past a corner where it is a lower bound).
    """
    return float(signed_distances(np.asarray(point)[None, :], polygon)[0])
