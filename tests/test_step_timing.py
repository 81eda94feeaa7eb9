"""gait.step_timing = adaptive: the MPC chooses the next touchdown after a detected push.

The candidates are the same QP Function with another timing's parameters; the unperturbed walk is
the fixed-timing one; a pushed run respects (30) with the chosen timing and keeps the CoP in the sole.
"""

import dataclasses

import numpy as np
import pytest

from walkopt.config import Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.exceptions import ConfigError
from walkopt.gait.schedule import FeetState
from walkopt.gait.timing import GaitTiming
from walkopt.model.dynamics import LIPM, CoMState
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.metrics import judge_fall, sole_distances, swing_speed_excess
from walkopt.simulation.push import Push

ADAPTIVE = Params().with_overrides({"gait.step_timing": "adaptive"})


def test_with_touchdown_shifts_the_later_phases():
    t = GaitTiming.from_params(Params().gait)
    u = t.with_touchdown(3, 21)
    assert u.touchdown(3) == 21 and u.liftoff(3) == t.liftoff(3)
    for j in range(4, t.n_footsteps):
        assert u.touchdown(j) == t.touchdown(j) - 2 and u.liftoff(j) == t.liftoff(j) - 2
    assert u.end_sample == t.end_sample - 2
    assert [u.support(s).footsteps for s in range(16, 30)] == [(2,)] * 6 + [(3,)] * 8
    assert u.with_touchdown(3, 23) == t  # back to nominal: no delays
    for s in range(t.end_sample + 3):
        assert GaitTiming(**{**t.__dict__, "delays": (0, 0)}).support(s) == t.support(s)


@pytest.mark.parametrize("scenario", ["walk", "turn", "sharp-turn"])
def test_unperturbed_walk_keeps_the_nominal_timing_and_footsteps(scenario):
    from walkopt.simulation.scenarios import load_scenario_params

    params = load_scenario_params(scenario)
    fixed = simulate(params)
    adaptive = simulate(params.with_overrides({"gait.step_timing": "adaptive"}))
    np.testing.assert_array_equal(adaptive.touchdown_times, fixed.touchdown_times)
    np.testing.assert_allclose(adaptive.footsteps, fixed.footsteps, atol=1e-9, rtol=0)
    assert adaptive.timing.delays == ()


def test_candidate_qps_equal_step_by_step_rollouts():
    """A candidate touchdown at sample s: its parameters are the supports and swing time of that
    timing, and the QP Function's predictions are the LIPM rolled out sample by sample."""
    mpc = WalkingMPC(ADAPTIVE)
    mpc.reset()
    t, N, model = mpc.timing, mpc.formulation.N, LIPM(0.814, 9.81)
    k, c = 20, 2  # single support 2 on F_2, F_3 in the air, nominal touchdown 23
    rng = np.random.default_rng(14)
    feet = FeetState(mpc.reference.positions[: c + 1].copy(), mpc.reference.theta[: c + 1].copy(),
                     mpc.reference.positions[1] + [0.05, 0.0])  # fmt: skip
    state = CoMState(rng.normal(size=3) * 0.1, rng.normal(size=3) * 0.1)
    for s in (21, 22, 23, 24, 26):
        schedule = dataclasses.replace(mpc.schedule, timing=t.with_touchdown(c + 1, s))
        values = schedule.parameters(k, state, feet)
        assert values["swing_time"][0] == pytest.approx((s - k) * t.T)
        u = rng.normal(size=mpc.formulation.n_variables)
        out = {n: np.array(v) for n, v in mpc.formulation.predict(u=u, **values).items()}
        x = np.column_stack([state.x, state.y])
        steps = out["footsteps"]
        for i in range(N):
            x = model.step(x, out["jerk"][i], t.T)
            np.testing.assert_allclose(out["com"][i], x[0], atol=1e-12)
            np.testing.assert_allclose(out["cop"][i], model.cop(x), atol=1e-12)
            # The support of sample k + 1 + i, by hand: F_2 up to s, then a new foot every cycle.
            sample = k + 1 + i
            j = c if sample <= s else c + 1 + (sample - s - 1) // t.n_cycle
            centre = values["support_offset"][i] + values["support_weights"][i] @ steps
            expect = feet.positions[j] if j <= c else steps[j - c - 1]
            np.testing.assert_allclose(centre, expect, atol=1e-12)


@pytest.fixture(scope="module")
def pushed():
    push = Push.from_direction(1.95, 90.0, 0.2)  # the fixed-timing adaptive scheme falls
    return simulate(ADAPTIVE, push), simulate(ADAPTIVE), simulate(Params(), push)


