"""Linear inverted pendulum with piecewise-constant CoM jerk, paper (1)-(4).

Per horizontal axis the state is ``x̂ = (x, ẋ, ẍ)`` [m, m/s, m/s²] and the control is the jerk
``x⃛`` [m/s³], constant over a sampling period::

    x̂_{k+1} = A x̂_k + B x⃛_k,   A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],   B = [T³/6, T²/2, T]ᵀ  (1)-(3)
    z_k = [1, 0, -h/g] x̂_k                                                                      (4)

with z the CoP (ZMP) when rotational inertia is neglected and h the constant CoM height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkopt.exceptions import ConfigError


@dataclass(frozen=True)
class CoMState:
    """CoM state in both horizontal axes.

    Attributes:
        x: (position, velocity, acceleration) along x [m, m/s, m/s²], shape (3,).
        y: the same along y, shape (3,).
    """

    x: np.ndarray
    y: np.ndarray

    def __post_init__(self) -> None:
        for name in ("x", "y"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,):
                raise ConfigError(f"state.{name}", v.tolist(), "an array of shape (3,)")
            if not np.all(np.isfinite(v)):
                raise ConfigError(f"state.{name}", v.tolist(), "finite values (no NaN or inf)")
            object.__setattr__(self, name, v)

    @staticmethod
    def at_rest(x: float, y: float) -> CoMState:
        """A CoM standing still at (x, y) [m]."""
        return CoMState(np.array([x, 0.0, 0.0]), np.array([y, 0.0, 0.0]))

    def as_matrix(self) -> np.ndarray:
        """Columns x and y, shape (3, 2)."""
        return np.column_stack([self.x, self.y])


@dataclass(frozen=True)
class LIPM:
    """The model (1)-(4) for one CoM height.

    Attributes:
        com_height: h [m].
        gravity: g [m/s²].
    """

    com_height: float
    gravity: float = 9.81

    def transition(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """A (3, 3) and B (3,) of (2)-(3) for a constant jerk held ``dt`` seconds (exact)."""
        A = np.array([[1.0, dt, dt**2 / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        B = np.array([dt**3 / 6, dt**2 / 2, dt])
        return A, B

    def step(self, state: np.ndarray, jerk: np.ndarray, dt: float) -> np.ndarray:
        """Integrate exactly over ``dt`` [s]; ``state`` (3,) or (3, 2) for both axes, ``jerk`` scalar or (2,)."""
        A, B = self.transition(dt)
        return A @ state + np.multiply.outer(B, jerk)

    def cop(self, state: np.ndarray) -> np.ndarray:
        """CoP (4) of a state (3,) or (3, 2) [m]: ``z = x − (h/g) ẍ``."""
        return state[0] - self.com_height / self.gravity * state[2]
