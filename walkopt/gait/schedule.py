"""The tick's parameters: from the time in the gait and the feet on the ground, fill the inputs
of the QP Function (:class:`walkopt.formulation.ParameterSymbols`).

This is where U^c x_c and U of (17)/(18) are made: each horizon sample's support is one footstep
(a known foot or a future one) or, in the start and stop double supports, the midpoint of two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.gait.planner import ReferenceSteps, plan_reference_steps
from walkopt.gait.timing import GaitTiming
from walkopt.geometry.sole import Sole, rotation
from walkopt.model.dynamics import CoMState


@dataclass(frozen=True)
class FeetState:
    """The feet at a tick.

    Attributes:
        positions: (c + 1, 2) footsteps F_0 … F_c that have landed [m].
        theta: (c + 1,) their yaw [rad].
        swing_position: (2,) where the foot of the next footstep F_{c+1} is now [m].
    """

    positions: np.ndarray
    theta: np.ndarray
    swing_position: np.ndarray


@dataclass(frozen=True)
class Schedule:
    """Builds the parameter values of the tick at sample k.

    Attributes:
        timing: gait timing.
        reference: planned footsteps.
        sole: the sole polygon.
        margin: safety margin [m].
        N, m: horizon samples and future footsteps of the formulation.
    """

    timing: GaitTiming
    reference: ReferenceSteps
    sole: Sole
    margin: float
    N: int
    m: int

    @staticmethod
    def from_params(params: Params, sole: Sole, N: int, m: int) -> Schedule:
        """The schedule of ``params``' gait and reference steps, for a formulation of N samples
        and m future footsteps over the polygon ``sole``."""
        timing = GaitTiming.from_params(params.gait)
        reference = plan_reference_steps(params.gait, params.footsteps, params.robot)
        return Schedule(timing, reference, sole, params.robot.safety_margin, N, m)

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        p = self.reference.positions[:2]
        com = CoMState.at_rest(*p.mean(axis=0))
        return com, FeetState(p.copy(), self.reference.theta[:2].copy(), p[0].copy())

    def _swing_time(self, k: int, j: int) -> float:
        """Time [s] the foot of footstep j has left to reach it at sample k: from now, or from its
        lift-off if later. Steps in place past the stop get a full swing (they never happen)."""
        t = self.timing
        if j >= t.n_footsteps:
            return t.n_single * t.T
        return (t.touchdown(j) - max(k, t.liftoff(j))) * t.T

    def parameters(self, k: int, state: CoMState, feet: FeetState) -> dict[str, np.ndarray]:
        """Values of every QP input at sample ``k`` (shapes of ``ParameterSymbols.shapes``)."""
        t, ref, N, m = self.timing, self.reference, self.N, self.m
        if not (isinstance(k, (int, np.integer)) and 0 <= k <= t.end_sample):
            raise ConfigError(
                "sample k", k, f"an integer from 0 to {t.end_sample} (the walk's samples)"
            )
        c = len(feet.positions) - 1
        if c != t.known(k):
            raise ConfigError(
                "feet.positions", f"{c + 1} landed footsteps", f"{t.known(k) + 1} at sample k = {k}"
            )

        def theta_of(j: int) -> float:
            return float(feet.theta[j]) if j <= c else ref.get(j)[1]

        offset = np.zeros((N, 2))
        weights = np.zeros((N, m))
        theta = np.zeros(N)
        theta_weights = np.zeros((N, m))
        bounds = np.tile(self.sole.shrunk(self.margin), (N, 1))
        for i in range(N):
            support = t.support(k + 1 + i).footsteps
            for j in support:
                share = 1.0 / len(support)
                if j <= c:
                    offset[i] += share * feet.positions[j]
                else:
                    weights[i, j - c - 1] += share
            theta[i] = theta_of(support[0])
            if support[0] > c:
                theta_weights[i, support[0] - c - 1] = 1.0
            if len(support) == 2:
                a, b = support
                pa = feet.positions[a] if a <= c else ref.get(a)[0]
                pb = feet.positions[b] if b <= c else ref.get(b)[0]
                bounds[i] += self.sole.double_support_extension(rotation(theta[i]).T @ (pb - pa))

        future = [ref.get(c + 1 + l) for l in range(m)]
        swing_time = np.array([self._swing_time(k, c + 1 + l) for l in range(m)])
        return {
            "x_hat": state.x,
            "y_hat": state.y,
            "support_offset": offset,
            "support_weights": weights,
            "support_theta": theta,
            "support_theta_weights": theta_weights,
            "support_offsets": bounds,
            "footstep_ref": np.array([f[0] for f in future]),
            "footstep_theta": np.array([f[1] for f in future]),
            "step_side": np.array([f[2] for f in future]),
            "previous_foot": feet.positions[c],
            "previous_theta": np.array([feet.theta[c]]),
            "swing_origin": np.asarray(feet.swing_position, dtype=float),
            "swing_time": swing_time,
        }
