"""The generated C MPC driven from Python through ctypes (``solver.backend = "c"``).

The directory of :func:`walkopt.codegen.generator.generate` is built (:func:`walkopt.codegen.build.build`) as a shared library (``make lib``, cached
by the configuration's hash) and each tick calls ``walkopt_lmpc_step``. The plan's predicted
trajectories are computed from the C solution with the Python formulation's ``predict`` Function.
"""

from __future__ import annotations

import ctypes
import dataclasses
import time
from collections.abc import Sequence

import numpy as np

from walkopt.codegen.build import build
from walkopt.config import Params
from walkopt.controllers.base import MPCBase
from walkopt.controllers.plan import Plan
from walkopt.exceptions import ConfigError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.planner import ReferenceSteps
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.solvers.status import status_text

# out->fallback of walkopt_lmpc_step (WALKOPT_FALLBACK_* in walkopt_lmpc.h)
FALLBACKS = {
    0: "",
    1: "; fallback (C): the last solved plan shifted",
    2: "; fallback (C): zero jerk, reference footsteps",
}


class TickInput(ctypes.Structure):
    """walkopt_lmpc_input of walkopt_lmpc.h (the linear and the nonlinear C MPC's input)."""

    _fields_ = [
        ("sample", ctypes.c_int),
        ("com_x", ctypes.c_double * 3),
        ("com_y", ctypes.c_double * 3),
        ("footsteps", ctypes.POINTER(ctypes.c_double)),
        ("n_landed", ctypes.c_int),
        ("swing", ctypes.c_double * 2),
        ("reference", ctypes.POINTER(ctypes.c_double)),
        ("n_reference", ctypes.c_int),
    ]


def reference_rows(reference: ReferenceSteps) -> np.ndarray:
    """(n_reference, 3) x, y [m] and yaw [rad] of the reference footsteps, padding included: the
    C MPC's ``reference`` input."""
    return np.ascontiguousarray(np.column_stack([reference.positions, reference.theta]))


def tick_input(k: int, state: CoMState, feet: FeetState, reference: np.ndarray) -> TickInput:
    """The C MPC's input at sample ``k`` (``reference`` from :func:`reference_rows`); the struct
    keeps the arrays it points into alive."""
    landed = np.ascontiguousarray(np.column_stack([feet.positions, feet.theta]), dtype=float)
    dp = ctypes.POINTER(ctypes.c_double)
    inp = TickInput(
        k,
        (ctypes.c_double * 3)(*state.x),
        (ctypes.c_double * 3)(*state.y),
        landed.ctypes.data_as(dp),
        len(landed),
        (ctypes.c_double * 2)(*feet.swing_position),
        reference.ctypes.data_as(dp),
        len(reference),
    )
    inp._arrays = (landed, reference)
    return inp


class CMPC(MPCBase):
    """The linear MPC (adaptive or fixed footsteps) solved by the generated C code."""

    def __init__(self, params: Params, extra_constraints: Sequence[ConstraintSet] = ()) -> None:
        formulation = Formulation(
            params,
            tuple(extra_constraints),
            footsteps_free=params.footsteps.mode == "adaptive",
            orientations_free=False,
        )
        super().__init__(params, extra_constraints, formulation)
        self.lib = ctypes.CDLL(str(build(params, extra_constraints)))
        f = formulation
        nv, m = f.n_variables, f.m

        class Output(ctypes.Structure):
            _fields_ = [
                ("jerk", ctypes.c_double * 2),
                ("footsteps", ctypes.c_double * (2 * m)),
                ("u", ctypes.c_double * nv),
                ("iterations", ctypes.c_int),
                ("fallback", ctypes.c_int),
                ("liftoff", ctypes.c_int),
                ("touchdown", ctypes.c_int),
            ]

        self._Input, self._Output = TickInput, Output
        self.lib.walkopt_lmpc_workspace_size.restype = ctypes.c_ulong
        self._ws = ctypes.create_string_buffer(self.lib.walkopt_lmpc_workspace_size())
        self._reference = reference_rows(self.reference)
        self._nominal_schedule = self.schedule
        self.reset()
        self.last_iterations = 0

    def reset(self) -> None:
        super().reset()
        self.schedule = self._nominal_schedule
        if hasattr(self, "_ws") and self.lib.walkopt_lmpc_init(self._ws) != 0:
            raise ConfigError("C workspace", "init", "walkopt_lmpc_init returning 0")

    def step(self, k: int, state: CoMState, feet: FeetState) -> tuple[int, np.ndarray, int]:
        """Call ``walkopt_lmpc_step``: (status, solution u (n,), fallback flag)."""
        inp, out = tick_input(k, state, feet, self._reference), self._Output()
        status = self.lib.walkopt_lmpc_step(self._ws, ctypes.byref(inp), ctypes.byref(out))
        self.last_iterations = out.iterations
        j = len(feet.positions)  # F_{c+1}
        if status != 3 and out.touchdown >= 0 and out.touchdown != self.timing.touchdown(j):
            # the C moved the next touchdown (gait.step_timing = adaptive): follow its timing
            timing = self.timing.with_touchdown(j, out.touchdown)
            self.schedule = dataclasses.replace(self.schedule, timing=timing)
        return status, np.array(out.u), out.fallback

    def parameter_vector(self, k: int, state: CoMState, feet: FeetState) -> np.ndarray:
        """The C's QP parameters of the tick (``walkopt_lmpc_parameters``), (n_p,): every input of
        the QP Function stacked column-major, at the nominal timing. The tick is checked first
        (``walkopt_lmpc_input_ok``: the C entry point expects a checked input)."""
        inp = tick_input(k, state, feet, self._reference)
        if not self.lib.walkopt_lmpc_input_ok(ctypes.byref(inp), k, -1):
            raise ConfigError("tick", f"sample {k}", "a valid input (walkopt_lmpc_input_ok)")
        p = np.zeros(self.formulation.nlp.p.numel())
        self.lib.walkopt_lmpc_parameters(
            ctypes.byref(inp), p.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        )
        return p

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        start = time.perf_counter()
        status, u, fallback = self.step(k, state, feet)
        values = self.schedule.parameters(k, state, feet)
        text = status_text(status) + FALLBACKS.get(fallback, f"; fallback: C kind {fallback}")
        # The C applied its own fallback (the one a robot running the C gets): no second one here.
        return self.make_plan(
            k, len(feet.positions) - 1, values, u, status == 0, text, start, fallback_applied=True
        )
