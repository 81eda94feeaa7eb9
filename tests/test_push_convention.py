"""The push convention (docs/guarantees.md): a push acts once, at the first fine-grid instant at
or after its time, before the MPC decision of a sample it falls on; the closed loop and the
viability LP follow it alike. And pushes given through the Python API are checked first."""

import csv
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from walkopt import Push, simulate
from walkopt.analysis import push_tolerance as push_tolerance_module
from walkopt.analysis import viability as viability_module
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.analysis.viability import viability_bound
from walkopt.config import load_params
from walkopt.exceptions import ConfigError
from walkopt.gait.timing import GaitTiming
from walkopt.simulation import closed_loop
from walkopt.simulation.push import push_instant, push_window
from walkopt.simulation.run_files import write_trajectory_csv
from walkopt.simulation.scenarios import with_mode

# A short walk (4 steps, 63 samples) keeps each draw to a few seconds. An even number of steps:
# with an odd number the adaptive bound falls below the adaptive controller in the last step
# cycle (a limitation of the bound noted in docs/guarantees.md, independent of the push timing).
SHORT = load_params(overrides=["gait.steps=4"])
TIMING = GaitTiming.from_params(SHORT.gait)
T, N_SUB = TIMING.T, round(TIMING.T / SHORT.simulation.fine_step)
LAST = TIMING.end_sample - 1  # the last sample a push may fall on
# The bound is compared up to the stop step's touchdown: later the walk ends before the closed
# loop can show a fall that the bound's capture condition already counts.
STOP = TIMING.touchdown(TIMING.n_footsteps - 1) * T
DV = 0.05


