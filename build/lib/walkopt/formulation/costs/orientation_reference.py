"""Orientation-to-reference cost of the nonlinear MPC: ``δ/2 ‖θ − θ_ref‖²``.

In the linear MPC θ are the planner's values (parameters) and this term is a constant, so the same
cost list serves both.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.costs.base import CostTerm, half_squared_norm
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class OrientationReferenceCost(CostTerm):
    """Attributes: weight δ [per rad²]."""

    weight: float = 1.0e4
    name: str = "orientation_reference"

    def expression(self, h: Horizon) -> ca.SX:
        return half_squared_norm(self.weight, h.footstep_theta - h.p.footstep_theta)
