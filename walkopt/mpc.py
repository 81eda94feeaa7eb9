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
        self._last: tuple[int, int, np.ndarray] | None = None  # (k, c, u) of the last solution

    @property
    def footsteps_free(self) -> bool:
        return bool(self.formulation.footsteps_free)

    def qp_data(self, k: int, state: CoMState, feet: FeetState) -> dict[str, ca.DM]:
        """H, g, A, lba, uba of the tick at sample ``k``."""
        return self.formulation.qp(**self.schedule.parameters(k, state, feet))

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        """Assemble and solve the tick at sample ``k``.

        A solver failure never raises: the plan has ``success = False``, a defined command (see
        :meth:`_fallback`) and a status naming the solver's status and the fallback used.
        """
        start = time.perf_counter()
        values = self.schedule.parameters(k, state, feet)
        qp = self.formulation.qp(**values)
        self.last_qp = qp  # kept for benchmarks and QP export; no copy made
        result = self.solver.solve(qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
        c = len(feet.positions) - 1
        status = result.status
        if result.success:
            x = result.x
            self._last = (k, c, x)
        else:
            x, how = self._fallback(k, c, values)
            status = f"{result.status}; fallback: {how}"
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
            status=status,
            solve_time_s=time.perf_counter() - start,
        )

    def _fallback(self, k: int, c: int, values: dict) -> tuple[np.ndarray, str]:
        """A defined command when the solver fails: the last solution shifted to this tick (the
        jerks by the samples elapsed, the footsteps by the steps landed), or, with none, zero jerk
        and the reference footsteps."""
        N, m = self.formulation.N, self.formulation.m
        free = self.footsteps_free
        blocks = [(N, "jerk"), (m, "footstep")] * 2 if free else [(N, "jerk")] * 2
        if self._last is None or not 0 < k - self._last[0] < N:
            parts = [
                np.zeros(N),
                values["footstep_ref"][:, 0],
                np.zeros(N),
                values["footstep_ref"][:, 1],
            ]
            return np.concatenate(
                parts if free else [parts[0], parts[2]]
            ), "zero jerk, reference footsteps"
        k0, c0, u = self._last
        shift_k, shift_c = k - k0, c - c0
        out, start = [], 0
        for n, kind in blocks:
            b = u[start : start + n]
            shift = shift_k if kind == "jerk" else shift_c
            out.append(np.concatenate([b[shift:], np.repeat(b[-1:], shift)]) if shift else b)
            start += n
        return np.concatenate(out), f"plan of sample {k0} shifted by {shift_k} samples"

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        p = self.reference.positions[:2]
        com = CoMState.at_rest(*p.mean(axis=0))
        feet = FeetState(p.copy(), self.reference.theta[:2].copy(), p[0].copy())
        return com, feet
