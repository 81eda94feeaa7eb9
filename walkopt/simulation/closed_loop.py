"""Closed loop: solve every T, apply the first jerk, integrate the LIPM exactly, move the feet.

Between ticks the CoM follows the exact solution of (1) under constant jerk, recorded on a fine grid
(``simulation.fine_step``, 5 ms by default) on which the true CoP (4) is later checked. A push acts
once, at the first fine-grid instant at or after its time (:func:`walkopt.simulation.push.push_instant`),
inside an interval if need be; at a sample instant it is felt before that sample's MPC decision
(docs/guarantees.md, "The push convention"). The state recorded at that instant is the pushed one.
The swing foot moves in a straight line
toward the latest planned footstep so that it arrives at touchdown, which respects (30) whenever the
plan does; it lands exactly on the last plan's footstep. The gait timing is the controller's
(``mpc.timing``), read at every tick: with ``gait.step_timing = adaptive`` a tick may move the next
touchdown, and the swing, the supports and the end of the walk follow it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from walkopt.config import Params
from walkopt.controllers import MPCBase, make_mpc
from walkopt.exceptions import ConfigError
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.schedule import FeetState
from walkopt.gait.timing import GaitTiming
from walkopt.model.dynamics import LIPM, CoMState
from walkopt.simulation.push import Push, check_push_time, push_offset


@dataclass
class SimulationResult:
    """Everything a run produced (arrays: column 0 = x, 1 = y).

    Attributes:
        params: the parameters of the run.
        push: the push applied, or None.
        tick_times: (K,) times of the ticks solved [s].
        states: (K + 1, 3, 2) CoM state at the ticks and after the last one.
        jerks: (K, 2) jerks applied [m/s³].
        solve_times: (K,) assembly + solve wall time per tick [s].
        statuses: (K,) solver status per tick.
        planned_next: (K, 2) the next footstep as planned at each tick [m].
        footsteps: (n, 2) footsteps that landed F_0 … [m]; theta (n,), touchdown_times (n,) [s].
        fine_times: (F,) fine grid [s]; fine_com (F, 3, 2); fine_cop (F, 2); fine_swing (F, 2),
            the foot that lands next, and fine_swing_step (F,), the footstep it goes to.
        failure: (time [s], status) of the first solver failure, or None.
        diverged: time [s] at which the CoM went farther than ``fall_distance`` from the feet.
        reference: the planned reference footsteps (positions (n_ref, 2), theta (n_ref,)).
        timing: the gait timing the run followed (the nominal one unless a tick moved a
            touchdown, ``gait.step_timing = adaptive``).
    """

    params: Params
    push: Push | None
    tick_times: np.ndarray
    states: np.ndarray
    jerks: np.ndarray
    solve_times: np.ndarray
    statuses: list[str]
    planned_next: np.ndarray
    footsteps: np.ndarray
    theta: np.ndarray
    touchdown_times: np.ndarray
    fine_times: np.ndarray
    fine_com: np.ndarray
    fine_cop: np.ndarray
    fine_swing: np.ndarray
    fine_swing_step: np.ndarray
    reference_positions: np.ndarray
    reference_theta: np.ndarray
    failure: tuple[float, str] | None = None
    diverged: float | None = None
    summary: dict = field(default_factory=dict)
    timing: GaitTiming | None = None

    def __post_init__(self) -> None:
        if self.timing is None:
            self.timing = GaitTiming.from_params(self.params.gait)

    @property
    def ticks(self) -> int:
        return len(self.tick_times)


def simulate(
    params: Params,
    push: Push | None = None,
    extra_constraints: Sequence[ConstraintSet] = (),
    mpc: MPCBase | None = None,
    solver: str | None = None,
    qp_log: list | None = None,
    plan_log: list | None = None,
) -> SimulationResult:
    """Run the whole walk of ``params`` in closed loop, with an optional push.

    Stops early at the first solver failure or when the CoM is farther than
    ``simulation.fall_distance`` from every support foot; both are recorded, not raised.
    ``qp_log``, if given, receives each tick's QP data (H, g, A, lba, uba); ``plan_log`` each
    tick's :class:`~walkopt.controllers.plan.Plan`.

    Raises:
        ConfigError: ``push`` is not a :class:`Push`, or its time is outside
            :func:`~walkopt.simulation.push.push_window` (checked before any computation).
    """
    if push is not None and not isinstance(push, Push):
        raise ConfigError("push", push, "a walkopt Push or None")
    k_push, i_push = check_push_time(params, push.time) if push is not None else (-1, -1)
    mpc = mpc or make_mpc(params, extra_constraints, solver)
    mpc.reset()
    timing, model = mpc.timing, LIPM(params.robot.com_height, params.robot.gravity)
    T = timing.T
    n_sub = round(T / params.simulation.fine_step)
    com, feet = mpc.initial_state()
    positions, thetas = list(feet.positions), list(feet.theta)
    touchdowns = [0.0, 0.0]
    swing = feet.swing_position.copy()
    x = com.as_matrix()
    states, jerks, solve_times, statuses, planned = [x.copy()], [], [], [], []
    fine_t, fine_x, fine_swing, fine_step = [], [], [], []
    failure, diverged = None, None
    fall_distance = params.simulation.fall_distance

    k = -1
    while k + 1 < timing.end_sample:
        k += 1
        if k == k_push and i_push == 0:  # at a sample instant: felt before this decision
            x = x.copy()
            x[1] += push.dv
            states[-1] = x.copy()
        feet = FeetState(np.array(positions), np.array(thetas), swing.copy())
        plan = mpc.solve(k, CoMState(x[:, 0], x[:, 1]), feet)
        timing = mpc.timing  # this tick may have moved the next touchdown
        if qp_log is not None:
            qp_log.append(mpc.last_qp)
        if plan_log is not None:
            plan_log.append(plan)
        solve_times.append(plan.solve_time_s)
        statuses.append(plan.status)
        if not plan.success:
            failure = (k * T, plan.status)
            solve_times.pop()
            statuses.pop()
            break
        jerk, target, target_theta = plan.jerk[0], plan.next_footstep, plan.footstep_theta[0]
        jerks.append(jerk)
        planned.append(target.copy())
        c = len(positions) - 1
        if c + 1 < timing.n_footsteps:
            touchdown, liftoff = timing.touchdown(c + 1), timing.liftoff(c + 1)
        else:  # stopped: no foot leaves the ground again
            touchdown = liftoff = timing.end_sample + 1

        # Fine grid over [kT, (k+1)T], a push inside the interval applied at its fine instant.
        taus = np.arange(n_sub + (1 if k == timing.end_sample - 1 else 0)) * (T / n_sub)
        pushed_now = k == k_push and i_push > 0
        tau_push = push_offset(push.time, k, i_push, T, n_sub) if pushed_now else -1.0
        for n, tau in enumerate(taus):
            if pushed_now and n >= i_push:
                mid = model.step(x, jerk, tau_push)
                mid[1] += push.dv
                fine_x.append(model.step(mid, jerk, tau - tau_push))
            else:
                fine_x.append(model.step(x, jerk, tau))
            fine_t.append(k * T + tau)
            fraction = 0.0 if k < liftoff else min(1.0, tau / ((touchdown - k) * T))
            fine_swing.append(swing + (target - swing) * fraction)
            fine_step.append(c + 1)
        if pushed_now:
            x = model.step(x, jerk, tau_push)
            x[1] += push.dv
            x = model.step(x, jerk, T - tau_push)
        else:
            x = model.step(x, jerk, T)
        states.append(x.copy())
        if k >= liftoff:  # in the air: a 1/(samples left) share of the way to the target
            swing = swing + (target - swing) / (touchdown - k)
        if touchdown == k + 1:
            positions.append(target.copy())
            thetas.append(float(target_theta))
            touchdowns.append((k + 1) * T)
            swing = positions[c].copy()  # the foot on F_c lifts next
        support = timing.support(k + 1).footsteps
        dist = min(np.linalg.norm(x[0] - positions[j]) for j in support if j < len(positions))
        if dist > fall_distance:
            diverged = (k + 1) * T
            break

    return SimulationResult(
        params=params,
        push=push,
        tick_times=np.arange(len(jerks)) * T,
        states=np.array(states),
        jerks=np.array(jerks).reshape(-1, 2),
        solve_times=np.array(solve_times),
        statuses=statuses,
        planned_next=np.array(planned).reshape(-1, 2),
        footsteps=np.array(positions),
        theta=np.array(thetas),
        touchdown_times=np.array(touchdowns),
        fine_times=np.array(fine_t),
        fine_com=np.array(fine_x),
        fine_cop=np.array([model.cop(s) for s in fine_x]),
        fine_swing=np.array(fine_swing),
        fine_swing_step=np.array(fine_step),
        reference_positions=mpc.reference.positions[: mpc.reference.n_walk],
        reference_theta=mpc.reference.theta[: mpc.reference.n_walk],
        failure=failure,
        diverged=diverged,
        timing=timing,
    )
