"""CoM-to-reference cost of (9): ``β/2 ‖X_{k+1} − X^ref_{k+1}‖²`` (+ y).

The reference is the centre of each sample's support polygon, from either
(17) the actual footsteps, ``X^ref = U^c x_c + U X^f`` (Hessian (20) varies with the phase), or
(18) the reference footsteps, ``X^ref = U^c x_c + U X^{f,ref}`` (Hessian (24) constant; the paper's).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.exceptions import ConfigError
from walkopt.formulation.costs.base import CostTerm, half_squared_norm
from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class CoMReferenceCost(CostTerm):
    """Attributes: weight β (1000 in the paper); reference ``reference`` (18) or ``actual`` (17)."""

    weight: float = 1000.0
    reference: str = "reference"
    name: str = "com_reference"

    def __post_init__(self) -> None:
        if self.reference not in ("reference", "actual"):
            raise ConfigError("footsteps.com_reference", self.reference, "reference | actual")

    def expression(self, h: Horizon) -> ca.SX:
        target = h.support_position_ref if self.reference == "reference" else h.support_position
        return half_squared_norm(self.weight, h.com - target)
