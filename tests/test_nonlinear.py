"""Nonlinear MPC (θ free): equal to the linear MPC with θ fixed, ipopt = SQP, rotated soles kept."""

import functools
import json
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from walkopt.analysis.scenario_run import run_scenario
from walkopt.config import load_params
from walkopt.controllers.linear import WalkingMPC
from walkopt.controllers.nonlinear import NonlinearMPC
from walkopt.formulation.constraints import constraint_set
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.metrics import margin_distances, sole_distances
from walkopt.simulation.scenarios import load_scenario_params, with_mode


@functools.cache
def nonlinear_run(scenario: str, solver: str = "sqp"):
    p = load_scenario_params(
        scenario, overrides=["footsteps.mode=nonlinear", f"nonlinear.solver={solver}"]
    )
    return run_scenario(p, scenario)


def _ticks(result, mpc, every=7):
    """(k, state, feet) of closed-loop ticks of ``result``, one every ``every``."""
    for k in range(0, result.ticks, every):
        c = mpc.timing.known(k)
        swing = result.fine_swing[min(k * 20, len(result.fine_swing) - 1)]
        feet = FeetState(result.footsteps[: c + 1], result.theta[: c + 1], swing)
        yield k, CoMState(result.states[k][:, 0], result.states[k][:, 1]), feet


def test_theta_fixed_equals_linear():
    p = load_scenario_params("turn")
    linear = WalkingMPC(p)
    r = simulate(p, mpc=linear)
    for solver in ("sqp", "ipopt"):
        nl = NonlinearMPC(p, solver=solver, fix_orientations=True)
        for k, state, feet in _ticks(r, linear):
            a, b = linear.solve(k, state, feet), nl.solve(k, state, feet)
            assert a.success and b.success, b.status
            n = linear.formulation.n_variables
            np.testing.assert_allclose(
                b.decision[:n], a.decision, atol=1e-6, err_msg=f"{solver} k={k}"
            )


def test_ipopt_and_sqp_agree_on_closed_loop_ticks():
    r = nonlinear_run("turn-push")
    p = r.params
    sqp, ipopt = NonlinearMPC(p, solver="sqp"), NonlinearMPC(p, solver="ipopt")
    worst = 0.0
    for k, state, feet in _ticks(r, sqp, every=5):
        a, b = sqp.solve(k, state, feet), ipopt.solve(k, state, feet)
        assert a.success and b.success, (a.status, b.status)
        worst = max(worst, float(np.abs(a.decision - b.decision).max()))
    assert worst < 1e-6, worst


@pytest.mark.parametrize("scenario", ["turn", "sharp-turn", "turn-push"])
def test_rotated_soles_hold(scenario):
    r = nonlinear_run(scenario)
    assert not r.summary["fell"], r.summary["fall_detail"]
    assert margin_distances(r).max() <= 1e-6  # rotated, shrunk sole at every sample
    assert sole_distances(r).max() <= 0  # true rotated sole on the 5 ms grid
    change = np.abs(np.diff(r.theta[1:]))
    assert change.max() <= r.params.footsteps.max_yaw_change + 1e-6


def test_sharp_turn_uses_the_orientation_freedom():
    """The planner asks 22.5 degrees per step; the nonlinear MPC keeps 0.17 rad per step."""
    r = nonlinear_run("sharp-turn")
    ref = np.abs(np.diff(r.reference_theta[1:]))
    assert ref.max() > 0.39
    assert np.abs(r.theta - r.reference_theta).max() > 0.05
    assert np.allclose(r.theta[-1], r.reference_theta[-1], atol=0.02)  # the turn is completed


def test_infeasible_theta_bound_is_a_reported_status():
    p = with_mode(load_params(overrides=["gait.path=arc"]), "nonlinear")
    turn_hard = constraint_set(
        "turn_hard", lambda h: (h.footstep_theta[0] - h.p.previous_theta, 0.5, ca.inf)
    )
    mpc = NonlinearMPC(p, [turn_hard], solver="sqp")
    com, feet = mpc.initial_state()
    plan = mpc.solve(0, com, feet)
    assert not plan.success and "fallback" in plan.status
    assert np.all(np.isfinite(plan.jerk))
    r = simulate(p, mpc=mpc)
    assert r.failure is not None and r.ticks == 0


def test_nonconvergent_sqp_falls_back_and_says_so():
    p = load_params(
        overrides=["gait.path=arc", "nonlinear.max_iter=1", "nonlinear.tolerance=1e-15"]
    )
    p = with_mode(p, "nonlinear")
    mpc = NonlinearMPC(p, solver="sqp")
    com, feet = mpc.initial_state()
    plan = mpc.solve(0, com, feet)  # one iteration cannot reach 1e-15
    assert not plan.success
    assert "Maximum_Iterations_Exceeded" in plan.status and "fallback: zero jerk" in plan.status


def test_nonlinear_user_constraint_is_accepted():
    """A reach disc (nonlinear in the footstep) is refused by the linear MPC, used by this one."""
    disc = constraint_set(
        "reach_disc", lambda h: (ca.sumsqr(h.footsteps[0, :] - h.p.previous_foot.T), 0, 0.215**2)
    )
    p = with_mode(load_params(), "nonlinear")
    r = simulate(p, mpc=NonlinearMPC(p, [disc]))
    assert r.failure is None
    reach = np.linalg.norm(np.diff(r.footsteps[1:], axis=0), axis=1)
    assert reach.max() <= 0.215 + 1e-6
    assert reach.max() > 0.2  # it binds: the reference steps reach 0.224 m


def test_compare_cli(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "walkopt", "compare", "--scenario", "turn-push",
         "--out", str(tmp_path), "--json", str(tmp_path / "c.json")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    c = json.loads((tmp_path / "c.json").read_text())
    for name in ("linear", "nonlinear-sqp", "nonlinear-ipopt"):
        row = c["controllers"][name]
        assert not row["fell"] and row["cop_margin_left_m"] > 0 and row["solve_time_p99_s"] > 0
    assert c["controllers"]["linear"]["max_orientation_deviation_rad"] == 0
    assert c["controllers"]["nonlinear-sqp"]["push_tolerance_mps"] > 0
    assert (tmp_path / "turn-push_linear_vs_nonlinear.png").stat().st_size > 20_000


def test_simulate_nonlinear_cli(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "walkopt", "simulate", "--scenario", "turn", "--footsteps",
         "nonlinear", "--json", str(tmp_path / "s.json")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["footsteps_mode"] == "nonlinear" and not s["fell"]
