"""Cost terms of (15), one per file; the objective is their sum."""

from walkopt.formulation.costs.base import CostTerm
from walkopt.formulation.costs.com_reference import CoMReferenceCost
from walkopt.formulation.costs.com_velocity import CoMVelocityCost
from walkopt.formulation.costs.footstep_reference import FootstepReferenceCost
from walkopt.formulation.costs.jerk import JerkCost
from walkopt.formulation.costs.orientation_reference import OrientationReferenceCost

__all__ = [
    "CoMReferenceCost",
    "CoMVelocityCost",
    "CostTerm",
    "FootstepReferenceCost",
    "JerkCost",
    "OrientationReferenceCost",
]
