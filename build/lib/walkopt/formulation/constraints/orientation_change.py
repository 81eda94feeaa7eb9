"""Change of orientation from one step to the next (nonlinear MPC), after Naveau et al. 2017:

    |θ_l − θ_{l−1}| <= max_change,   θ_{−1} = the yaw of the foot on the ground

i.e. the relative yaw of the two feet. In the linear MPC θ are parameters and the rows are
constants, so the formulation leaves them out.
"""

from __future__ import annotations

from dataclasses import dataclass

from walkopt.formulation.constraints.base import Constraint, ConstraintSet
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class OrientationChange(ConstraintSet):
    """Attributes: max_change [rad] (0.17 rad per step in Naveau et al. 2017)."""

    max_change: float = 0.17
    name: str = "orientation_change"

    def constraint(self, h: Horizon) -> Constraint:
        rows = []
        for l in range(h.m):
            prev = h.p.previous_theta if l == 0 else h.footstep_theta[l - 1]
            rows.append((h.footstep_theta[l] - prev, -self.max_change, self.max_change))
        return Constraint.rows(rows)
