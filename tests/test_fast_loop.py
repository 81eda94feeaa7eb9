"""The fast loop (closed loop in C) equals the Python loop run with the same C solver: trajectory,
footsteps, falls, on every scenario and on drawn pushes; its fall judgement equals judge_fall; a
map is identical either way; bad input is a C status code and a one-line error."""

import ctypes
import functools
import math
import os
import subprocess
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from walkopt.analysis.push_map import run_map
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.codegen.build import build
from walkopt.codegen.generator import ROOT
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


HEXAGON = (
    "robot.sole=[[0.11,0.0],[0.06,0.065],[-0.08,0.065],[-0.11,0.0],[-0.08,-0.065],[0.06,-0.065]]"
)


@pytest.mark.parametrize(
    "name,overrides", [(s, []) for s in SCENARIOS] + [("lateral-push", [HEXAGON])]
)
def test_scenarios_equal_the_python_loop(name, overrides):
    params = with_c(load_scenario_params(name, overrides=overrides))
    push = scenario_push(SCENARIOS[name], params)
    mpc, fast = loops(params)
    python = simulate(params, push, mpc=mpc)
    result = fast.simulate(push)
    assert_same_run(python, result)
    assert not python.diverged and python.ticks == mpc.timing.end_sample  # the whole walk
    unperturbed = simulate(params, mpc=mpc) if push is not None else None
    expected = judge_fall(python, unperturbed, sole_distances(python))
    assert fast.judge(push, unperturbed) == expected
    assert fast.judge(push, unperturbed, reuse=False) == expected


@pytest.mark.parametrize(
    "name,override",
    [(n, "footsteps.mode=fixed") for n in ("walk", "lateral-push", "turn-push")]
    + [("lateral-push", "footsteps.relaxed_weight=1e4")],
)
def test_fixed_scheme_and_relaxed_variant_equal_the_python_loop(name, override):
    """The fixed-footstep scheme (Wieber 2006; pushes that make it fall included) and the relaxed
    variant in the C loop: the same run and the same fall judgement as the Python loop with the
    same C MPC."""
    params = with_c(load_scenario_params(name, overrides=[override]))
    push = scenario_push(SCENARIOS[name], params)
    mpc, fast = loops(params)
    python = simulate(params, push, mpc=mpc)
    assert_same_run(python, fast.simulate(push))
    unperturbed = simulate(params, mpc=mpc) if push is not None else None
    expected = judge_fall(python, unperturbed, sole_distances(python))
    assert fast.judge(push, unperturbed) == expected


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
    check_drawn_push(with_c(Params()), time, direction, dv)


@settings(max_examples=10, deadline=None)
@given(time=st.floats(0.0, 1.0), direction=st.floats(0.0, 360.0), dv=st.floats(0.0, 0.5))
def test_drawn_pushes_on_the_arc_equal_the_python_loop(time, direction, dv):
    check_drawn_push(with_c(load_scenario_params("turn")), time, direction, dv)  # rotated soles


def check_drawn_push(params, time, direction, dv):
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
    for scheme in (  # what the C loop runs
        replace(p, footsteps=replace(p.footsteps, mode="fixed")),
        replace(p, footsteps=replace(p.footsteps, relaxed_weight=1e4)),
    ):
        assert fast_loop_unsupported(scheme) is None and choose_loop(scheme) == "fast"
    nonlinear = replace(p, footsteps=replace(p.footsteps, mode="nonlinear"))
    assert choose_loop(nonlinear) == "python"
    with pytest.raises(ConfigError, match="linear C MPC"):
        choose_loop(nonlinear, "fast")
    timing = replace(p, gait=replace(p.gait, step_timing="adaptive"))
    assert "step_timing" in fast_loop_unsupported(timing)
    with pytest.raises(ConfigError, match="--loop"):
        choose_loop(p, "turbo")
    with pytest.raises(ConfigError, match="linear C MPC"):
        FastLoop(nonlinear)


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
    assert "\n" not in message and "walkopt_loop_simulate (C)" in message
    assert "status 3, bad input" in message
    with pytest.raises(ConfigError, match="push.time"):
        fast.simulate(Push(1e9, np.zeros(2)))
    timed = with_c(replace(params, gait=replace(params.gait, step_timing="adaptive")))
    retiming = CMPC(timed).lib  # a C MPC that re-times touchdowns: its loop refuses to run
    retiming.walkopt_loop_state_size.restype = ctypes.c_ulong
    state = ctypes.create_string_buffer(retiming.walkopt_loop_state_size())
    assert retiming.walkopt_loop_start(ctypes.byref(good), state, None) == 3
    assert fast.simulate().ticks == fast.ticks  # usable after the refusals


