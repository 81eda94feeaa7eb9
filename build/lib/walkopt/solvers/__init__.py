"""QP solver backends by name, through CasADi's ``conic`` interface."""

from walkopt.solvers.qp import QPResult, QPSolver

__all__ = ["QPResult", "QPSolver"]
