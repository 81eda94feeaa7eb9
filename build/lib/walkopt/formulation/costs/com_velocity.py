"""CoM velocity cost of (9): ``α/2 (‖Ẋ_{k+1}‖² + ‖Ẏ_{k+1}‖²)``, damping toward rest."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.costs.base import CostTerm, half_squared_norm
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class CoMVelocityCost(CostTerm):
    """Attributes: weight α (200 in the paper)."""

    weight: float = 200.0
    name: str = "com_velocity"

    def expression(self, h: Horizon) -> ca.SX:
        return half_squared_norm(self.weight, h.com_velocity)
