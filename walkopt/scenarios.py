"""The paper's three scenarios (section VI): unperturbed walk, lateral push, lateral + backward push.

A push scenario sets the direction; its magnitude is ``push.dv`` or ``push.mass_ratio`` from the
configuration, or the scenario's default when both are zero. The push happens at ``push.time``, by
default the middle of the second single support (the paper's).

The default magnitudes (ball mass ratio 3.5 % lateral, 5 % lateral + backward) lie between the
push tolerances of the fixed and the adaptive scheme measured with the default parameters
(docs/reproduction.md), so that the figures show the difference between the schemes. The paper's
7 % and 13 % are beyond what either scheme recovers in this LIPM closed loop; see the same page.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from walkopt.config import Params
from walkopt.exceptions import UnknownNameError
from walkopt.simulation.push import Push, ball_dv


@dataclass(frozen=True)
class Scenario:
    """Attributes: name; direction_deg of the push (None: no push); default_mass_ratio (ball r)."""

    name: str
    direction_deg: float | None
    default_mass_ratio: float = 0.0
    description: str = ""


SCENARIOS = {
    "walk": Scenario("walk", None, description="unperturbed straight walk (Fig. 1)"),
    "lateral-push": Scenario(
        "lateral-push", 90.0, 0.035, "push to the left, middle of the 2nd single support (Fig. 2)"
    ),
    "diagonal-push": Scenario(
        "diagonal-push", 135.0, 0.05, "push to the left and backward (Fig. 3)"
    ),
}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name``."""
    if name not in SCENARIOS:
        raise UnknownNameError("scenario", name, list(SCENARIOS))
    return SCENARIOS[name]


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
    return Push.from_direction(pp.time, scenario.direction_deg, magnitude)


def with_mode(params: Params, mode: str) -> Params:
    """``params`` with ``footsteps.mode`` set to ``adaptive`` or ``fixed``."""
    return replace(params, footsteps=replace(params.footsteps, mode=mode))