def test_c_loop_under_sanitizers_agrees_with_the_wrapper(tmp_path):
    params = with_c(Params())
    directory = build(params).parent  # the generated sources beside the cached library
    exe = tmp_path / "loop_asan"
    flags = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1", "-g",
             "-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all"]  # fmt: skip
    srcs = [ROOT / "harness" / "loop_harness.c"] + [
        directory / f for f in ("walkopt_loop.c", "walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")
    ]
    r = subprocess.run(["cc", *flags, f"-I{directory}", "-o", str(exe), *map(str, srcs), "-lm"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1")  # fmt: skip
    _, fast = loops(params)
    unperturbed = fast.simulate()
    for sample, index, dv in [(19, 10, (0.0, 0.2)), (19, 0, (-0.1, 0.1)), (40, 3, (0.05, -0.02))]:
        r = subprocess.run([str(exe), str(sample), str(index), *map(str, dv)], capture_output=True,
                           text=True, timeout=300, env=env)  # fmt: skip
        assert r.returncode == 0, r.stdout + r.stderr[-2000:]
        assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr
        run_line, event_line = r.stdout.split("\n")[:2]
        push = Push(sample * 0.1 + index * 0.005, np.array(dv))
        result = fast.simulate(push)
        failure = round(result.failure[0] / 0.1) if result.failure else -1
        diverged = round(result.diverged / 0.1) if result.diverged else -1
        assert run_line.split() == ["ticks", str(result.ticks), "fine", str(len(result.fine_times)),
                                    "landed", str(len(result.footsteps)), "failure", str(failure),
                                    "diverged", str(diverged)]  # fmt: skip
        words = event_line.split()
        assert words[0] == "event" and words[2] == "time"
        # The harness judges without the return check; the wrapper's judgement without it:
        fast._cfg.return_tolerance = 1e300
        try:
            fall = fast.judge(push, unperturbed)
        finally:
            fast._cfg.return_tolerance = params.simulation.return_tolerance
        events = {0: None, 1: "com_diverged", 2: "cop_outside_sole", 4: "solver_failure"}
        assert events[int(words[1])] == fall.reason
        if fall.fell:
            assert abs(float(words[3]) - fall.time_s) < 1e-6


def test_cpp_compiler_accepts_the_loop_header(tmp_path):
    directory = build(with_c(Params())).parent
    src = tmp_path / "use.cpp"
    src.write_text(
        '#include "walkopt_loop.h"\n'
        "int main() { static walkopt_loop_state st;\n"
        "  return walkopt_loop_start(0, &st, 0) == WALKOPT_BAD_INPUT ? 0 : 1; }\n"
    )
    objs = []
    for name in ("walkopt_loop.c", "walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c"):
        o = tmp_path / f"{name}.o"
        subprocess.run(["cc", "-std=c99", "-O1", "-c", str(directory / name), "-o", str(o),
                        f"-I{directory}"], check=True)  # fmt: skip
        objs.append(str(o))
    r = subprocess.run(["c++", "-Wall", "-Werror", f"-I{directory}", str(src), *objs, "-o",
                        str(tmp_path / "use"), "-lm"], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(tmp_path / "use")]).returncode == 0
