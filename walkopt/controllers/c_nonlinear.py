"""The generated nonlinear C MPC (θ free) driven from Python through ctypes
(``footsteps.mode = "nonlinear"`` with ``solver.backend = "c"``).

The directory of :func:`walkopt.codegen.nonlinear.generate_nonlinear` is built
(:func:`walkopt.codegen.nonlinear.build_nonlinear`) as a shared library, cached by the
configuration's hash, and each tick calls ``walkopt_nmpc_step`` in the mode of
``nonlinear.c_mode`` (``converged`` SQP or ``rti``, real-time iteration). The plan's predicted
trajectories are computed from the C solution with the Python formulation's ``predict`` Function.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Sequence

import numpy as np

from walkopt.codegen.nonlinear import build_nonlinear
from walkopt.config import Params
from walkopt.controllers.base import MPCBase
from walkopt.controllers.c import FALLBACKS, reference_rows, tick_input
from walkopt.controllers.plan import Plan
from walkopt.exceptions import ConfigError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.solvers.status import status_text

# walkopt_nmpc_settings.mode (WALKOPT_NMPC_* in walkopt_nmpc.h)
MODES = {"rti": 0, "converged": 1}
BAD_INPUT = 3  # WALKOPT_BAD_INPUT


class Settings(ctypes.Structure):
    """walkopt_nmpc_settings of walkopt_nmpc.h."""

    _fields_ = [("mode", ctypes.c_int), ("max_iter", ctypes.c_int), ("tol", ctypes.c_double)]


class CNonlinearMPC(MPCBase):
    """The nonlinear MPC (footstep positions and orientations free) solved by the generated C.

    Args:
        params: all parameters; ``footsteps.mode`` is taken as ``nonlinear``; the C runs
            ``nonlinear.c_mode`` with ``nonlinear.max_iter`` QPs and ``nonlinear.tolerance``.
        extra_constraints: user constraint sets (may be nonlinear): compiled into the C.
    """

    def __init__(self, params: Params, extra_constraints: Sequence[ConstraintSet] = ()) -> None:
        if params.footsteps.mode != "nonlinear":
            raise ConfigError(
                "footsteps.mode", params.footsteps.mode, "nonlinear (the nonlinear C MPC)"
            )
        formulation = Formulation(
            params, tuple(extra_constraints), footsteps_free=True, orientations_free=True
        )
        super().__init__(params, extra_constraints, formulation)
        self.lib = ctypes.CDLL(str(build_nonlinear(params, extra_constraints)))
        nw, m = formulation.n_variables, formulation.m

        class Output(ctypes.Structure):
            _fields_ = [
                ("jerk", ctypes.c_double * 2),
                ("footsteps", ctypes.c_double * (2 * m)),
                ("theta", ctypes.c_double * m),
                ("w", ctypes.c_double * nw),
                ("iterations", ctypes.c_int),
                ("qp_iterations", ctypes.c_int),
                ("fallback", ctypes.c_int),
            ]

        self._Output = Output
        nl = params.nonlinear
        self.mode = nl.c_mode
        self._settings = Settings(MODES[nl.c_mode], nl.max_iter, nl.tolerance)
        self.lib.walkopt_nmpc_workspace_size.restype = ctypes.c_ulong
        self._ws = ctypes.create_string_buffer(self.lib.walkopt_nmpc_workspace_size())
        self._reference = reference_rows(self.reference)
        self.reset()
        self.last_iterations = 0

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "_ws") and self.lib.walkopt_nmpc_init(
            self._ws, ctypes.byref(self._settings)
        ):
            raise ConfigError("C workspace", "init", "walkopt_nmpc_init returning 0")

    def step(self, k: int, state: CoMState, feet: FeetState) -> tuple[int, np.ndarray, int]:
        """Call ``walkopt_nmpc_step``: (status, solution w (n_variables,), fallback kind)."""
        inp, out = tick_input(k, state, feet, self._reference), self._Output()
        status = self.lib.walkopt_nmpc_step(self._ws, ctypes.byref(inp), ctypes.byref(out))
        self.last_iterations = out.iterations
        return status, np.array(out.w), out.fallback

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        """One tick in C; the plan of its solution (or of the C's own fallback)."""
        start = time.perf_counter()
        status, w, fallback = self.step(k, state, feet)
        values = self.schedule.parameters(k, state, feet)
        text = status_text(status)
        if status == BAD_INPUT:  # the C wrote nothing: the Python fallback applies
            return self.make_plan(k, len(feet.positions) - 1, values, None, False, text, start)
        text += FALLBACKS.get(fallback, f"; fallback: C kind {fallback}")
        # The C applied its own fallback (the one a robot running the C gets): no second one here.
        return self.make_plan(
            k, len(feet.positions) - 1, values, w, status == 0, text, start, fallback_applied=True
        )
