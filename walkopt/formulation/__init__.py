"""The symbolic problem of one MPC tick: named horizon quantities, terms, and the QP Function."""

from walkopt.formulation.horizon import Horizon, ParameterSymbols

__all__ = ["Formulation", "Horizon", "ParameterSymbols"]


def __getattr__(name: str):  # lazy: cost terms and constraint sets import horizon from here
    if name == "Formulation":
        from walkopt.formulation.problem import Formulation

        return Formulation
    raise AttributeError(name)
