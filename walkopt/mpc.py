"""The walking MPC: formulation -> tick parameters -> QP -> solve -> :class:`Plan`.

:class:`WalkingMPC` is the paper's linear MPC (footsteps adaptive or fixed); the nonlinear MPC with
free orientations (:class:`walkopt.nmpc.NonlinearMPC`) shares everything but the solve.
:func:`make_mpc` picks one from ``footsteps.mode``.
"""

from __future__ import annotations

import dataclasses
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


class MPCBase:
    """What the linear and the nonlinear MPC share: the formulation, the gait, the schedule, the
    plan from a solution, and the fallback when a solver fails."""

    def __init__(
        self,
        params: Params,
        extra_constraints: Sequence[ConstraintSet],
        formulation: Formulation,
    ) -> None:
        self.params = params
        self.extra_constraints = tuple(extra_constraints)
        self.formulation = formulation
        self.timing = GaitTiming.from_params(params.gait)
        self.reference: ReferenceSteps = plan_reference_steps(
            params.gait, params.footsteps, params.robot
        )
        f = formulation
        self.schedule = Schedule(
            self.timing, self.reference, f.sole, params.robot.safety_margin, f.N, f.m
        )
        self._last: tuple[int, int, np.ndarray] | None = None  # (k, c, w) of the last solution

    @property
    def footsteps_free(self) -> bool:
        return bool(self.formulation.footsteps_free)

    def reset(self) -> None:
        """Forget the previous ticks (warm start, fallback): call before a new run."""
        self._last = None

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        p = self.reference.positions[:2]
        com = CoMState.at_rest(*p.mean(axis=0))
        feet = FeetState(p.copy(), self.reference.theta[:2].copy(), p[0].copy())
        return com, feet

    def shifted_solution(self, k: int, c: int) -> np.ndarray | None:
        """The last solution moved to sample k with c feet landed: jerks shifted by the samples
        elapsed, footsteps (and orientations) by the steps landed, last entries repeated."""
        if self._last is None or not 0 < k - self._last[0] < self.formulation.N:
            return None
        k0, c0, w = self._last
        out, start = [], 0
        for n, kind in self.formulation.blocks:
            b = w[start : start + n]
            shift = k - k0 if kind == "jerk" else c - c0
            out.append(np.concatenate([b[shift:], np.repeat(b[-1:], shift)]) if shift else b)
            start += n
        return np.concatenate(out)

    def reference_solution(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """Zero jerk, reference footsteps and orientations, in the decision layout."""
        ref, out = values["footstep_ref"], []
        axis = 0
        for n, kind in self.formulation.blocks:
            if kind == "jerk":
                out.append(np.zeros(n))
            elif kind == "footstep":
                out.append(ref[:, axis])
                axis += 1
            else:
                out.append(np.asarray(values["footstep_theta"], dtype=float).ravel())
        return np.concatenate(out)

    def fallback(self, k: int, c: int, values: dict) -> tuple[np.ndarray, str]:
        """A defined command when the solver fails: the last solution shifted to this tick, or,
        with none, zero jerk and the reference footsteps."""
        w = self.shifted_solution(k, c)
        if w is None:
            return self.reference_solution(values), "zero jerk, reference footsteps"
        return w, f"plan of sample {self._last[0]} shifted by {k - self._last[0]} samples"

    def make_plan(
        self,
        k: int,
        c: int,
        values: dict,
        w: np.ndarray | None,
        success: bool,
        status: str,
        start: float,
    ) -> Plan:
        """The Plan of solution ``w`` (or of the fallback when the solver failed)."""
        if success:
            self._last = (k, c, w)
        else:
            w, how = self.fallback(k, c, values)
            status = f"{status}; fallback: {how}"
        out = {n: np.array(v) for n, v in self.formulation.predict(u=w, **values).items()}
        return Plan(
            sample=k,
            jerk=out["jerk"],
            com=out["com"],
            com_velocity=out["com_velocity"],
            com_acceleration=out["com_acceleration"],
            cop=out["cop"],
            footsteps=out["footsteps"],
            footstep_theta=out["theta"].ravel(),
            first_footstep=c + 1,
            success=success,
            status=status,
            solve_time_s=time.perf_counter() - start,
            decision=np.asarray(w, dtype=float),
        )


class WalkingMPC(MPCBase):
    """Linear MPC of the paper: adaptive footsteps (default) or fixed (Wieber 2006).

    Args:
        params: all parameters (``Params()`` reproduces the paper).
        extra_constraints: user constraint sets, added to the default ones.
        solver: QP backend name overriding ``params.solver.name``.
    """

    def __init__(
        self,
        params: Params | None = None,
        extra_constraints: Sequence[ConstraintSet] = (),
        solver: str | None = None,
    ) -> None:
        params = params or Params()
        free = None if params.footsteps.mode != "nonlinear" else True
        formulation = Formulation(params, tuple(extra_constraints), free, False)
        super().__init__(params, extra_constraints, formulation)
        qp = formulation.qp
        self.solver = QPSolver(
            solver or params.solver.name, qp.sparsity_out("H"), qp.sparsity_out("A")
        )
        self.last_qp: dict[str, ca.DM] | None = None
        # The relaxing variant (footsteps.relaxed_weight > 0): the same formulation with a
        # smaller γ, used for a few steps after a push; each keeps a constant Hessian.
        f = params.footsteps
        self._relaxed: tuple[Formulation, QPSolver] | None = None
        if f.relaxed_weight > 0 and self.footsteps_free:
            weights = dataclasses.replace(params.weights, footstep=f.relaxed_weight)
            relaxed = Formulation(
                dataclasses.replace(params, weights=weights), tuple(extra_constraints), True, False
            )
            self._relaxed = (relaxed, QPSolver(self.solver.name, relaxed.qp.sparsity_out("H"),
                                               relaxed.qp.sparsity_out("A")))  # fmt: skip
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._relax_until = -1  # relaxed while fewer footsteps than this have landed
        self._predicted: tuple[int, np.ndarray] | None = None  # (k, CoM velocity (2,))
        self._relaxed_now = False

    @property
    def relaxed_now(self) -> bool:
        """Whether the last tick used the relaxed footstep weight."""
        return self._relaxed_now

    def generate_c(self, out: str) -> str:
        """Write the standalone C MPC of this controller (its user constraint sets included) to
        the folder ``out`` (see :func:`walkopt.codegen.generate`); returns the folder."""
        from pathlib import Path

        from walkopt.codegen import generate

        return str(generate(Path(out), self.params, self.extra_constraints))

    def qp_data(self, k: int, state: CoMState, feet: FeetState) -> dict[str, ca.DM]:
        """H, g, A, lba, uba of the tick at sample ``k``."""
        return self.formulation.qp(**self.schedule.parameters(k, state, feet))

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        """Assemble and solve the tick at sample ``k``.

        A solver failure never raises: the plan has ``success = False``, a defined command (see
        :meth:`fallback`) and a status naming the solver's status and the fallback used.
        """
        start = time.perf_counter()
        c = len(feet.positions) - 1
        values = self.schedule.parameters(k, state, feet)
        formulation, solver = self.formulation, self.solver
        if self._relaxed is not None:
            velocity = np.array([state.x[1], state.y[1]])
            if self._predicted is not None and self._predicted[0] == k:
                error = np.max(np.abs(velocity - self._predicted[1]))
                if error > self.params.footsteps.push_detection:
                    self._relax_until = c + 1 + self.params.footsteps.relax_steps
            if c + 1 < self._relax_until:
                formulation, solver = self._relaxed
        self._relaxed_now = formulation is not self.formulation
        qp = formulation.qp(**values)
        self.last_qp = qp  # kept for benchmarks and QP export; no copy made
        r = solver.solve(qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
        plan = self.make_plan(k, c, values, r.x, r.success, r.status, start)
        self._predicted = (k + 1, plan.com_velocity[0].copy())
        return plan


def make_mpc(
    params: Params,
    extra_constraints: Sequence[ConstraintSet] = (),
    solver: str | None = None,
) -> MPCBase:
    """The MPC of ``params.footsteps.mode``: linear (adaptive, fixed) or nonlinear."""
    if params.footsteps.mode == "nonlinear":
        from walkopt.nmpc import NonlinearMPC

        return NonlinearMPC(params, extra_constraints, solver)
    if params.solver.backend == "c":
        from walkopt.cmpc import CMPC

        return CMPC(params, extra_constraints)
    return WalkingMPC(params, extra_constraints, solver)
