"""Jerk cost, first term of (9): ``w/2 (‖X⃛_k‖² + ‖Y⃛_k‖²)``, w = 1 in the paper."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.costs.base import CostTerm, half_squared_norm
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class JerkCost(CostTerm):
    """Attributes: weight [s⁶/m² per sample], 1 in the paper."""

    weight: float = 1.0
    name: str = "jerk"

    def expression(self, h: Horizon) -> ca.SX:
        return half_squared_norm(self.weight, h.jerk)
