"""Cost terms of (15), one per file; the objective is their sum."""

from walkopt.costs.base import CostTerm
from walkopt.costs.com_reference import CoMReferenceCost
from walkopt.costs.com_velocity import CoMVelocityCost
from walkopt.costs.footstep_reference import FootstepReferenceCost
from walkopt.costs.jerk import JerkCost
from walkopt.costs.orientation_reference import OrientationReferenceCost

__all__ = [
    "CoMReferenceCost",
    "CoMVelocityCost",
    "CostTerm",
    "FootstepReferenceCost",
    "JerkCost",
    "OrientationReferenceCost",
]
