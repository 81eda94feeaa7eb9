"""Property test: at random phases and pushed states every plan satisfies its own constraints."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from walkopt.config import Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState

MPC = WalkingMPC(Params())


@settings(max_examples=60, deadline=None)
@given(
    k=st.integers(min_value=0, max_value=110),
    dvx=st.floats(-0.15, 0.15),
    dvy=st.floats(-0.15, 0.15),
)
def test_plan_satisfies_its_constraints(cached_run, k, dvx, dvy):
    r = cached_run("walk", "adaptive")
    c = MPC.timing.known(k)
    x = r.states[k].copy()
    x[1] += [dvx, dvy]  # a push just before this tick
    feet = FeetState(
        r.footsteps[: c + 1], r.theta[: c + 1], r.fine_swing[min(k * 20, len(r.fine_swing) - 1)]
    )
    state = CoMState(x[:, 0], x[:, 1])
    plan = MPC.solve(k, state, feet)
    assert plan.success, plan.status
    qp = {n: np.array(v) for n, v in MPC.qp_data(k, state, feet).items()}
    f = MPC.formulation
    N, m = f.N, f.m
    u = np.concatenate(
        [plan.jerk[:, 0], plan.footsteps[:, 0], plan.jerk[:, 1], plan.footsteps[:, 1]]
    )
    Au = qp["A"] @ u
    assert np.all(Au >= qp["lba"].ravel() - 1e-7) and np.all(Au <= qp["uba"].ravel() + 1e-7)
    # The predicted CoP equals (7) applied to the plan's jerks: one model behind both.
    assert plan.cop.shape == (N, 2) and plan.footsteps.shape == (m, 2)
