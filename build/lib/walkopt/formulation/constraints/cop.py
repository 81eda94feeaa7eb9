"""CoP inside the support sole at every sample, (26)-(29).

For sample i with support centre p_i (from (17): known foot or future footstep), yaw θ_i (a
parameter in the linear MPC, the footstep's decision variable in the nonlinear one) and
edge offsets b_i (safety margin already subtracted), each row is

    lower_r(b_i) <= n_r(θ_i) · (z_i − p_i) <= upper_r(b_i)                         (26)-(28)

The matrix of (28) is the double-diagonal D of (29): row (i, r) touches only the jerks through
Pzu's row i and the footstep that supports sample i.
"""

from __future__ import annotations

from dataclasses import dataclass

from walkopt.formulation.constraints.base import Constraint, ConstraintSet
from walkopt.formulation.horizon import Horizon
from walkopt.geometry.sole import Sole


@dataclass(frozen=True)
class CoPConstraint(ConstraintSet):
    """Attributes: sole, the sole polygon (its rows give the rows per sample)."""

    sole: Sole
    name: str = "cop"

    def constraint(self, h: Horizon) -> Constraint:
        rows = []
        for i in range(h.N):
            d = h.cop[i, :] - h.support_position[i, :]
            normals = self.sole.row_normals(h.support_theta[i])
            bounds = self.sole.row_bounds(h.p.support_offsets[i, :].T)
            for (nx, ny), (lo, up) in zip(normals, bounds, strict=True):
                rows.append((nx * d[0] + ny * d[1], lo, up))
        return Constraint.rows(rows)
