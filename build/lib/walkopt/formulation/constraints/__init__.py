"""Constraint sets, one per file. A user's constraint is one more :class:`ConstraintSet`."""

from walkopt.formulation.constraints.base import Constraint, ConstraintSet, constraint_set
from walkopt.formulation.constraints.cop import CoPConstraint
from walkopt.formulation.constraints.orientation_change import OrientationChange
from walkopt.formulation.constraints.relative_placement import RelativePlacement
from walkopt.formulation.constraints.swing_speed import SwingSpeed

__all__ = [
    "CoPConstraint",
    "Constraint",
    "ConstraintSet",
    "OrientationChange",
    "RelativePlacement",
    "SwingSpeed",
    "constraint_set",
]
