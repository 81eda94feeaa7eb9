"""Parameters: the TOML defaults, overrides, and one precise error per bad value."""

import numpy as np
import pytest

from walkopt.config import Params, load_params, parse_override
from walkopt.controllers import WalkingMPC
from walkopt.exceptions import ConfigError, UnknownNameError
from walkopt.gait.feasibility import check_walkable
from walkopt.model.dynamics import CoMState
from walkopt.simulation.scenarios import get_scenario, load_scenario_params


def test_toml_defaults_equal_dataclass_defaults():
    assert load_params() == Params()


def test_override_and_types():
    p = load_params(
        overrides=["gait.horizon=16", "footsteps.mode=fixed", "robot.max_swing_speed=[0.5, 0.2]"]
    )
    assert p.gait.horizon == 16 and p.footsteps.mode == "fixed"
    assert p.robot.max_swing_speed == (0.5, 0.2)


@pytest.mark.parametrize(
    "override,fragment",
    [
        ("gait.sampling_period=-0.1", "gait.sampling_period = -0.1"),
        ("gait.horizon=0", "gait.horizon = 0"),
        ("gait.single_support=0.72", "multiple of gait.sampling_period"),
        ("robot.sole=[[0.1,0.05],[0.1,-0.05],[-0.1,-0.05],[-0.1,0.05]]", "clockwise"),
        ("robot.sole=[[0.1,0],[0,0.1],[0.02,0.02],[-0.1,0],[0,-0.1]]", "convex"),
        ("robot.safety_margin=0.08", "robot.safety_margin"),
        ("solver.name=cplex", "unknown solver 'cplex'"),
        ("gait.nonsense=1", "unknown parameter 'gait.nonsense'"),
        ("footsteps.mode=sometimes", "footsteps.mode"),
        ("weights.jerk=nan", "weights.jerk"),
        ("gait.step_length=0.3", "gait.step_length"),
    ],
)
def test_bad_values_name_the_parameter(override, fragment):
    with pytest.raises((ConfigError, UnknownNameError)) as e:
        check_walkable(load_params(overrides=[override]))
    assert fragment in str(e.value)
    assert "\n" not in str(e.value)


def test_malformed_set():
    with pytest.raises(ConfigError, match="section.key=value"):
        parse_override("horizon")


def test_nan_state():
    with pytest.raises(ConfigError, match=r"state\.x"):
        CoMState(np.array([0.0, np.nan, 0.0]), np.zeros(3))


def test_unknown_scenario():
    with pytest.raises(UnknownNameError, match="unknown scenario 'jump'"):
        get_scenario("jump")


@pytest.mark.parametrize("override", ["robot.sole=[[0.1,0.05],[0.1,-0.05],[-0.1,-0.05],[-0.1,0.05]]",
                                      "gait.step_length=0.3"])  # fmt: skip
def test_unwalkable_parameters_are_refused_by_scenarios_and_controllers(override):
    with pytest.raises(ConfigError):
        load_scenario_params("walk", overrides=[override])
    with pytest.raises(ConfigError):
        WalkingMPC(load_params(overrides=[override]))
