"""Controllers: one tick of walking MPC from a CoM state and the feet, as a :class:`Plan`.

- :class:`WalkingMPC` (:mod:`~walkopt.controllers.linear`): the paper's linear MPC, footsteps
  adaptive or fixed, solved by a QP backend of CasADi.
- :class:`NonlinearMPC` (:mod:`~walkopt.controllers.nonlinear`): footstep orientations free too.
- :class:`CMPC` (:mod:`~walkopt.controllers.c`): the linear MPC run by the generated C code.
- :class:`CNonlinearMPC` (:mod:`~walkopt.controllers.c_nonlinear`): the nonlinear MPC run by the
  generated C code (SQP around wqp, converged or real-time iteration).

All four derive from :class:`MPCBase` (:mod:`~walkopt.controllers.base`).
"""

from __future__ import annotations

from collections.abc import Sequence

from walkopt.config import Params
from walkopt.controllers.base import MPCBase
from walkopt.controllers.c import CMPC
from walkopt.controllers.c_nonlinear import CNonlinearMPC
from walkopt.controllers.linear import WalkingMPC
from walkopt.controllers.nonlinear import NonlinearMPC
from walkopt.controllers.plan import Plan
from walkopt.formulation.constraints import ConstraintSet

__all__ = ["CMPC", "CNonlinearMPC", "MPCBase", "NonlinearMPC", "Plan", "WalkingMPC", "make_mpc"]


def make_mpc(
    params: Params,
    extra_constraints: Sequence[ConstraintSet] = (),
    solver: str | None = None,
) -> MPCBase:
    """The controller ``params`` asks for: nonlinear when ``footsteps.mode`` is nonlinear, the
    generated C when ``solver.backend`` is c (linear or nonlinear), else the linear MPC (adaptive
    or fixed)."""
    if params.footsteps.mode == "nonlinear" and params.solver.backend == "c":
        return CNonlinearMPC(params, extra_constraints)
    if params.footsteps.mode == "nonlinear":
        return NonlinearMPC(params, extra_constraints, solver)
    if params.solver.backend == "c":
        return CMPC(params, extra_constraints)
    return WalkingMPC(params, extra_constraints, solver)
