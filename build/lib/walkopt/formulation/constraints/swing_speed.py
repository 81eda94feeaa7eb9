"""Swing-foot speed limit (30): a footstep must be reachable before its touchdown.

For the next footstep (l = 0), with its foot now at x^f(t) (in the air, or on the ground before
lift-off) and τ_0 the time it has left (to touchdown from now, or from lift-off if later):

    |C (F_0 − x^f(t))| <= τ_0 v_max   element-wise, C = R(θ_0)ᵀ (forward and lateral rows)   (30)

``horizon = "next"`` imposes (30) as the paper states it. ``"all"`` also bounds every later step in
the horizon, from where its foot will be: the foot on the ground now for l = 1, footstep l − 2
otherwise, with τ_l its full swing (FORMULATION.md §6). The default is ``next``: it is the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

from walkopt.exceptions import ConfigError
from walkopt.formulation.constraints.base import Constraint, ConstraintSet
from walkopt.formulation.constraints.relative_placement import in_frame
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class SwingSpeed(ConstraintSet):
    """Attributes: max_speed (forward, lateral) [m/s]; horizon ``next`` | ``all``."""

    max_speed: tuple[float, float]
    horizon: str = "next"
    name: str = "swing_speed"

    def __post_init__(self) -> None:
        if self.horizon not in ("next", "all"):
            raise ConfigError("footsteps.swing_speed", self.horizon, "next | all")

    def constraint(self, h: Horizon) -> Constraint:
        rows = []
        for l in range(1 if self.horizon == "next" else h.m):
            if l == 0:
                origin = h.p.swing_origin.T
            elif l == 1:
                origin = h.p.previous_foot.T
            else:
                origin = h.footsteps[l - 2, :]
            forward, lateral = in_frame(h.footstep_theta[l], h.footsteps[l, :] - origin)
            tau = h.p.swing_time[l]
            for e, v in ((forward, self.max_speed[0]), (lateral, self.max_speed[1])):
                rows.append((e, -tau * v, tau * v))
        return Constraint.rows(rows)
