"""Whether parameters describe a walk the robot can execute, checked before any computation.

The checks that need more than one section of :class:`~walkopt.config.Params`: the sole is a
convex counter-clockwise polygon around the foot centre with room for the safety margin
(:class:`~walkopt.geometry.sole.Sole`), and every reference step lies inside the relative-placement
box and within the swing-speed limit (30) (:func:`~walkopt.gait.planner.plan_reference_steps`).
"""

from __future__ import annotations

from walkopt.config import Params
from walkopt.gait.planner import plan_reference_steps
from walkopt.geometry.sole import Sole


def check_walkable(params: Params) -> Params:
    """Return ``params`` unchanged if the walk can be executed.

    Raises:
        ConfigError: naming the parameter (``robot.sole``, ``robot.safety_margin``,
            ``gait.step_length`` ...), its value and the allowed range.
    """
    Sole.from_robot(params.robot)
    plan_reference_steps(params.gait, params.footsteps, params.robot)
    return params
