"""Whether parameters describe a walk the robot can execute, checked before any computation.

The checks that need more than one section of :class:`~walkopt.config.Params`:

- the horizon previews at least one step cycle, N T >= single support + double support, so that
  from every tick the next touchdown is inside the horizon: with less, the MPC cannot shift the CoM
  over the next foot in time (measured with the paper's timing: N = 6 falls, N = 8 = one cycle
  walks), and no more than :data:`MAX_HORIZON` samples (the dense QP grows as N²);
- the sole is a convex counter-clockwise polygon around the foot centre with room for the safety
  margin (:class:`~walkopt.geometry.sole.Sole`);
- every reference step lies inside the relative-placement box and within the swing-speed limit (30)
  (:func:`~walkopt.gait.planner.plan_reference_steps`).
"""

from __future__ import annotations

from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.gait.planner import plan_reference_steps
from walkopt.geometry.sole import Sole

# N = 200 is a QP of some 420 variables and 480 rows per tick: tens of ms each.
MAX_HORIZON = 200


def check_walkable(params: Params) -> Params:
    """Return ``params`` unchanged if the walk can be executed.

    Raises:
        ConfigError: naming the parameter (``robot.sole``, ``robot.safety_margin``,
            ``gait.step_length`` ...), its value and the allowed range.
    """
    g = params.gait
    cycle = round((g.single_support + g.double_support) / g.sampling_period)
    if not cycle <= g.horizon <= MAX_HORIZON:
        raise ConfigError(
            "gait.horizon",
            g.horizon,
            f"{cycle} to {MAX_HORIZON} samples (at least one step cycle, single + double support, "
            "so that the next touchdown is always previewed)",
        )
    Sole.from_robot(params.robot)
    plan_reference_steps(params.gait, params.footsteps, params.robot)
    return params
