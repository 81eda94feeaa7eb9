"""Footstep-to-reference cost of (15): ``γ/2 (‖X^f − X^{f,ref}‖² + ‖Y^f − Y^{f,ref}‖²)``."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.costs.base import CostTerm, half_squared_norm
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class FootstepReferenceCost(CostTerm):
    """Attributes: weight γ (not published; see docs/reproduction.md)."""

    weight: float = 1.0e6
    name: str = "footstep_reference"

    def expression(self, h: Horizon) -> ca.SX:
        return half_squared_norm(self.weight, h.footsteps - h.p.footstep_ref)
