"""walkopt: online walking gait generation with adaptive foot positioning by linear MPC.

A reference implementation of Diedam, Dimitrov, Wieber, Mombaur, Diehl (IROS 2008), built on CasADi.
The pipeline: :mod:`walkopt.formulation` (symbolic problem, from :mod:`walkopt.formulation.costs` and
:mod:`walkopt.formulation.constraints`) -> :class:`walkopt.controllers.linear.WalkingMPC` (tick parameters, QP, solve) ->
:class:`walkopt.controllers.plan.Plan` -> :func:`walkopt.simulation.closed_loop.simulate`.
"""

from walkopt.config import Params, load_params
from walkopt.controllers import Plan, WalkingMPC
from walkopt.simulation.closed_loop import SimulationResult, simulate
from walkopt.simulation.push import Push

__version__ = "0.1.0"

__all__ = ["Params", "Plan", "Push", "SimulationResult", "WalkingMPC", "load_params", "simulate"]
