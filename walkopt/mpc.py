"""The walking MPC: formulation -> tick parameters -> QP -> solve -> :class:`Plan`."""

from __future__ import annotations

import time
from collections.abc import Sequence

import casadi as ca
import numpy as np

from walkopt.config import Params
from walkopt.constraints import ConstraintSet
from walkopt.formulation import Formulation
from walkopt.gait.planner import ReferenceSteps, plan_reference_steps
from walkopt.gait.schedule import FeetState, Schedule
from walkopt.gait.timing import GaitTiming
from walkopt.model.dynamics import CoMState
from walkopt.plan import Plan
from walkopt.solvers import QPSolver


class WalkingMPC:
    """Linear MPC of the paper: adaptive footsteps (default) or fixed (Wieber 2006).

    Args:
        params: all parameters (``Params()`` reproduces the paper).
        extra_constraints: user constraint sets, added to the default ones.
        solver: backend name overriding ``params.solver.name``.
    """

    def __init__(
        self,
        params: Params | None = None,
        extra_constraints: Sequence[ConstraintSet] = (),
        solver: str | None = None,
    ) -> None:
        self.params = params or Params()
        self.formulation = Formulation(self.params, tuple(extra_constraints))
        self.timing = GaitTiming.from_params(self.params.gait)
        self.reference: ReferenceSteps = plan_reference_steps(
            self.params.gait, self.params.footsteps, self.params.robot
        )
        f = self.formulation
        self.schedule = Schedule(
            self.timing, self.reference, f.sole, self.params.robot.safety_margin, f.N, f.m
        )
        self.solver = QPSolver(
            solver or self.params.solver.name, f.qp.sparsity_out("H"), f.qp.sparsity_out("A")
        )
        self.last_qp: dict[str, ca.DM] | None = None

    @property
    def footsteps_free(self) -> bool:
        return bool(self.formulation.footsteps_free)

    def qp_data(self, k: int, state: CoMState, feet: FeetState) -> dict[str, ca.DM]:
        """H, g, A, lba, uba of the tick at sample ``k``."""
        return self.formulation.qp(**self.schedule.parameters(k, state, feet))

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        """Assemble and solve the tick at sample ``k``; a solver failure is ``Plan.success = False``."""
        start = time.perf_counter()
        values = self.schedule.parameters(k, state, feet)
        qp = self.formulation.qp(**values)
        self.last_qp = qp  # kept for benchmarks and QP export; no copy made
        result = self.solver.solve(qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
        x = np.nan_to_num(result.x) if not result.success else result.x
        out = self.formulation.predict(u=x, **values)
        arrays = {k_: np.array(v) for k_, v in out.items()}
        return Plan(
            sample=k,
            jerk=arrays["jerk"],
            com=arrays["com"],
            com_velocity=arrays["com_velocity"],
            com_acceleration=arrays["com_acceleration"],
            cop=arrays["cop"],
            footsteps=arrays["footsteps"],
            first_footstep=len(feet.positions),
            success=result.success,
            status=result.status,
            solve_time_s=time.perf_counter() - start,
        )

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        p = self.reference.positions[:2]
        com = CoMState.at_rest(*p.mean(axis=0))
        feet = FeetState(p.copy(), self.reference.theta[:2].copy(), p[0].copy())
        return com, feet
