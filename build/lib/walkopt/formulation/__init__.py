"""The symbolic problem of one MPC tick: the named horizon quantities (:mod:`.horizon`), the cost
terms (:mod:`.costs`) and constraint sets (:mod:`.constraints`) written on them, and the problem that
assembles them into one QP Function (:mod:`.problem`)."""

from walkopt.formulation.horizon import Horizon, ParameterSymbols
from walkopt.formulation.problem import Formulation

__all__ = ["Formulation", "Horizon", "ParameterSymbols"]
