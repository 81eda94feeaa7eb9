"""Support schedule: which sample belongs to which foot, U^c and U of (17)/(18) at every phase."""

import numpy as np
import pytest

from walkopt.config import Params, load_params
from walkopt.controllers.linear import WalkingMPC
from walkopt.exceptions import ConfigError
from walkopt.gait.timing import GaitTiming


def test_cycle_layout():
    t = GaitTiming.from_params(Params().gait)
    assert (t.n_initial, t.n_single, t.n_cycle) == (8, 7, 8)
    assert t.support(0).footsteps == (0, 1)  # start in double support
    assert t.support(7).footsteps == (0, 1)
    assert [t.support(s).footsteps for s in range(8, 16)] == [(1,)] * 8  # SS1: 8 samples incl. ends
    assert t.support(16).footsteps == (2,)
    assert t.touchdown(2) == 15 and t.liftoff(2) == 8
    Q = t.last_single_support
    assert t.support(t.touchdown(Q + 1) + 1).footsteps == (Q, Q + 1)  # stop in double support
    assert t.interval_support(15).footsteps == (1, 2)  # the double support between samples


def test_uc_and_u_at_every_phase_of_a_cycle(params):
    """Paper (17): sample i of the horizon at phase offset o of single support q belongs to
    single support q + (o + i) // 8; U^c marks the known foot, U the future steps in order."""
    mpc = WalkingMPC(params)
    t, N, ref = mpc.timing, params.gait.horizon, mpc.reference
    com, feet0 = mpc.initial_state()
    q = 3
    for o in range(t.n_cycle):
        k = t.single_support_start(q) + o
        c = q if o < t.n_single else q + 1  # at o = 7 the swing foot has just landed
        assert t.known(k) == c
        feet = type(feet0)(ref.positions[: c + 1], ref.theta[: c + 1], ref.positions[c - 1])
        v = mpc.schedule.parameters(k, com, feet)
        for i in range(1, N + 1):
            j = q + (o + i) // t.n_cycle
            uc = np.zeros(2) if j > c else ref.positions[j]
            u = np.zeros(mpc.formulation.m)
            if j > c:
                u[j - c - 1] = 1.0
            np.testing.assert_array_equal(
                v["support_offset"][i - 1], uc, err_msg=f"U^c o={o} i={i}"
            )
            np.testing.assert_array_equal(v["support_weights"][i - 1], u, err_msg=f"U o={o} i={i}")


@pytest.mark.parametrize(
    "override,name",
    [
        ("gait.single_support=0.75", "gait.single_support"),
        ("gait.double_support=0.2", "gait.double_support"),
        ("gait.sampling_period=-0.1", "gait.sampling_period"),
        ("gait.horizon=0", "gait.horizon"),
    ],
)
def test_bad_timing(override, name):
    with pytest.raises(ConfigError, match=name.replace(".", r"\.")):
        load_params(overrides=[override])


def test_other_periods_work():
    p = load_params(overrides=["gait.sampling_period=0.05", "gait.double_support=0.05",
                               "gait.horizon=30"])  # fmt: skip
    t = GaitTiming.from_params(p.gait)
    assert t.n_single == 14 and t.n_cycle == 15
    assert WalkingMPC(p).formulation.m == 2
