"""The paper's linear MPC: formulation -> tick parameters -> QP -> solve -> :class:`Plan`.

:class:`WalkingMPC` has footsteps adaptive (the paper) or fixed (Wieber 2006), and optionally the
relaxing variant that lowers the footstep weight for a few steps after a detected push.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from walkopt.codegen.generator import generate
from walkopt.config import Params
from walkopt.controllers.base import MPCBase
from walkopt.controllers.plan import Plan
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.solvers import QPSolver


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
        formulation = Formulation(
            params, tuple(extra_constraints), footsteps_free=free, orientations_free=False
        )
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
                dataclasses.replace(params, weights=weights),
                tuple(extra_constraints),
                footsteps_free=True,
                orientations_free=False,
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
        the folder ``out`` (see :func:`walkopt.codegen.generator.generate`); returns the folder."""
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
