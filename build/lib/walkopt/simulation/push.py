"""Pushes: an instantaneous change of the CoM velocity, and the paper's ball impact.

Ball impact (paper section VI, FORMULATION.md §8): a ball falls 0.5 m around a pivot and hits the
CoM horizontally; plastic impact with full transfer of momentum gives

    Δv = r v_b / (1 + r),   v_b = √(2 g · 0.5) ≈ 3.13 m/s,   r = ball mass / robot mass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walkopt.config import PushParams
from walkopt.exceptions import ConfigError

BALL_DROP_HEIGHT_M = 0.5


def ball_speed(gravity: float = 9.81) -> float:
    """v_b [m/s] of a ball that has fallen 0.5 m."""
    return math.sqrt(2 * gravity * BALL_DROP_HEIGHT_M)


def ball_dv(mass_ratio: float, gravity: float = 9.81) -> float:
    """CoM velocity change [m/s] from a ball of ``mass_ratio`` times the robot mass."""
    if not mass_ratio >= 0:
        raise ConfigError("push.mass_ratio", mass_ratio, "a number >= 0")
    return mass_ratio * ball_speed(gravity) / (1 + mass_ratio)


def mass_ratio_of_dv(dv: float, gravity: float = 9.81) -> float:
    """Inverse of :func:`ball_dv`: the mass ratio r that gives ``dv`` [m/s]."""
    vb = ball_speed(gravity)
    if not 0 <= dv < vb:
        raise ConfigError("push.dv", dv, f"0 <= dv < {vb:.3f} m/s (the ball's speed)")
    return dv / (vb - dv)


@dataclass(frozen=True)
class Push:
    """A CoM velocity change ``dv`` (2,) [m/s] at ``time`` [s]."""

    time: float
    dv: np.ndarray

    @property
    def magnitude(self) -> float:
        return float(np.linalg.norm(self.dv))

    @staticmethod
    def from_direction(time: float, direction_deg: float, magnitude: float) -> Push:
        """A push of ``magnitude`` [m/s] toward ``direction_deg`` (0 = +x, 90 = +y)."""
        a = math.radians(direction_deg)
        return Push(time, magnitude * np.array([math.cos(a), math.sin(a)]))

    @staticmethod
    def from_params(push: PushParams, gravity: float = 9.81) -> Push | None:
        """The push described by ``[push]``, or None when its magnitude is zero."""
        magnitude = ball_dv(push.mass_ratio, gravity) if push.mass_ratio > 0 else push.dv
        if magnitude == 0:
            return None
        return Push.from_direction(push.time, push.direction_deg, magnitude)
