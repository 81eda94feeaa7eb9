"""The generated C MPC: strict C99 build, CMake build, sanitizers, closed loop equal to the CasADi
path, input checks and status codes, and a property test against qpOASES."""

import ctypes
import functools
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from walkopt.config import Params
from walkopt.controllers.c import CMPC
from walkopt.controllers.linear import WalkingMPC
from walkopt.formulation.constraints import constraint_set
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.push import Push
from walkopt.simulation.scenarios import (
    SCENARIOS,
    get_scenario,
    load_scenario_params,
    scenario_push,
)

STRICT = "-std=c99 -Wall -Wextra -Werror -pedantic"


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen")
    r = subprocess.run([sys.executable, "-m", "walkopt", "codegen", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return out


def _csv(text):
    head, _, tail = text.partition("footstep,x_m,y_m,yaw_rad\n")
    ticks = np.array([[float(v) for v in line.split(",")] for line in head.splitlines()[1:]])
    steps = np.array([[float(v) for v in line.split(",")] for line in tail.splitlines()])
    return ticks, steps


def test_strict_build_and_run_matches_python(generated):
    r = subprocess.run(["make", "-s", "-C", str(generated), "run", f"CFLAGS={STRICT} -O2"],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    ticks, steps = _csv(r.stdout[r.stdout.index("time_s") :].split("make:")[0])
    py = simulate(Params())
    assert len(ticks) == py.ticks and np.all(ticks[:, -1] == 0)
    np.testing.assert_allclose(ticks[:, 1], py.states[:-1, 0, 0], atol=1e-8)
    np.testing.assert_allclose(ticks[:, 2], py.states[:-1, 0, 1], atol=1e-8)
    np.testing.assert_allclose(ticks[:, 5:7], py.jerks, atol=1e-7)
    np.testing.assert_allclose(steps[:, 1:3], py.footsteps, atol=1e-8)


def test_cmake_build(generated, tmp_path):
    build = tmp_path / "build"
    for cmd in (["cmake", "-S", str(generated), "-B", str(build), f"-DCMAKE_C_FLAGS={STRICT}"],
                ["cmake", "--build", str(build)]):  # fmt: skip
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run([str(build / "walkopt_main")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "footstep,x_m" in r.stdout


def _run_main_under_sanitizers(generated, tmp_path, *args: str) -> str:
    """main.c of ``generated`` built with ASan + UBSan and run (with ``args``); its stdout."""
    exe = tmp_path / "walkopt_asan"
    flags = [*STRICT.split(), "-O1", "-g", "-fsanitize=address,undefined", "-fno-omit-frame-pointer",
             "-fno-sanitize-recover=all"]  # fmt: skip
    srcs = [str(generated / f) for f in ("main.c", "walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    r = subprocess.run(["cc", *flags, "-o", str(exe), *srcs, "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    env = dict(
        os.environ,
        ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
        UBSAN_OPTIONS="print_stacktrace=1",
    )
    r = subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr
    return r.stdout


def test_sanitizers_find_nothing(generated, tmp_path):
    _run_main_under_sanitizers(generated, tmp_path)


def test_sanitizers_with_adaptive_timing_and_a_push(tmp_path):
    """The C closed loop of main.c with gait.step_timing = adaptive and a push (CLI arguments) that
    brings the next touchdown 3 samples forward: clean under ASan and UBSan, and the footsteps and
    CoM equal to the Python closed loop's (whose plant main.c's is)."""
    out = tmp_path / "gen"
    r = subprocess.run([sys.executable, "-m", "walkopt", "codegen", "--out", str(out),
                        "--set", "gait.step_timing=adaptive"],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    stdout = _run_main_under_sanitizers(out, tmp_path, "15", "0", "0.15")
    ticks, steps = _csv(stdout)
    p = Params().with_overrides({"gait.step_timing": "adaptive"})
    py = simulate(p, Push(1.5, np.array([0.0, 0.15])))
    assert py.timing.delays == (0, -3) and py.diverged is None
    assert len(ticks) == py.ticks and np.all(ticks[:, -1] == 0)
    np.testing.assert_allclose(ticks[:, 1:3], py.states[:-1, 0, :], atol=1e-8)
    np.testing.assert_allclose(steps[:, 1:3], py.footsteps, atol=1e-8)


@pytest.mark.parametrize(
    "scenario,dv,delays",
    [
        ("lateral-push", 0.25, (0, -2)),  # toward the swing side: the next touchdown earlier
        ("lateral-push", -0.2, (0, 3)),  # toward the stance side: held back
        ("diagonal-push", 0.3, (0, -2)),
    ],
)
def test_c_closed_loop_with_adaptive_timing_equals_python(scenario, dv, delays):
    """Step timing adaptation in the C (candidate layouts as tables, each solved by wqp, the lowest
    full cost kept): the same touchdowns as the Python MPC, the closed loops equal to 1e-8."""
    p = load_scenario_params(scenario, overrides=["gait.step_timing=adaptive"])
    push = scenario_push(get_scenario(scenario), p)
    push = Push(push.time, push.dv / np.linalg.norm(push.dv) * dv)
    a, b = simulate(p, push), simulate(p.with_overrides({"solver.backend": "c"}), push)
    assert a.timing.delays == b.timing.delays == delays
    assert a.diverged is None and b.diverged is None and b.failure is None
    np.testing.assert_array_equal(a.touchdown_times, b.touchdown_times)
    assert np.abs(a.jerks - b.jerks).max() < 1e-8
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-8


HEXAGON = (
    "robot.sole=[[0.11,0.0],[0.06,0.065],[-0.08,0.065],[-0.11,0.0],[-0.08,-0.065],[0.06,-0.065]]"
)


@pytest.mark.parametrize(
    "scenario,overrides",
    [(s, []) for s in SCENARIOS]  # turns and turn-push: rotated soles
    + [("lateral-push", [HEXAGON])],  # a polygonal sole
)
def test_c_closed_loop_equals_casadi(scenario, overrides):
    p = load_scenario_params(scenario, overrides=overrides)
    pc = p.with_overrides({"solver.backend": "c"})
    push = scenario_push(get_scenario(scenario), p)
    a, b = simulate(p, push), simulate(pc, push)
    assert b.failure is None and a.ticks == b.ticks
    assert np.abs(a.jerks - b.jerks).max() < 1e-8
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-8


@pytest.mark.parametrize("scenario", ["walk", "lateral-push", "turn-push"])
def test_c_fixed_scheme_equals_casadi(scenario):
    """footsteps.mode = fixed generated (no footstep variables, WALKOPT_MF = 0): the same closed
    loop as the CasADi MPC, the pushed runs falling at the same time."""
    p = load_scenario_params(scenario, overrides=["footsteps.mode=fixed"])
    push = scenario_push(get_scenario(scenario), p)
    a, b = simulate(p, push), simulate(p.with_overrides({"solver.backend": "c"}), push)
    assert a.ticks == b.ticks and a.diverged == b.diverged and b.failure is None
    assert np.abs(a.jerks - b.jerks).max() < 1e-8
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-12  # the reference's
    assert (a.diverged is None) == (push is None)


@pytest.mark.parametrize("scenario", ["lateral-push", "turn-push"])
def test_c_relaxed_variant_equals_casadi(scenario):
    """footsteps.relaxed_weight > 0 generated (a second QP variant: its g, J and G tables): after
    the detected push the lower footstep weight moves the steps (by more than 1 cm against the
    nominal weight), and the C closed loop equals the CasADi one."""
    p = load_scenario_params(scenario, overrides=["footsteps.relaxed_weight=1e4"])
    push = scenario_push(get_scenario(scenario), p)
    a, b = simulate(p, push), simulate(p.with_overrides({"solver.backend": "c"}), push)
    nominal = simulate(load_scenario_params(scenario), push)
    assert np.abs(a.footsteps - nominal.footsteps).max() > 0.01
    assert a.ticks == b.ticks and a.diverged is None and b.diverged is None
    assert np.abs(a.jerks - b.jerks).max() < 1e-8
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-8


def test_c_closed_loop_with_equality_and_inequality_user_rows():
    """A user set of both kinds: the first future footstep 5 cm behind its reference exactly (an
    equality row) and the CoM within 8 cm of y = 0 (inequality rows), in CasADi and in C."""
    rows = [
        constraint_set("step_on_a_mark", lambda h: (h.footsteps[0, 0] - h.p.footstep_ref[0, 0], -0.05, -0.05)),
        constraint_set("com_corridor", lambda h: (h.com[:, 1], -0.08, 0.08)),
    ]  # fmt: skip
    p = Params()
    a = simulate(p, extra_constraints=rows)
    b = simulate(p, mpc=CMPC(p, rows))
    assert a.failure is None and b.failure is None and a.ticks == b.ticks
    assert np.abs(a.jerks - b.jerks).max() < 1e-8
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-8


@pytest.mark.parametrize("scenario", ["lateral-push", "turn-push"])
def test_c_tick_parameters_are_the_python_ones(scenario):
    """One source: on every tick of a closed loop (pushed, rotated soles, both double supports)
    the C's parameter vector equals the Python schedule's, entry for entry."""
    p = load_scenario_params(scenario)
    r = simulate(p, scenario_push(get_scenario(scenario), p))
    mpc = CMPC(p)
    for k in range(r.ticks):
        c = mpc.timing.known(k)
        feet = FeetState(r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[k * 20])
        state = CoMState(r.states[k][:, 0], r.states[k][:, 1])
        python = mpc.formulation.pack(mpc.schedule.parameters(k, state, feet))
        np.testing.assert_array_equal(mpc.parameter_vector(k, state, feet), python)


@functools.cache
def _cmpc():
    return CMPC(Params())


def _tick_input(k=20):
    mpc = _cmpc()
    r = simulate(Params())
    c = mpc.timing.known(k)
    feet = FeetState(r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[k * 20])
    return mpc, CoMState(r.states[k][:, 0], r.states[k][:, 1]), feet, k


def test_bad_inputs_are_status_codes():
    mpc, state, feet, k = _tick_input()
    assert mpc.step(k, state, feet)[0] == 0
    nan = CoMState.__new__(CoMState)
    object.__setattr__(nan, "x", np.array([np.nan, 0, 0]))
    object.__setattr__(nan, "y", state.y)
    assert mpc.step(k, nan, feet)[0] == 3
    assert mpc.step(10_000, state, feet)[0] == 3  # time outside the gait
    assert mpc.step(-1, state, feet)[0] == 3
    wrong = FeetState(feet.positions[:-1], feet.theta[:-1], feet.swing_position)
    assert mpc.step(k, state, wrong)[0] == 3  # landed feet inconsistent with the gait
    assert mpc.lib.walkopt_lmpc_step(None, None, None) == 3  # null pointers
    assert mpc.lib.walkopt_lmpc_init(None) == 3


def test_bad_input_writes_nothing_to_out():
    """WALKOPT_BAD_INPUT leaves every byte of out as it was; sizes that would overflow an int
    (3 n_reference with n_reference = 2^30) are refused, not read."""
    mpc, state, feet, k = _tick_input()
    landed = np.ascontiguousarray(np.column_stack([feet.positions, feet.theta]))
    dp = ctypes.POINTER(ctypes.c_double)

    def call(x=None, n_reference=None):
        x = tuple(state.x) if x is None else x
        n_reference = len(mpc._reference) if n_reference is None else n_reference
        inp = mpc._Input(k, (ctypes.c_double * 3)(*x), (ctypes.c_double * 3)(*state.y),
                         landed.ctypes.data_as(dp), len(landed),
                         (ctypes.c_double * 2)(*feet.swing_position),
                         mpc._reference.ctypes.data_as(dp), n_reference)  # fmt: skip
        out = mpc._Output()
        ctypes.memset(ctypes.byref(out), 0x5A, ctypes.sizeof(out))
        before = bytes(out)
        status = mpc.lib.walkopt_lmpc_step(mpc._ws, ctypes.byref(inp), ctypes.byref(out))
        return status, bytes(out) == before

    assert call() == (0, False)
    assert call(x=(np.nan, 0.0, 0.0)) == (3, True)
    assert call(n_reference=2**30) == (3, True)
    assert call(n_reference=1) == (3, True)
    assert call() == (0, False)


COPY_TEST = r"""
#include <string.h>
#include "walkopt_lmpc.h"
/* The closed loop of main.c, stepped by `ref`, and by `ws` until tick 40, where ws is copied by
 * struct assignment and overwritten with garbage: the copy must go on exactly as ref. */
static walkopt_lmpc_workspace ref, ws, copy;
int main(void) {
    walkopt_lmpc_input in;
    walkopt_lmpc_output a, b;
    double feet[WALKOPT_N_FOOTSTEPS][3], x[3] = {0, 0, 0}, y[3] = {0, 0, 0};
    const double T = WALKOPT_T;
    int k, i, landed = 2;
    walkopt_lmpc_workspace *mine = &ws;
    if (walkopt_lmpc_init(&ref) != WALKOPT_OK || walkopt_lmpc_init(&ws) != WALKOPT_OK) return 1;
    memcpy(feet, walkopt_reference, sizeof feet);
    x[0] = (feet[0][0] + feet[1][0]) / 2;
    y[0] = (feet[0][1] + feet[1][1]) / 2;
    for (k = 0; k < WALKOPT_TICKS; ++k) {
        in.sample = k;
        memcpy(in.com_x, x, sizeof x);
        memcpy(in.com_y, y, sizeof y);
        in.footsteps = &feet[0][0];
        in.n_landed = landed;
        in.swing[0] = feet[landed - 2][0];
        in.swing[1] = feet[landed - 2][1];
        in.reference = &walkopt_reference[0][0];
        in.n_reference = WALKOPT_N_REFERENCE;
        if (k == 40) {
            copy = ws;
            memset(&ws, 0x5A, sizeof ws);
            mine = &copy;
        }
        if (walkopt_lmpc_step(&ref, &in, &a) != WALKOPT_OK) return 2;
        if (walkopt_lmpc_step(mine, &in, &b) != WALKOPT_OK) return 3;
        if (memcmp(a.u, b.u, sizeof a.u) != 0 || a.iterations != b.iterations) return 4;
        for (i = 0; i < 3; ++i) { /* a crude integration: the test is about the workspaces */
            x[i] += T * (i < 2 ? x[i + 1] : a.jerk[0]);
            y[i] += T * (i < 2 ? y[i + 1] : a.jerk[1]);
        }
        if (landed < WALKOPT_N_FOOTSTEPS && k + 1 == walkopt_touchdown[landed]) {
            feet[landed][0] = a.footsteps[0][0];
            feet[landed][1] = a.footsteps[0][1];
            ++landed;
        }
    }
    return 0;
}
"""


def test_workspace_copy_is_independent(generated, tmp_path):
    """No pointers into itself: a workspace copied by struct assignment works on its own (ASan,
    UBSan)."""
    src = tmp_path / "copy.c"
    src.write_text(COPY_TEST)
    exe = tmp_path / "copy"
    flags = [
        *STRICT.split(),
        "-O1",
        "-g",
        "-fsanitize=address,undefined",
        "-fno-sanitize-recover=all",
    ]
    srcs = [str(generated / f) for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    r = subprocess.run(["cc", *flags, f"-I{generated}", "-o", str(exe), str(src), *srcs, "-lm"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert "runtime error" not in r.stderr


def test_yaw_outside_the_tables_is_solved_exactly():
    """A yaw that no phase table was prepared for: A from CasADi, G formed as needed; the same
    plan as the Python MPC."""
    mpc, state, feet, k = _tick_input(30)
    py = WalkingMPC(Params())
    turned = FeetState(feet.positions, feet.theta + 0.1, feet.swing_position)
    mpc.reset()
    status, u, _ = mpc.step(k, state, turned)
    assert status == 0
    assert np.abs(u - py.solve(k, state, turned).decision).max() < 1e-8


def test_infeasible_is_reported_with_a_defined_command():
    impossible = constraint_set("impossible", lambda h: (h.footsteps[0, 1], 5.0, 6.0))
    mpc = CMPC(Params(), [impossible])
    com, feet = mpc.initial_state()
    status, u, fallback = mpc.step(0, com, feet)
    assert status == 1 and fallback == 2 and np.all(np.isfinite(u))  # WALKOPT_FALLBACK_REFERENCE
    assert np.all(u[: mpc.formulation.N] == 0)  # no previous plan: zero jerk, reference steps
    mpc.reset()
    plan = mpc.solve(0, com, feet)  # the C's fallback is the plan's, reported once
    assert (
        not plan.success
        and plan.status == "infeasible; fallback (C): zero jerk, reference footsteps"
    )
    assert np.array_equal(plan.decision, u)


def test_two_workspaces_are_independent():
    a, b = CMPC(Params()), CMPC(Params())
    mpc, state, feet, k = _tick_input()
    ua = a.step(k, state, feet)[1]
    b.step(k + 1 if k + 1 < 30 else k, state, feet)  # b does something else in between
    assert np.array_equal(a.step(k, state, feet)[1], ua)


@settings(max_examples=40, deadline=None)
@given(k=st.integers(0, 110), dvx=st.floats(-0.2, 0.2), dvy=st.floats(-0.2, 0.2))
def test_property_c_solution_is_feasible_and_optimal(k, dvx, dvy):
    mpc = _cmpc()
    py = WalkingMPC(Params())
    r = simulate(Params())
    c = mpc.timing.known(k)
    x = r.states[k].copy()
    x[1] += [dvx, dvy]
    feet = FeetState(
        r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[min(k * 20, len(r.fine_swing) - 1)]
    )
    state = CoMState(x[:, 0], x[:, 1])
    mpc.reset()
    status, u, _ = mpc.step(k, state, feet)
    assert status == 0
    qp = {n: np.array(v) for n, v in py.qp_data(k, state, feet).items()}
    Au = qp["A"] @ u
    assert np.all(Au >= qp["lba"].ravel() - 1e-9) and np.all(Au <= qp["uba"].ravel() + 1e-9)
    ref = py.solve(k, state, feet).decision
    assert np.abs(u - ref).max() < 1e-8


def test_user_constraint_reaches_the_c_code():
    """A user constraint set flows through the Function into the generated C: same plan."""
    line = constraint_set("right_foot_line", lambda h: (h.footsteps[0, 1], -0.08, 10.0))
    c = simulate(Params(), mpc=CMPC(Params(), [line]))
    py = simulate(Params(), extra_constraints=[line])
    assert c.footsteps[2::2, 1].min() >= -0.08 - 1e-9
    assert np.abs(c.footsteps - py.footsteps).max() < 1e-8


def test_cpp_compiler_accepts_the_header(generated, tmp_path):
    src = tmp_path / "use.cpp"
    src.write_text(
        '#include "walkopt_lmpc.h"\nint main() { walkopt_lmpc_workspace ws; return walkopt_lmpc_init(&ws); }\n'
    )
    srcs = [str(generated / f) for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    objs = []
    for s in srcs:
        o = tmp_path / (os.path.basename(s) + ".o")
        subprocess.run(
            ["cc", "-std=c99", "-O1", "-c", s, "-o", str(o), f"-I{generated}"], check=True
        )
        objs.append(str(o))
    r = subprocess.run(["c++", "-Wall", "-Werror", f"-I{generated}", str(src), *objs, "-o", str(tmp_path / "use"), "-lm"],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(tmp_path / "use")]).returncode == 0