def velocity_jumps(path) -> list[tuple[int, float, float]]:
    """(row, jump in vx, jump in vy) between consecutive rows of trajectory.csv, beyond what the
    acceleration explains (exact for a piecewise-linear acceleration on the fine grid)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    v = np.array([[float(r["com_vx_mps"]), float(r["com_vy_mps"])] for r in rows])
    a = np.array([[float(r["com_ax_mps2"]), float(r["com_ay_mps2"])] for r in rows])
    t = np.array([float(r["time_s"]) for r in rows])
    residual = np.diff(v, axis=0) - (a[1:] + a[:-1]) / 2 * np.diff(t)[:, None]
    return [(j + 1, *residual[j]) for j in np.flatnonzero(np.abs(residual).max(axis=1) > 1e-6)]


push_times = st.one_of(
    st.integers(0, LAST).map(lambda k: k * T),  # at a sample instant, computed as a user would
    st.tuples(st.integers(0, LAST - 1), st.integers(1, N_SUB - 1)).map(
        lambda ki: ki[0] * T + ki[1] * T / N_SUB  # a fine-grid instant inside an interval
    ),
    st.floats(0.0, LAST * T, allow_nan=False),  # anywhere
)


@settings(max_examples=6, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@example(2.0)  # a sample instant pushed twice before the convention
@example(1.9999999)
@example(1.95)
@given(push_times)
def test_one_jump_and_bound_above_controller(tmp_path, t):
    k, i = push_instant(t, T, N_SUB)
    assert k * T + i * T / N_SUB >= t - 1e-9 and k * T + i * T / N_SUB < t + T / N_SUB
    r = simulate(with_mode(SHORT, "adaptive"), Push(t, np.array([0.0, DV])))
    jumps = velocity_jumps(write_trajectory_csv(r, tmp_path / "trajectory.csv"))
    j = k * N_SUB + i  # the row of the fine instant the push acts at
    if j == 0:  # felt before the first decision: the first row already holds it
        unperturbed = simulate(with_mode(SHORT, "adaptive"))
        assert jumps == []
        assert r.fine_com[0, 1, 1] - unperturbed.fine_com[0, 1, 1] == pytest.approx(DV, abs=1e-9)
    else:
        assert len(jumps) == 1, (t, jumps)
        row, dvx, dvy = jumps[0]
        assert row == j and abs(dvx) < 1e-6 and dvy == pytest.approx(DV, abs=1e-6), (t, jumps)
    if t > STOP + 1e-9:
        return
    for mode, free in (("fixed", False), ("adaptive", True)):
        bound = viability_bound(SHORT, 90.0, t, footsteps_free=free)
        tol = push_tolerance(with_mode(SHORT, mode), 90.0, t)
        assert bound.status == "Optimal"
        assert tol.max_dv_mps <= bound.max_dv_mps + 1e-9, (t, mode, tol, bound)


def test_a_push_within_the_tolerance_of_an_instant_is_at_that_instant():
    for t in (2.0, 2.0 - 1e-12, 2.0 + 1e-12, 20 * T):
        assert push_instant(t, T, N_SUB) == (20, 0)
    assert push_instant(1.9999999, T, N_SUB) == (20, 0)  # the next instant, 0.1 us later
    assert push_instant(2.0 + 1e-6, T, N_SUB) == (20, 1)
    assert push_instant(1.95, T, N_SUB) == (19, 10)


# Bad pushes through the Python API: a ConfigError naming the parameter, its value and the
# range, before any computation (the MPC constructors are replaced by a tripwire).


@pytest.fixture
def nothing_computed(monkeypatch):
    def tripwire(*args, **kwargs):
        raise AssertionError("computation started before the push was checked")

    monkeypatch.setattr(closed_loop, "make_mpc", tripwire)
    monkeypatch.setattr(push_tolerance_module, "controller", tripwire)
    monkeypatch.setattr(viability_module, "controller", tripwire)


@pytest.mark.parametrize(
    ("make", "name", "value"),
    [
        (lambda: Push.from_direction(1.95, 90, math.nan), "push.magnitude", "nan"),
        (lambda: Push.from_direction(1.95, 90, math.inf), "push.magnitude", "inf"),
        (lambda: Push.from_direction(1.95, 90, -0.1), "push.magnitude", "-0.1"),
        (lambda: Push(1.95, np.array([0.1, 0.0, 0.0])), "push.dv", "[0.1, 0.0, 0.0]"),
        (lambda: Push(1.95, 0.1), "push.dv", "0.1"),  # was applied to both axes
        (lambda: Push(1.95, np.array([math.nan, 0.0])), "push.dv", "nan"),
        (lambda: Push(math.inf, np.array([0.0, 0.1])), "push.time", "inf"),
    ],
)
def test_bad_push_is_refused(make, name, value):
    with pytest.raises(ConfigError) as e:
        make()
    assert e.value.name == name and value in str(e.value) and "expected" in str(e.value)


@pytest.mark.parametrize("t", [-0.1, -T, 11.05, 11.1, 11.5, 1e3])  # before the start, after the end
def test_push_outside_the_walk_is_refused(nothing_computed, params, t):
    first, last = push_window(params)
    assert (first, last) == (0.0, pytest.approx(11.0))  # sample 110, the last decision
    calls = [
        lambda: simulate(params, Push(t, np.array([0.0, 0.1]))),
        lambda: push_tolerance(params, 90.0, t),  # was "1.5 m/s" after the end
        lambda: viability_bound(params, 90.0, t),  # was sample -1 (the end) before the start
    ]
    for call in calls:
        with pytest.raises(ConfigError) as e:
            call()
        assert e.value.name == "push.time" and e.value.value == t
        assert "0 <= time <= 11 s" in str(e.value)


def test_bad_bisection_settings_are_refused(nothing_computed, params):
    for kwargs, name in (({"dv_max": math.nan}, "dv_max"), ({"tol": 0.0}, "tol")):
        with pytest.raises(ConfigError) as e:
            push_tolerance(params, 90.0, 1.95, **kwargs)
        assert e.value.name == name
    with pytest.raises(ConfigError, match="direction_deg"):
        push_tolerance(params, math.inf, 1.95)
    with pytest.raises(ConfigError, match="direction_deg"):
        viability_bound(params, math.nan, 1.95)


def test_the_window_ends_are_pushes_felt_before_a_decision(params):
    """A push at 0 s and one at the last decision (sample 110) are allowed, and felt by it."""
    _, last = push_window(params)
    unperturbed = simulate(params)
    for t, k in ((0.0, 0), (last, 110)):
        r = simulate(params, Push(t, np.array([0.0, 0.01])))
        assert r.ticks == 111
        assert r.states[k][1, 1] - unperturbed.states[k][1, 1] == pytest.approx(0.01, abs=1e-12)
        assert r.jerks[k][1] != unperturbed.jerks[k][1]  # that decision answered it
