"""Relative foot placement, section V: each step within a box in the previous foot's frame.

For future footstep l with previous footstep q (the foot on the ground for l = 0, else footstep
l − 1) of yaw θ_q, and s_l = +1 for a left foot, −1 for a right foot:

    d = R(θ_q)ᵀ (F_l − F_q),   x_min <= d_x <= x_max,   y_min <= s_l d_y <= y_max

y_min keeps the feet apart (self-collision), the maxima bound the reach of the leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.constraints.base import Constraint, ConstraintSet
from walkopt.formulation.horizon import Horizon


def in_frame(theta: ca.SX, v: ca.SX) -> tuple[ca.SX, ca.SX]:
    """Components of the world vector ``v`` (1, 2) in a frame of yaw ``theta``."""
    c, s = ca.cos(theta), ca.sin(theta)
    return c * v[0] + s * v[1], -s * v[0] + c * v[1]


@dataclass(frozen=True)
class RelativePlacement(ConstraintSet):
    """Attributes: relative_x, relative_y as (min, max) [m]."""

    relative_x: tuple[float, float]
    relative_y: tuple[float, float]
    name: str = "relative_placement"

    def constraint(self, h: Horizon) -> Constraint:
        rows = []
        for l in range(h.m):
            if l == 0:
                prev, theta = h.p.previous_foot.T, h.p.previous_theta
            else:
                prev, theta = h.footsteps[l - 1, :], h.footstep_theta[l - 1]
            dx, dy = in_frame(theta, h.footsteps[l, :] - prev)
            rows.append((dx, *self.relative_x))
            rows.append((h.p.step_side[l] * dy, *self.relative_y))
        return Constraint.rows(rows)