def test_a_push_moves_the_touchdown_and_is_recovered(pushed):
    run, unperturbed, fixed_timing = pushed
    assert judge_fall(fixed_timing, simulate(Params()), sole_distances(fixed_timing)).fell
    fall = judge_fall(run, unperturbed, sole_distances(run))
    assert not fall.fell, fall.detail
    assert run.timing.delays  # a touchdown moved ...
    td = run.touchdown_times
    assert td[3] < 2.3 - 1e-9 and td[3] >= 2.0 + ADAPTIVE.gait.min_reaction_time - 1e-9
    np.testing.assert_allclose(np.diff(td[3:]), 0.8, atol=1e-9)  # ... later steps shifted
    assert sole_distances(run).max() <= 1e-9  # CoP inside the true sole


def test_swing_speed_30_holds_with_the_chosen_timing(pushed):
    run, _, _ = pushed
    assert swing_speed_excess(run) <= 1e-9


def test_swing_foot_trajectories_follow_the_actual_touchdowns(pushed):
    from walkopt.wholebody.swing import foot_trajectories

    run, _, _ = pushed
    feet = foot_trajectories(run, run.fine_times)
    for j in range(2, len(run.footsteps)):
        i = int(np.argmin(np.abs(feet.times - run.touchdown_times[j])))
        foot = 1 if j % 2 == 0 else 0
        assert feet.in_contact[i, foot]
        np.testing.assert_allclose(feet.position[i, foot, :2], run.footsteps[j], atol=1e-9)
        if j == 3:  # the shortened swing: in the air just before its (early) touchdown
            assert not feet.in_contact[i - 2, foot]


@pytest.mark.parametrize(
    "override,fragment",
    [
        ({"gait.step_timing": "early"}, "gait.step_timing = 'early'"),
        ({"gait.single_support_min": 0.8}, "gait.single_support_min/max"),
        ({"gait.single_support_max": 0.5}, "gait.single_support_min/max"),
        ({"gait.single_support_min": 0.25}, "gait.single_support_min = 0.25"),
        ({"gait.single_support_max": float("inf")}, "gait.single_support_max = inf"),
        ({"gait.min_reaction_time": -0.1}, "gait.min_reaction_time = -0.1"),
        ({"gait.min_reaction_time": float("nan")}, "gait.min_reaction_time = nan"),
        (
            {"footsteps.mode": "fixed", "gait.step_timing": "adaptive", "solver.backend": "c"},
            "gait.step_timing = 'adaptive'",
        ),
        (
            {"gait.step_timing": "adaptive", "footsteps.mode": "nonlinear"},
            "gait.step_timing = 'adaptive'",
        ),
    ],
)
def test_bad_timing_parameters_are_one_line(override, fragment):
    with pytest.raises(ConfigError) as e:
        Params().with_overrides(override)
    assert fragment in str(e.value) and "\n" not in str(e.value)


def test_timing_controller_kind_and_study_8():
    from walkopt.analysis.controller_kinds import controller_params
    from walkopt.analysis.paper_studies import md_step_timing, study_step_timing

    base = ADAPTIVE  # the baselines keep the nominal timing whatever the base says
    assert controller_params(base, "fixed").gait.step_timing == "fixed"
    assert controller_params(base, "nonlinear").gait.step_timing == "fixed"
    t = controller_params(Params(), "timing")
    assert (t.footsteps.mode, t.gait.step_timing) == ("adaptive", "adaptive")
    rows = study_step_timing(Params())
    assert len(rows) == 24 and all(
        set(r.cells) == {"fixed", "adaptive", "timing", "bound-timing"} for r in rows
    )

    def cell(dv: float) -> dict:
        return {"max_dv_mps": dv, "fall_reason_above": "com_diverged"}

    md = md_step_timing(
        [
            {
                "direction_deg": 90.0,
                "push_time_s": 1.95,
                "fixed": cell(0.1),
                "adaptive": cell(0.15),
                "timing": cell(0.3),
                "bound-timing": cell(0.32),
            }
        ],
        GaitTiming.from_params(Params().gait),
    )
    assert md[-1] == (
        "| 90 (lateral, swing side) | 1.95 | SS2 (right support) | 0.1000 | 0.1500 | 0.3000 "
        "| 1.500 | 3.000 | com_diverged | 0.3200 | 93.8 |"
    )


@pytest.mark.parametrize("t,direction", [(1.95, 90.0), (2.05, 270.0)])
def test_timing_viability_bound_is_above_the_fixed_timing_bound_and_the_controller(t, direction):
    """The timing-aware LP enumerates the nominal touchdown too, so it bounds the fixed-timing LP;
    and it bounds the step-timing controller (same reaction: the tick after an interval push)."""
    from walkopt.analysis.push_tolerance import push_tolerance
    from walkopt.analysis.viability import viability_bound

    short = ADAPTIVE.with_overrides({"gait.steps": 4})
    timing = viability_bound(short, direction, t, step_timing=True)
    fixed_timing = viability_bound(short, direction, t)
    assert timing.status == "Optimal" and timing.touchdown_s is not None
    assert timing.max_dv_mps >= fixed_timing.max_dv_mps - 1e-9
    tol = push_tolerance(short, direction, t, bar=False)
    assert tol.max_dv_mps <= timing.max_dv_mps + 1e-9
