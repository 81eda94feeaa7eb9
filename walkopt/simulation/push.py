"""Pushes: an instantaneous change of the CoM velocity, and the paper's ball impact.

Ball impact (paper section VI, FORMULATION.md §8): a ball falls 0.5 m around a pivot and hits the
CoM horizontally; plastic impact with full transfer of momentum gives

    Δv = r v_b / (1 + r),   v_b = √(2 g · 0.5) ≈ 3.13 m/s,   r = ball mass / robot mass.

The push convention (docs/guarantees.md), shared by the closed loop and the viability LP: a push
acts once, at the first fine-grid instant at or after its time (:func:`push_instant`; a time within
``TIME_TOL_S`` of an instant is that instant). A push at a sample instant is felt before that
sample's MPC decision. A push is allowed from the start of the walk to its last decision
(:func:`check_push_time`): later, no controller would answer it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walkopt.config import Params, PushParams
from walkopt.exceptions import ConfigError
from walkopt.gait.timing import GaitTiming

BALL_DROP_HEIGHT_M = 0.5
TIME_TOL_S = 1e-9  # a push time this close to a fine-grid instant is at that instant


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

    def __post_init__(self) -> None:
        if not isinstance(self.time, (int, float, np.number)) or not math.isfinite(self.time):
            raise ConfigError("push.time", self.time, "a finite time [s]")
        dv = np.asarray(self.dv, dtype=float)
        if dv.shape != (2,):
            shown = dv.tolist() if dv.size <= 6 else f"an array of shape {dv.shape}"
            raise ConfigError("push.dv", shown, "a 2-vector (dvx, dvy) [m/s], shape (2,)")
        if not np.all(np.isfinite(dv)):
            raise ConfigError("push.dv", dv.tolist(), "finite components [m/s] (no NaN or inf)")
        object.__setattr__(self, "time", float(self.time))
        object.__setattr__(self, "dv", dv)

    @property
    def magnitude(self) -> float:
        return float(np.linalg.norm(self.dv))

    @staticmethod
    def from_direction(time: float, direction_deg: float, magnitude: float) -> Push:
        """A push of ``magnitude`` [m/s] toward ``direction_deg`` (0 = +x, 90 = +y)."""
        if not isinstance(magnitude, (int, float, np.number)) or not 0 <= magnitude < math.inf:
            raise ConfigError("push.magnitude", magnitude, "a finite number >= 0 [m/s]")
        if not isinstance(direction_deg, (int, float, np.number)) or not math.isfinite(
            direction_deg
        ):
            raise ConfigError("push.direction_deg", direction_deg, "a finite angle in degrees")
        a = math.radians(direction_deg)
        return Push(time, magnitude * np.array([math.cos(a), math.sin(a)]))

    @staticmethod
    def from_params(push: PushParams, gravity: float = 9.81) -> Push | None:
        """The push described by ``[push]``, or None when its magnitude is zero."""
        magnitude = ball_dv(push.mass_ratio, gravity) if push.mass_ratio > 0 else push.dv
        if magnitude == 0:
            return None
        return Push.from_direction(push.time, push.direction_deg, magnitude)


def push_instant(time: float, sampling_period: float, n_sub: int) -> tuple[int, int]:
    """(sample k, fine index i in [0, n_sub)) of the first fine-grid instant ``k T + i T/n_sub``
    at or after ``time`` [s], a time within ``TIME_TOL_S`` of an instant counting as that instant.
    ``i == 0``: the push is at sample k, felt before its MPC decision."""
    h = sampling_period / n_sub
    j = max(0, math.ceil((time - TIME_TOL_S) / h))
    return divmod(j, n_sub)


def push_offset(time: float, sample: int, index: int, sampling_period: float, n_sub: int) -> float:
    """Offset [s] in interval ``sample`` of the fine instant ``index`` that ``time`` acts at
    (:func:`push_instant`): ``time - sample T`` itself when that is the instant to within
    ``TIME_TOL_S`` (the figures of pushes on the grid stay bit for bit), else the instant."""
    grid = index * (sampling_period / n_sub)
    own = time - sample * sampling_period
    return own if abs(own - grid) <= TIME_TOL_S else grid


def push_window(params: Params) -> tuple[float, float]:
    """First and last allowed push time [s]: the start of the walk and its last MPC decision."""
    timing = GaitTiming.from_params(params.gait)
    return 0.0, (timing.end_sample - 1) * timing.T


def check_push_time(params: Params, time: float) -> tuple[int, int]:
    """``push_instant`` of ``time`` after checking that it lies in :func:`push_window`; raises
    :class:`ConfigError` (``push.time``, its value, the range) otherwise."""
    first, last = push_window(params)
    T = params.gait.sampling_period
    n_sub = round(T / params.simulation.fine_step)
    allowed = (
        f"{first:g} <= time <= {last:g} s (from the start of the walk to its last MPC decision, "
        f"sample {round(last / T)})"
    )
    # The instant a push acts at is at or after its time, so "the instant is at or before the last
    # decision" is "time <= last" (within the tolerance): checked on the time, before any index.
    ok = isinstance(time, (int, float, np.number)) and math.isfinite(time)
    if not (ok and first - TIME_TOL_S <= time <= last + TIME_TOL_S):
        raise ConfigError("push.time", time, allowed)
    return push_instant(time, T, n_sub)
