"""The contract of a cost term: given the horizon's symbols, return a scalar expression."""

from __future__ import annotations

from abc import ABC, abstractmethod

import casadi as ca

from walkopt.formulation.horizon import Horizon


class CostTerm(ABC):
    """One term of the objective (15). Subclasses implement :meth:`expression`."""

    name: str

    @abstractmethod
    def expression(self, h: Horizon) -> ca.SX:
        """The term as a scalar CasADi expression of the horizon's quantities."""


def half_squared_norm(weight: float, e: ca.SX) -> ca.SX:
    """``weight/2 ‖e‖²`` summed over every entry of ``e``."""
    return weight / 2 * ca.sumsqr(e)
