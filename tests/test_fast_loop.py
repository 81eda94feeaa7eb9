"""The fast loop (closed loop in C) equals the Python loop run with the same C solver: trajectory,
footsteps, falls, on every scenario and on drawn pushes; its fall judgement equals judge_fall; a
map is identical either way; bad input is a C status code and a one-line error."""

import ctypes
import functools
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from walkopt.analysis.push_map import run_map
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.config import Params
from walkopt.controllers.c import CMPC
from walkopt.exceptions import ConfigError
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.fast_loop import FastLoop, choose_loop, fast_loop_unsupported
from walkopt.simulation.metrics import judge_fall, sole_distances
from walkopt.simulation.push import Push, push_window
from walkopt.simulation.scenarios import SCENARIOS, load_scenario_params, scenario_push

pytestmark = pytest.mark.skipif(fast_loop_unsupported(Params()) is not None, reason="no C compiler")
TOL = 1e-12
ARRAYS = ("tick_times", "states", "jerks", "planned_next", "footsteps", "theta",
          "touchdown_times", "fine_times", "fine_com", "fine_cop", "fine_swing",
          "fine_swing_step")  # fmt: skip


def with_c(params: Params) -> Params:
    return replace(params, solver=replace(params.solver, backend="c"))


@functools.lru_cache(maxsize=8)
def loops(params: Params) -> tuple[CMPC, FastLoop]:
    mpc = CMPC(params)
    return mpc, FastLoop(params, mpc)


def assert_same_run(python, fast):
    for name in ARRAYS:
        a, b = getattr(python, name), getattr(fast, name)
        assert a.shape == b.shape, name
        if a.size:
            assert np.max(np.abs(a - b)) <= TOL, name
    assert python.statuses == fast.statuses
    assert python.failure == fast.failure and python.diverged == fast.diverged
    assert python.ticks == fast.ticks


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_scenarios_equal_the_python_loop(name):
    params = with_c(load_scenario_params(name))
    push = scenario_push(SCENARIOS[name], params)
    mpc, fast = loops(params)
    python = simulate(params, push, mpc=mpc)
    result = fast.simulate(push)
    assert_same_run(python, result)
    assert not python.diverged and python.ticks == mpc.timing.end_sample  # the whole walk
    if push is not None:
        unperturbed = simulate(params, mpc=mpc)
        expected = judge_fall(python, unperturbed, sole_distances(python))
        assert fast.judge(push, unperturbed) == expected
        assert fast.judge(push, unperturbed, reuse=False) == expected


@settings(max_examples=30, deadline=None)
@given(
    time=st.floats(0.0, 1.0),
    direction=st.floats(0.0, 360.0),
    dv=st.floats(0.0, 0.8),
)
@example(time=0.0, direction=90.0, dv=0.3)  # at the first sample, before its decision
@example(time=19 / 110, direction=270.0, dv=0.25)  # at sample 19, before its decision
@example(time=0.5, direction=180.0, dv=0.0)  # a push of zero
def test_drawn_pushes_equal_the_python_loop(time, direction, dv):
    params = with_c(Params())
    first, last = push_window(params)
    push = Push.from_direction(first + time * (last - first), direction, dv)
    mpc, fast = loops(params)
    python = simulate(params, push, mpc=mpc)
    assert_same_run(python, fast.simulate(push))
    unperturbed = simulate(params, mpc=mpc)
    expected = judge_fall(python, unperturbed, sole_distances(python))
    assert fast.judge(push, unperturbed) == expected  # from the copy of the run before the push
    assert fast.judge(push, unperturbed, reuse=False) == expected


def test_push_tolerance_and_map_identical_both_ways():
    params = with_c(Params())
    fast = push_tolerance(params, 90.0, 1.95, loop="fast", bar=False)
    python = push_tolerance(params, 90.0, 1.95, loop="python", bar=False)
    assert (fast.loop, python.loop) == ("fast", "python")
    assert replace(fast, loop="python") == python
    kw = dict(directions=2, push_times=[1.65], bounds=False, workers=1)
    a = run_map(params, ["adaptive"], loop="fast", **kw)
    b = run_map(params, ["adaptive"], loop="python", **kw)
    assert a["grid"] == b["grid"] and a["loops"] == {"adaptive": "fast"}
    assert b["loops"] == {"adaptive": "python"}


def test_loop_choice():
    p = Params()
    assert choose_loop(p) == "fast" and choose_loop(p, "python") == "python"
    fixed = replace(p, footsteps=replace(p.footsteps, mode="fixed"))
    assert choose_loop(fixed) == "python"
    with pytest.raises(ConfigError, match="adaptive scheme only"):
        choose_loop(fixed, "fast")
    relaxed = replace(p, footsteps=replace(p.footsteps, relaxed_weight=1e4))
    assert "relaxed_weight" in fast_loop_unsupported(relaxed)
    timing = replace(p, gait=replace(p.gait, step_timing="adaptive"))
    assert "step_timing" in fast_loop_unsupported(timing)
    with pytest.raises(ConfigError, match="--loop"):
        choose_loop(p, "turbo")
    with pytest.raises(ConfigError, match="adaptive scheme only"):
        FastLoop(fixed)


def test_bad_input_is_a_status_code_and_one_line():
    params = with_c(Params())
    _, fast = loops(params)
    lib, size = fast.lib, fast.lib.walkopt_loop_state_size()
    state = ctypes.create_string_buffer(size)
    good = fast._Config.from_buffer_copy(fast._cfg)
    assert lib.walkopt_loop_start(ctypes.byref(good), state, None) == 0
    for field, value in [("n_sub", 0), ("n_reference", 1), ("push_sample", 10**6),
                         ("fall_distance", math.nan), ("judge", 2)]:  # fmt: skip
        cfg = fast._Config.from_buffer_copy(fast._cfg)
        setattr(cfg, field, value)
        assert lib.walkopt_loop_start(ctypes.byref(cfg), state, None) == 3, field
    cfg = fast._Config.from_buffer_copy(fast._cfg)
    cfg.com_x[1] = math.inf
    assert lib.walkopt_loop_start(ctypes.byref(cfg), state, None) == 3
    assert lib.walkopt_loop_start(None, state, None) == 3
    assert lib.walkopt_loop_start(ctypes.byref(good), None, None) == 3
    assert lib.walkopt_loop_run(ctypes.byref(good), state, 10**6, None) == 3
    fresh = ctypes.create_string_buffer(b"\xff" * size, size)  # never started
    assert lib.walkopt_loop_run(ctypes.byref(good), fresh, 10, None) == 3
    fast._cfg.n_sub = 0
    try:
        with pytest.raises(ConfigError) as err:
            fast.simulate()
    finally:
        fast._cfg.n_sub = fast.n_sub
    message = str(err.value)
    assert "\n" not in message and "status 3, bad input" in message
    with pytest.raises(ConfigError, match="push.time"):
        fast.simulate(Push(1e9, np.zeros(2)))
    assert fast.simulate().ticks == fast.ticks  # usable after the refusals
