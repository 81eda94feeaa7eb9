"""Constraint sets, one per file. A user's constraint is one more :class:`ConstraintSet`."""

from walkopt.constraints.base import Constraint, ConstraintSet, constraint_set
from walkopt.constraints.cop import CoPConstraint
from walkopt.constraints.orientation_change import OrientationChange
from walkopt.constraints.relative_placement import RelativePlacement
from walkopt.constraints.swing_speed import SwingSpeed

__all__ = [
    "CoPConstraint",
    "Constraint",
    "ConstraintSet",
    "OrientationChange",
    "RelativePlacement",
    "SwingSpeed",
    "constraint_set",
]
