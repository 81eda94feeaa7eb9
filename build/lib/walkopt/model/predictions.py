"""Prediction matrices (5)-(8), derived symbolically from (1) with CasADi.

Over N samples, per axis::

    X_{k+1} = Pps x̂_k + Ppu X⃛_k    (5)    positions   x_{k+1} … x_{k+N}
    Ẋ_{k+1} = Pvs x̂_k + Pvu X⃛_k    (6)    velocities
    Ẍ_{k+1} = Pas x̂_k + Pau X⃛_k           accelerations (not in the paper; used by metrics and users)
    Z_{k+1} = Pzs x̂_k + Pzu X⃛_k    (7)    CoP, with (4)

The rollout ``x̂_{i+1} = A x̂_i + B x⃛_i`` is written once with T, h and g symbolic, and the
matrices are its Jacobians with respect to x̂_k and X⃛_k. In closed form (FORMULATION.md §2):
``Ppu[i, j] = (1 + 3(i−j) + 3(i−j)²) T³/6`` and ``Pzu[i, j] = Ppu[i, j] − T h/g`` for j ≤ i.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from walkopt.exceptions import ConfigError


@dataclass(frozen=True)
class Predictions:
    """The matrices of (5)-(8). ``P?s`` have shape (N, 3), ``P?u`` shape (N, N) (lower triangular)."""

    Pps: np.ndarray
    Ppu: np.ndarray
    Pvs: np.ndarray
    Pvu: np.ndarray
    Pas: np.ndarray
    Pau: np.ndarray
    Pzs: np.ndarray
    Pzu: np.ndarray


@functools.lru_cache(maxsize=16)
def _prediction_function(N: int) -> ca.Function:
    """CasADi Function (T, h, g) -> the eight matrices, for horizon N."""
    T, h, g = ca.SX.sym("T"), ca.SX.sym("h"), ca.SX.sym("g")
    x0, jerks = ca.SX.sym("x_hat", 3), ca.SX.sym("jerk", N)
    A = ca.vertcat(ca.horzcat(1, T, T**2 / 2), ca.horzcat(0, 1, T), ca.horzcat(0, 0, 1))
    B = ca.vertcat(T**3 / 6, T**2 / 2, T)
    states, x = [], x0
    for i in range(N):
        x = A @ x + B * jerks[i]
        states.append(x)
    S = ca.horzcat(*states).T  # (N, 3): row i = state at sample k + i + 1
    pos, vel, acc = S[:, 0], S[:, 1], S[:, 2]
    cop = pos - h / g * acc
    outs = []
    for e in (pos, vel, acc, cop):
        outs += [ca.jacobian(e, x0), ca.jacobian(e, jerks)]
    names = ["Pps", "Ppu", "Pvs", "Pvu", "Pas", "Pau", "Pzs", "Pzu"]
    return ca.Function("predictions", [T, h, g], outs, ["T", "h", "g"], names)


def prediction_matrices(
    sampling_period: float, horizon: int, com_height: float, gravity: float = 9.81
) -> Predictions:
    """Evaluate (5)-(8) for T [s], N samples, h [m] and g [m/s²]."""
    if not sampling_period > 0:
        raise ConfigError("gait.sampling_period", sampling_period, "a number > 0")
    if not isinstance(horizon, int) or horizon < 1:
        raise ConfigError("gait.horizon", horizon, "an integer >= 1")
    if not com_height > 0:
        raise ConfigError("robot.com_height", com_height, "a number > 0")
    out = _prediction_function(horizon)(T=sampling_period, h=com_height, g=gravity)
    return Predictions(**{k: np.array(ca.DM(v)) for k, v in out.items()})
