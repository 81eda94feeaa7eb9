"""The contract of a constraint set: given the horizon's symbols, return rows with bounds.

A constraint set returns ``lower <= expression <= upper`` as CasADi column vectors. Bounds may
depend on the tick's parameters (``h.p``) but not on the decision variables. For the linear MPC
the formulation checks that ``expression`` is linear (affine) in the decision variables and refuses
the set by name otherwise. To add a constraint, subclass :class:`ConstraintSet` (or call
:func:`constraint_set` with a function): nothing else changes.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from walkopt.formulation.horizon import Horizon


@dataclass(frozen=True)
class Constraint:
    """Rows ``lower <= expression <= upper``, each a column of equal length (±inf allowed)."""

    expression: ca.SX
    lower: ca.SX
    upper: ca.SX

    @staticmethod
    def rows(rows: list[tuple[ca.SX, object, object]]) -> Constraint:
        """Stack ``(expression, lower, upper)`` scalars into one Constraint."""
        if not rows:
            return Constraint(ca.SX(0, 1), ca.SX(0, 1), ca.SX(0, 1))
        e, lo, up = zip(*rows, strict=True)
        return Constraint(ca.vertcat(*e), ca.vertcat(*lo), ca.vertcat(*up))


class ConstraintSet(ABC):
    """A named family of constraint rows (e.g. the CoP in the support sole)."""

    name: str

    @abstractmethod
    def constraint(self, h: Horizon) -> Constraint:
        """The rows of this set for the horizon ``h``."""


@dataclass(frozen=True)
class _FunctionConstraintSet(ConstraintSet):
    name: str
    function: Callable[[Horizon], tuple[ca.SX, object, object]]

    def constraint(self, h: Horizon) -> Constraint:
        e, lo, up = self.function(h)
        e = ca.vec(ca.SX(e))
        n = e.shape[0]

        def full(b: object) -> ca.SX:
            b = ca.vec(ca.SX(b))
            return ca.repmat(b, n, 1) if b.shape[0] == 1 and n != 1 else b

        return Constraint(e, full(lo), full(up))


def constraint_set(
    name: str, function: Callable[[Horizon], tuple[ca.SX, object, object]]
) -> ConstraintSet:
    """A constraint set from ``function(h) -> (expression, lower, upper)``; scalar bounds broadcast.

    Example, the CoM within 12 cm of the sagittal plane y = 0::

        constraint_set("com_corridor", lambda h: (h.com[:, 1], -0.12, 0.12))
    """
    return _FunctionConstraintSet(name, function)
