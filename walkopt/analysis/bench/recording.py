"""The benchmarks' input: every closed-loop tick of the paper's three scenarios (adaptive
footsteps, pushes included), recorded once and shared by every program timed on it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkopt.config import Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.scenarios import PAPER_SCENARIOS, get_scenario, scenario_push


@dataclass(frozen=True)
class Recording:
    """Every tick of the paper's three scenarios in closed loop (adaptive footsteps, CasADi path).

    Attributes:
        mpc: the MPC that ran them.
        reference: (n, 3) reference footsteps (x, y, yaw), padding included.
        ticks: per tick, the C MPC's inputs (sample, CoM x (3,), CoM y (3,), swing (2,),
            landed footsteps (c + 1, 3)).
        solutions: per tick, the decision vector u (n_variables,).
        qps: per tick, the QP data (H, g, A, lba, uba).
        tick_times: per tick, the full Python tick time [s].
    """

    mpc: WalkingMPC
    reference: np.ndarray
    ticks: list[tuple]
    solutions: list[np.ndarray]
    qps: list[dict]
    tick_times: list[float]


def record_ticks(params: Params) -> Recording:
    """Run the paper's three scenarios once and keep every tick (the benchmarks' QP sequence)."""
    mpc = WalkingMPC(params)
    ticks, solutions, qps, times = [], [], [], []
    n_sub = round(params.gait.sampling_period / params.simulation.fine_step)
    for name in PAPER_SCENARIOS:
        plans: list = []
        push = scenario_push(get_scenario(name), params)
        r = simulate(params, push, mpc=mpc, qp_log=qps, plan_log=plans)
        times += r.solve_times.tolist()
        for k in range(r.ticks):
            c = r.timing.known(k)  # the run's timing (a tick may have moved a touchdown)
            landed = np.column_stack([r.footsteps[: c + 1], r.theta[: c + 1]])
            swing = r.fine_swing[min(k * n_sub, len(r.fine_swing) - 1)]
            ticks.append((k, r.states[k][:, 0], r.states[k][:, 1], swing, landed))
            solutions.append(plans[k].decision)
    reference = np.column_stack([mpc.reference.positions, mpc.reference.theta])
    return Recording(mpc, reference, ticks, solutions, qps, times)
