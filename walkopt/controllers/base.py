"""What every walking MPC shares: the formulation, the gait schedule, the plan from a solution,
and the fallback when a solver fails. The linear (:mod:`walkopt.controllers.linear`), nonlinear
(:mod:`walkopt.controllers.nonlinear`) and generated-C (:mod:`walkopt.controllers.c`) controllers
differ only in how they solve a tick."""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from walkopt.config import Params
from walkopt.controllers.plan import Plan
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.feasibility import check_walkable
from walkopt.gait.planner import ReferenceSteps
from walkopt.gait.schedule import FeetState, Schedule
from walkopt.gait.timing import GaitTiming
from walkopt.model.dynamics import CoMState


class MPCBase:
    """What the linear and the nonlinear MPC share: the formulation, the gait, the schedule, the
    plan from a solution, and the fallback when a solver fails."""

    def __init__(
        self,
        params: Params,
        extra_constraints: Sequence[ConstraintSet],
        formulation: Formulation,
    ) -> None:
        self.params = check_walkable(params)
        self.extra_constraints = tuple(extra_constraints)
        self.formulation = formulation
        self.schedule = Schedule.from_params(params, formulation.sole, formulation.N, formulation.m)
        self._last: tuple[int, int, np.ndarray] | None = None  # (k, c, w) of the last solution

    @property
    def timing(self) -> GaitTiming:
        """The gait timing of the current run (the schedule's: a tick may move a touchdown)."""
        return self.schedule.timing

    @property
    def reference(self) -> ReferenceSteps:
        """The planned reference footsteps."""
        return self.schedule.reference

    @property
    def footsteps_free(self) -> bool:
        return bool(self.formulation.footsteps_free)

    def reset(self) -> None:
        """Forget the previous ticks (warm start, fallback): call before a new run."""
        self._last = None

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        return self.schedule.initial_state()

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
        *,
        fallback_applied: bool = False,
    ) -> Plan:
        """The Plan of solution ``w`` (or of the fallback when the solver failed, unless the solver
        applied its own: ``fallback_applied``, then ``w`` is that command)."""
        if success:
            self._last = (k, c, w)
        elif not fallback_applied:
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
