"""Every error walkopt raises on purpose. Messages name the parameter, its value and what is allowed."""

from __future__ import annotations


class WalkoptError(Exception):
    """Base class: the CLI prints these as one line and exits with status 2."""


class ConfigError(WalkoptError, ValueError):
    """A parameter is out of its allowed range or malformed."""

    def __init__(self, name: str, value: object, allowed: str) -> None:
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"{name} = {value!r} is invalid: expected {allowed}")


class NonlinearConstraintError(WalkoptError):
    """A constraint set given to the linear MPC is not linear in the decision variables."""


class ConstraintSetError(WalkoptError, TypeError):
    """A user's constraint set is not a ConstraintSet, or its rows are not CasADi expressions."""


class UnknownNameError(WalkoptError, KeyError):
    """An unknown solver, scenario or option name."""

    def __init__(self, kind: str, name: str, known: list[str]) -> None:
        self.kind, self.name, self.known = kind, name, known
        super().__init__(f"unknown {kind} {name!r}: expected one of {', '.join(sorted(known))}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]
