"""Scenarios: the paper's three (section VI) and the turning ones of the nonlinear MPC.

- ``walk``, ``lateral-push``, ``diagonal-push``: the paper's Fig. 1-3, straight walk, pushes in the
  middle of the second single support.
- ``turn``: walking along an arc of radius 1 m; ``sharp-turn``: 90° within 4 steps (0.08 m steps,
  the longest that (30) lets the turning feet swing); ``turn-push``: a lateral push (to the left
  of the robot's heading) in the middle of the fourth single support, during the arc.

A scenario's settings (``overrides``) are applied before the user's ``--config`` and ``--set``
(:func:`load_scenario_params`), so they can still be changed. A push scenario sets the direction;
its magnitude is ``push.dv`` or ``push.mass_ratio`` when set, else the scenario's default.

The default magnitudes of the paper's pushes (ball mass ratio 3.5 % lateral, 5 % lateral +
backward) lie between the push tolerances of the fixed and the adaptive scheme measured with the
default parameters (docs/reproduction.md), so that the figures show the difference between the
schemes. The paper's 7 % and 13 % are beyond what either scheme recovers in this LIPM closed loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from walkopt.config import Params, load_params
from walkopt.exceptions import UnknownNameError
from walkopt.gait.feasibility import check_walkable
from walkopt.gait.planner import plan_reference_steps
from walkopt.gait.timing import GaitTiming
from walkopt.simulation.push import Push, ball_dv


@dataclass(frozen=True)
class Scenario:
    """Attributes: name; direction_deg of the push (None: no push), relative to the robot's
    heading at the push when ``relative_to_heading``; default_mass_ratio (ball r); overrides
    (``section.key=value``) the scenario sets; description."""

    name: str
    direction_deg: float | None
    default_mass_ratio: float = 0.0
    description: str = ""
    overrides: tuple[str, ...] = ()
    relative_to_heading: bool = False


_ARC = ("gait.path=arc", "gait.turn_radius=1.0")
SCENARIOS = {
    "walk": Scenario("walk", None, description="unperturbed straight walk (Fig. 1)"),
    "lateral-push": Scenario(
        "lateral-push", 90.0, 0.035, "push to the left, middle of the 2nd single support (Fig. 2)"
    ),
    "diagonal-push": Scenario(
        "diagonal-push", 135.0, 0.05, "push to the left and backward (Fig. 3)"
    ),
    "turn": Scenario("turn", None, description="walk along an arc of radius 1 m", overrides=_ARC),
    "sharp-turn": Scenario(
        "sharp-turn",
        None,
        description="turn 90 degrees within 4 steps",
        overrides=("gait.path=sharp", "gait.step_length=0.08"),
    ),
    "turn-push": Scenario(
        "turn-push",
        90.0,
        0.035,
        "push to the robot's left in the middle of the 4th single support, on the arc",
        overrides=(*_ARC, "push.time=3.55"),
        relative_to_heading=True,
    ),
}


PAPER_SCENARIOS = ("walk", "lateral-push", "diagonal-push")
TURN_SCENARIOS = ("turn", "sharp-turn", "turn-push")


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``."""
    if name not in SCENARIOS:
        raise UnknownNameError("scenario", name, list(SCENARIOS))
    return SCENARIOS[name]


def load_scenario_params(
    name: str, config: str | Path | None = None, overrides: list[str] | None = None
) -> Params:
    """Defaults, then the scenario's settings, then ``config`` and ``overrides`` (the user's)."""
    sc = get_scenario(name)
    base = load_params(None, list(sc.overrides))
    user = load_params(config, overrides)
    default = load_params()
    # Keep the scenario's value wherever the user left the default.
    data, merged = base.to_dict(), user.to_dict()
    for section, values in default.to_dict().items():
        for key, value in values.items():
            if merged[section][key] != value:
                data[section][key] = merged[section][key]
    return check_walkable(Params.from_dict(data))


def scenario_push(scenario: Scenario, params: Params) -> Push | None:
    """The push of ``scenario`` with the magnitude configured in ``params.push``."""
    if scenario.direction_deg is None:
        return None
    pp = params.push
    if pp.mass_ratio > 0:
        magnitude = ball_dv(pp.mass_ratio, params.robot.gravity)
    elif pp.dv > 0:
        magnitude = pp.dv
    else:
        magnitude = ball_dv(scenario.default_mass_ratio, params.robot.gravity)
    direction = scenario.direction_deg
    if scenario.relative_to_heading:
        direction += math.degrees(heading_at(params, pp.time))
    return Push.from_direction(pp.time, direction, magnitude)


def heading_at(params: Params, t: float) -> float:
    """Planned yaw [rad] of the support foot at time t [s] (the robot's heading)."""
    timing = GaitTiming.from_params(params.gait)
    ref = plan_reference_steps(params.gait, params.footsteps, params.robot)
    j = timing.support(int(t / timing.T + 1e-9)).footsteps[0]
    return ref.get(j)[1]


def with_mode(params: Params, mode: str) -> Params:
    """``params`` with ``footsteps.mode`` set to ``adaptive``, ``fixed`` or ``nonlinear``."""
    return replace(params, footsteps=replace(params.footsteps, mode=mode))


def with_timing(params: Params, mode: str, step_timing: str) -> Params:
    """``params`` with ``footsteps.mode`` and ``gait.step_timing`` (``fixed`` | ``adaptive``)."""
    return replace(
        params,
        footsteps=replace(params.footsteps, mode=mode),
        gait=replace(params.gait, step_timing=step_timing),
    )
