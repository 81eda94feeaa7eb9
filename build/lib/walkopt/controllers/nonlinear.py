"""Nonlinear MPC: footstep positions *and orientations θ* free (FORMULATION.md §9).

The same formulation as the linear MPC with θ appended to the decision vector: the CoP rows (26)
use the sole rotated by θ_j, relative placement is in the frame of the previous foot (θ_{j−1}),
the swing limit (30) in the frame of the step, plus δ/2‖θ − θ_ref‖² and |θ_j − θ_{j−1}| <= 0.17 rad.
User constraint sets work here too and may be nonlinear.

Solvers (``nonlinear.solver``):
- ``ipopt``: the reference, each tick's NLP solved to convergence (interior point, cold start
  from the shifted previous solution).
- ``sqp``: CasADi ``sqpmethod`` with qpOASES on the exact Hessian of the Lagrangian, warm-started
  from the previous tick's solution shifted by one sample; it usually converges in 1-3 iterations.
A solver that does not converge gives a defined command (the last solution shifted) and says so.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import casadi as ca
import numpy as np

from walkopt.config import Params
from walkopt.controllers.base import MPCBase
from walkopt.controllers.plan import Plan
from walkopt.exceptions import UnknownNameError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.solvers.qp import quiet_stdout

NLP_SOLVERS = ("sqp", "ipopt")
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small")


def _solver_options(name: str, max_iter: int, tol: float) -> tuple[str, dict]:
    if name == "ipopt":
        return "ipopt", {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            # Ipopt relaxes bounds by 1e-8 and stops on an overall error by default; both leave it
            # ~1e-6 from the exact solution. These settings agree with qpOASES to 1e-12 on the
            # linear problem (tests/test_nonlinear.py).
            "ipopt.tol": tol / 10,
            "ipopt.dual_inf_tol": tol / 10,
            "ipopt.compl_inf_tol": tol / 1000,
            "ipopt.bound_relax_factor": 0.0,
            "ipopt.max_iter": max_iter,
            "print_time": False,
            "error_on_fail": False,
        }
    return "sqpmethod", {
        "qpsol": "qpoases",
        "qpsol_options": {"printLevel": "none", "error_on_fail": False},
        # Exact Hessian without convexification: the curvature of cos/sin(θ) is small beside the
        # quadratic cost, and CasADi 3.8's eigen-clip / regularize stopped early or cycled here.
        "hessian_approximation": "exact",
        "max_iter": max_iter,
        "tol_pr": tol,
        "tol_du": tol,
        # Warm-started ticks start within rounding of the optimum; let tiny steps count.
        "min_step_size": 1e-16,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "print_time": False,
        "error_on_fail": False,
    }


class NonlinearMPC(MPCBase):
    """The MPC with free footstep orientations.

    Args:
        params: all parameters; ``footsteps.mode`` is taken as ``nonlinear``.
        extra_constraints: user constraint sets (may be nonlinear).
        solver: ``sqp`` or ``ipopt`` (default ``params.nonlinear.solver``).
        fix_orientations: bound θ to the planner's values (then it solves the linear problem).
    """

    def __init__(
        self,
        params: Params,
        extra_constraints: Sequence[ConstraintSet] = (),
        solver: str | None = None,
        *,
        fix_orientations: bool = False,
    ) -> None:
        formulation = Formulation(
            params, tuple(extra_constraints), footsteps_free=True, orientations_free=True
        )
        super().__init__(params, extra_constraints, formulation)
        self.solver_name = solver or params.nonlinear.solver
        if self.solver_name not in NLP_SOLVERS:
            raise UnknownNameError("nonlinear solver", self.solver_name, list(NLP_SOLVERS))
        self.fix_orientations = fix_orientations
        nlp = formulation.nlp
        plugin, opts = _solver_options(
            self.solver_name, params.nonlinear.max_iter, params.nonlinear.tolerance
        )
        with quiet_stdout():
            self._solver = ca.nlpsol(
                f"walkopt_{self.solver_name}",
                plugin,
                {"x": nlp.w, "p": nlp.p, "f": nlp.f, "g": nlp.g},
                opts,
            )
        self._theta = slice(formulation.n_variables - formulation.m, formulation.n_variables)
        self.last_iterations = 0

    def solve(self, k: int, state: CoMState, feet: FeetState) -> Plan:
        """Solve the tick's NLP, warm-started from the shifted previous solution."""
        start = time.perf_counter()
        f = self.formulation
        values = self.schedule.parameters(k, state, feet)
        c = len(feet.positions) - 1
        p = f.pack(values)
        lbg, ubg = (np.array(b).ravel() for b in f.nlp.bounds(p))
        lbx = np.full(f.n_variables, -np.inf)
        ubx = np.full(f.n_variables, np.inf)
        if self.fix_orientations:
            lbx[self._theta] = ubx[self._theta] = np.ravel(values["footstep_theta"])
        x0 = self.shifted_solution(k, c)
        if x0 is None:
            x0 = self.reference_solution(values)
        try:
            out = self._solver(x0=x0, p=p, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
            stats = self._solver.stats()
            w = np.array(out["x"]).ravel()
            status = str(stats.get("return_status", "unknown"))
            # sqpmethod can report "Solve_Succeeded" with success = False after one iteration
            # (CasADi 3.8), and both solvers stop with "Search_Direction_Becomes_Too_Small" at
            # the optimum to machine precision under our tight tolerances: accept these
            # statuses only with the rows checked here.
            g = np.array(out["g"]).ravel()
            feasible = bool(np.all(g >= lbg - 1e-6) and np.all(g <= ubg + 1e-6))
            success = (
                (bool(stats.get("success", False)) or status in CONVERGED)
                and feasible
                and bool(np.all(np.isfinite(w)))
            )
            if not feasible:
                status += " (rows violated by more than 1e-6)"
            self.last_iterations = int(stats.get("iter_count", -1))
        except RuntimeError as e:
            w, success, status = None, False, f"error: {e}".splitlines()[0]
        return self.make_plan(k, c, values, w, success, status, start)
