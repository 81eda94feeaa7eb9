"""QP backends through ``casadi.conic``: qpOASES (the paper's solver, default), OSQP, DAQP,
HiGHS and ProxQP, selected by name. A failure is a status in the result, never an exception.

Accuracy settings aim at agreement to 1e-6 between backends (tests/test_solvers.py): the active-set
solvers (qpOASES, DAQP, HiGHS) are exact to rounding; OSQP and ProxQP get tight tolerances and
OSQP's solution polishing.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from walkopt.config import SOLVERS
from walkopt.exceptions import UnknownNameError

_OPTIONS: dict[str, dict] = {
    "qpoases": {"printLevel": "none"},
    "osqp": {
        "osqp": {
            "verbose": False,
            # gamma = 1e6 beside unit jerk weights makes the QP badly scaled for ADMM: without
            # these, OSQP stops about 7e-5 away from the active-set solvers' answer.
            "eps_abs": 1e-12,
            "eps_rel": 1e-12,
            "max_iter": 400000,
            "polish": True,
            "polish_refine_iter": 20,
            "delta": 1e-10,
            "scaling": 25,
            "adaptive_rho_interval": 25,
        },
        "warm_start_primal": False,
    },
    "daqp": {},
    "highs": {"highs": {"output_flag": False}},
    # 1e-10 is out of reach on a few pushed ticks (max_iter after ~1 s, already exact);
    # 3e-10 solves all 333 QPs of the three scenarios within 5e-7 of qpOASES.
    "proxqp": {"proxqp": {"eps_abs": 3e-10, "max_iter": 20000}},
}


@dataclass(frozen=True)
class QPResult:
    """Outcome of one QP solve.

    Attributes:
        x: (n,) primal solution (NaN when the solver returned nothing usable).
        success: the solver reports an optimal solution.
        status: the solver's own status string.
        solve_time_s: wall time of the call [s].
    """

    x: np.ndarray
    success: bool
    status: str
    solve_time_s: float


_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence C-level stdout: qpOASES prints its licence banner at every construction, which
    would bury the CLI's output (its LGPL licence is stated in the README)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        _LIBC.fflush(None)  # C stdio buffers (full when stdout is not a terminal) go to /dev/null
        os.dup2(saved, 1)
        os.close(saved)


class QPSolver:
    """A CasADi conic solver for fixed sparsity patterns of H and A."""

    def __init__(self, name: str, h_sparsity: ca.Sparsity, a_sparsity: ca.Sparsity) -> None:
        if name not in SOLVERS:
            raise UnknownNameError("solver", name, list(SOLVERS))
        self.name = name
        opts = dict(_OPTIONS[name], error_on_fail=False)
        with quiet_stdout():
            self._solver = ca.conic(
                f"walkopt_{name}", name, {"h": h_sparsity, "a": a_sparsity}, opts
            )

    def solve(self, H: ca.DM, g: ca.DM, A: ca.DM, lba: ca.DM, uba: ca.DM) -> QPResult:
        """Solve ``min 1/2 xᵀHx + gᵀx s.t. lba <= Ax <= uba``; never raises on solver failure."""
        start = time.perf_counter()
        # OSQP prints "Polishing not needed" even with verbose off; its solves take milliseconds,
        # so silencing it costs nothing measurable. The others print nothing.
        quiet = quiet_stdout() if self.name == "osqp" else contextlib.nullcontext()
        try:
            with quiet:
                out = self._solver(h=H, g=g, a=A, lba=lba, uba=uba)
            stats = self._solver.stats()
            x = np.array(out["x"]).ravel()
            success = bool(stats.get("success", False)) and bool(np.all(np.isfinite(x)))
            status = str(stats.get("return_status", "unknown"))
        except RuntimeError as e:  # CasADi raises on some internal errors even with error_on_fail
            x, success, status = np.full(g.shape[0], np.nan), False, f"error: {e}".splitlines()[0]
        return QPResult(x, success, status, time.perf_counter() - start)
