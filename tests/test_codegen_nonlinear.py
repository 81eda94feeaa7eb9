"""The generated nonlinear C MPC (θ free): strict C99, CMake and sanitizer builds, the converged
closed loop equal to the Python SQP and ipopt closed loops, RTI close to it, random pushed ticks
equal to the Python SQP, user constraint sets, input checks, settings and the fallback."""

import ctypes
import functools
import os
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from walkopt.config import Params, load_params
from walkopt.controllers.c import TickInput
from walkopt.controllers.c_nonlinear import CNonlinearMPC, Settings
from walkopt.formulation.constraints import constraint_set
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.scenarios import get_scenario, load_scenario_params, scenario_push

STRICT = "-std=c99 -Wall -Wextra -Werror -pedantic"
NONLINEAR = ["footsteps.mode=nonlinear"]
SOURCES = ("walkopt_nmpc.c", "walkopt_nlp.c", "walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("ngen")
    r = subprocess.run([sys.executable, "-m", "walkopt", "codegen", "--mode", "nonlinear", "--out",
                        str(out)], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return out


def _csv(text):
    head, _, tail = text.partition("footstep,x_m,y_m,yaw_rad\n")
    ticks = np.array([[float(v) for v in line.split(",")] for line in head.splitlines()[1:]])
    steps = np.array([[float(v) for v in line.split(",")] for line in tail.splitlines()])
    return ticks, steps


def test_strict_build_and_run_matches_python_sqp(generated):
    """`make run`: the C closed loop of the straight walk, θ free, equals the Python SQP's."""
    r = subprocess.run(["make", "-s", "-C", str(generated), "run", f"CFLAGS={STRICT} -O2"],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr
    ticks, steps = _csv(r.stdout[r.stdout.index("time_s") :].split("make:")[0])
    py = simulate(load_params(overrides=NONLINEAR))
    assert len(ticks) == py.ticks and np.all(ticks[:, -1] == 0)
    np.testing.assert_allclose(ticks[:, 1:3], py.states[:-1, 0], atol=1e-8)
    np.testing.assert_allclose(ticks[:, 5:7], py.jerks, atol=1e-6)
    np.testing.assert_allclose(steps[:, 1:3], py.footsteps, atol=1e-8)
    np.testing.assert_allclose(steps[:, 3], py.theta, atol=1e-8)
    assert np.abs(steps[2:, 3]).max() > 1e-3  # θ is free: the soles turn a little on the walk


def test_cmake_build_and_cpp_header(generated, tmp_path):
    build = tmp_path / "build"
    for cmd in (["cmake", "-S", str(generated), "-B", str(build), f"-DCMAKE_C_FLAGS={STRICT}"],
                ["cmake", "--build", str(build)]):  # fmt: skip
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
    for exe in ("walkopt_nmpc_main", "walkopt_main"):
        r = subprocess.run([str(build / exe)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 0 and "footstep,x_m" in r.stdout
    cpp = tmp_path / "use.cpp"
    cpp.write_text(
        '#include "walkopt_nmpc.h"\nint main() { return walkopt_nmpc_init(0, 0) == 3 ? 0 : 1; }\n'
    )
    r = subprocess.run(["c++", "-Wall", "-Werror", f"-I{generated}", "-c", str(cpp), "-o",
                        str(tmp_path / "use.o")], capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr


COPY_TEST = r"""
#include <string.h>
#include "walkopt_nmpc.h"
/* Both modes' closed loops of main_nmpc.c, stepped by `ref`, and by `ws` until tick 40, where ws is
 * copied by struct assignment and overwritten with garbage: the copy must go on exactly as ref. */
static walkopt_nmpc_workspace ref, ws, copy;
int run(int mode) {
    walkopt_nmpc_settings s = {0, WALKOPT_NL_MAX_ITER, WALKOPT_NL_TOL};
    walkopt_lmpc_input in;
    walkopt_nmpc_output a, b;
    double feet[WALKOPT_N_FOOTSTEPS][3], x[3] = {0, 0, 0}, y[3] = {0, 0, 0};
    const double T = WALKOPT_T;
    int k, i, landed = 2;
    walkopt_nmpc_workspace *mine = &ws;
    s.mode = mode;
    if (walkopt_nmpc_init(&ref, &s) != WALKOPT_OK || walkopt_nmpc_init(&ws, &s) != WALKOPT_OK) return 1;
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
        if (walkopt_nmpc_step(&ref, &in, &a) != walkopt_nmpc_step(mine, &in, &b)) return 2;
        if (memcmp(a.w, b.w, sizeof a.w) != 0 || a.iterations != b.iterations) return 4;
        for (i = 0; i < 3; ++i) { /* a crude integration: the test is about the workspaces */
            x[i] += T * (i < 2 ? x[i + 1] : a.jerk[0]);
            y[i] += T * (i < 2 ? y[i + 1] : a.jerk[1]);
        }
        if (landed < WALKOPT_N_FOOTSTEPS && k + 1 == walkopt_touchdown[landed]) {
            feet[landed][0] = a.footsteps[0][0];
            feet[landed][1] = a.footsteps[0][1];
            feet[landed][2] = a.theta[0];
            ++landed;
        }
    }
    return 0;
}
int main(void) {
    int r = run(WALKOPT_NMPC_CONVERGED);
    return r ? r : 10 * run(WALKOPT_NMPC_RTI);
}
"""


def test_sanitizers_and_workspace_copy(generated, tmp_path):
    """The example (both modes) and a copied workspace under ASan + UBSan: no report, and the copy
    steps exactly as the original (no pointers into itself)."""
    flags = [*STRICT.split(), "-O0", "-g", "-fsanitize=address,undefined", "-fno-omit-frame-pointer",
             "-fno-sanitize-recover=all"]  # fmt: skip
    objects = []
    for f in SOURCES:  # compiled once (the tables are large), linked into both programs
        objects.append(str(tmp_path / f.replace(".c", ".o")))
        r = subprocess.run(["cc", *flags, "-c", str(generated / f), "-o", objects[-1]],
                           capture_output=True, text=True)  # fmt: skip
        assert r.returncode == 0, r.stderr
    (tmp_path / "copy.c").write_text(COPY_TEST)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=1",
               UBSAN_OPTIONS="print_stacktrace=1")  # fmt: skip
    for main, args in ((generated / "main_nmpc.c", [[], ["rti"]]), (tmp_path / "copy.c", [[]])):
        exe = tmp_path / f"{main.stem}_asan"
        cmd = ["cc", *flags, f"-I{generated}", "-o", str(exe), str(main), *objects, "-lm"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        for a in args:
            r = subprocess.run([str(exe), *a], capture_output=True, text=True, timeout=600, env=env)
            assert r.returncode == 0, (main.name, a, r.returncode, r.stderr[-2000:])
            assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr


def _run(scenario, overrides=(), extra=()):
    p = load_scenario_params(scenario, overrides=[*NONLINEAR, *overrides])
    return simulate(p, scenario_push(get_scenario(scenario), p), extra_constraints=extra)


@pytest.mark.parametrize("scenario", ["turn", "sharp-turn", "turn-push", "lateral-push"])
def test_converged_c_equals_python_sqp_and_ipopt(scenario):
    """Converged C SQP == Python SQP (exact Hessian, qpOASES) == ipopt, closed loop, to 1e-6; RTI
    stays within millimetres of it and does not fall."""
    c = _run(scenario, ["solver.backend=c"])
    rti = _run(scenario, ["solver.backend=c", "nonlinear.c_mode=rti"])
    runs = {"sqp": _run(scenario), "ipopt": _run(scenario, ["nonlinear.solver=ipopt"])}
    assert c.failure is None and rti.failure is None and rti.diverged is None
    assert all(s.startswith("solved") for s in c.statuses)
    for r in runs.values():
        assert r.failure is None and r.ticks == c.ticks
        assert np.abs(r.states - c.states).max() < 1e-6
        assert np.abs(r.footsteps - c.footsteps).max() < 1e-6
        assert np.abs(r.theta - c.theta).max() < 1e-6
    assert rti.ticks == c.ticks
    assert all(s.startswith("solved") for s in rti.statuses)
    assert np.abs(rti.footsteps - c.footsteps).max() < 5e-3
    assert np.abs(rti.theta - c.theta).max() < 0.05


def test_nonlinear_user_constraint_reaches_the_c_code():
    """A reach disc (nonlinear in the footstep) is compiled into the C NLP and binds there."""
    disc = constraint_set(
        "reach_disc", lambda h: (ca.sumsqr(h.footsteps[0, :] - h.p.previous_foot.T), 0, 0.215**2)
    )
    p = load_params(overrides=NONLINEAR)
    a = simulate(p, extra_constraints=[disc])
    b = simulate(p, mpc=CNonlinearMPC(p.with_overrides({"solver.backend": "c"}), [disc]))
    assert b.failure is None
    assert np.abs(a.footsteps - b.footsteps).max() < 1e-6
    reach = np.linalg.norm(np.diff(b.footsteps[1:], axis=0), axis=1)
    assert 0.2 < reach.max() <= 0.215 + 1e-6


@functools.cache
def _cnmpc(mode="converged"):
    return CNonlinearMPC(load_params(overrides=[*NONLINEAR, "solver.backend=c",
                                                f"nonlinear.c_mode={mode}"]))  # fmt: skip


def _tick_input(k=20):
    mpc = _cnmpc()
    r = simulate(Params())
    c = mpc.timing.known(k)
    feet = FeetState(r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[k * 20])
    return mpc, CoMState(r.states[k][:, 0], r.states[k][:, 1]), feet, k


def test_bad_inputs_are_status_codes_and_write_nothing():
    mpc, state, feet, k = _tick_input()
    assert mpc.step(k, state, feet)[0] == 0
    landed = np.ascontiguousarray(np.column_stack([feet.positions, feet.theta]))
    dp = ctypes.POINTER(ctypes.c_double)

    def call(x=None, n_reference=None, sample=k, n_landed=None):
        x = tuple(state.x) if x is None else x
        n_reference = len(mpc._reference) if n_reference is None else n_reference
        inp = TickInput(sample, (ctypes.c_double * 3)(*x), (ctypes.c_double * 3)(*state.y),
                       landed.ctypes.data_as(dp), len(landed) if n_landed is None else n_landed,
                       (ctypes.c_double * 2)(*feet.swing_position),
                       mpc._reference.ctypes.data_as(dp), n_reference)  # fmt: skip
        out = mpc._Output()
        ctypes.memset(ctypes.byref(out), 0x5A, ctypes.sizeof(out))
        before = bytes(out)
        status = mpc.lib.walkopt_nmpc_step(mpc._ws, ctypes.byref(inp), ctypes.byref(out))
        return status, bytes(out) == before

    assert call() == (0, False)
    assert call(x=(np.nan, 0.0, 0.0)) == (3, True)
    assert call(x=(np.inf, 0.0, 0.0)) == (3, True)
    assert call(n_reference=2**30) == (3, True)
    assert call(n_reference=1) == (3, True)
    assert call(sample=10_000) == (3, True) and call(sample=-1) == (3, True)
    assert call(n_landed=len(landed) - 1) == (3, True)  # inconsistent with the gait
    assert call() == (0, False)
    assert mpc.lib.walkopt_nmpc_step(None, None, None) == 3
    assert mpc.lib.walkopt_nmpc_init(None, None) == 3


def test_settings_are_checked():
    mpc = _cnmpc()
    ws = ctypes.create_string_buffer(mpc.lib.walkopt_nmpc_workspace_size())
    assert mpc.lib.walkopt_nmpc_init(ws, None) == 0
    for bad in (Settings(2, 10, 1e-9), Settings(1, 0, 1e-9), Settings(1, 1001, 1e-9),
                Settings(1, 10, 0.0), Settings(1, 10, float("nan"))):  # fmt: skip
        assert mpc.lib.walkopt_nmpc_init(ws, ctypes.byref(bad)) == 3
    mpc.reset()


def test_infeasible_and_iteration_limit_give_a_defined_command():
    """A user θ bound that contradicts the orientation-change limit: infeasible, zero jerk and the
    reference footsteps; one QP with a tolerance it cannot meet: the iteration limit."""
    turn_hard = constraint_set(
        "turn_hard", lambda h: (h.footstep_theta[0] - h.p.previous_theta, 0.5, ca.inf)
    )
    p = load_params(overrides=["gait.path=arc", *NONLINEAR, "solver.backend=c"])
    mpc = CNonlinearMPC(p, [turn_hard])
    com, feet = mpc.initial_state()
    plan = mpc.solve(0, com, feet)
    assert not plan.success and plan.status.startswith("infeasible")
    assert "fallback (C): zero jerk, reference footsteps" in plan.status
    assert np.all(plan.jerk == 0)
    np.testing.assert_allclose(plan.footstep_theta, mpc.reference.theta[2 : 2 + mpc.formulation.m])
    q = p.with_overrides({"nonlinear.max_iter": 1, "nonlinear.tolerance": 1e-300})
    mpc = CNonlinearMPC(q)
    plan = mpc.solve(0, com, feet)
    assert not plan.success and plan.status.startswith("iteration limit")
    assert mpc.last_iterations == 1


@functools.cache
def _python_sqp():
    from walkopt.controllers.nonlinear import NonlinearMPC

    p = load_params(overrides=["gait.path=arc", *NONLINEAR])
    return NonlinearMPC(p), simulate(p)


@settings(max_examples=15, deadline=None)
@given(
    k=st.integers(5, 150),
    dvx=st.floats(-0.15, 0.15),
    dvy=st.floats(-0.15, 0.15),
)
def test_property_c_equals_python_sqp_on_random_pushed_ticks(k, dvx, dvy):
    """A random tick of the arc walk, the CoM velocity pushed: the converged C (cold, from the
    reference) and the Python SQP return the same solution, feasible to 1e-9, or both fail."""
    py, run = _python_sqp()
    c = _cnmpc_arc()
    k = min(k, run.ticks - 1)
    n = c.timing.known(k)
    feet = FeetState(run.footsteps[: n + 1], run.theta[: n + 1], run.fine_swing[k * 20])
    x, y = run.states[k][:, 0].copy(), run.states[k][:, 1].copy()
    x[1] += dvx
    y[1] += dvy
    state = CoMState(x, y)
    py.reset()
    c.reset()
    a, b = py.solve(k, state, feet), c.solve(k, state, feet)
    assert a.success == b.success
    if a.success:
        f = c.formulation
        values = c.schedule.parameters(k, state, feet)
        p = f.pack(values)
        g = np.array(ca.Function("g", [f.nlp.w, f.nlp.p], [f.nlp.g])(b.decision, p)).ravel()
        lo, up = (np.array(v).ravel() for v in f.nlp.bounds(p))
        assert np.all(g >= lo - 1e-9) and np.all(g <= up + 1e-9)
        if np.abs(a.decision - b.decision).max() >= 1e-6:
            # The NLP is nonconvex in θ: two SQPs may stop at different local solutions (drawn
            # once: k = 9, push (0.14, -0.14) m/s, costs 7278 in C and 7683 in Python). Then each
            # must be one: ipopt started there stays there.
            for w in (a.decision, b.decision):
                assert np.abs(_ipopt_from(f, w, p, lo, up) - w).max() < 1e-6


def _ipopt_from(f, w0, p, lo, up):
    """ipopt's solution of the tick's NLP started at w0 (bound_relax_factor 0: exact bounds)."""
    nlp = {"x": f.nlp.w, "p": f.nlp.p, "f": f.nlp.f, "g": f.nlp.g}
    opts = {"tol": 1e-12, "bound_relax_factor": 0.0, "mu_init": 1e-8, "print_level": 0,
            "warm_start_init_point": "yes"}  # fmt: skip
    solver = ca.nlpsol("local", "ipopt", nlp, {"print_time": False, "ipopt": opts})
    return np.array(solver(x0=w0, p=p, lbg=lo, ubg=up)["x"]).ravel()


@functools.cache
def _cnmpc_arc():
    return CNonlinearMPC(load_params(overrides=["gait.path=arc", *NONLINEAR, "solver.backend=c"]))
