"""Reference step planner: straight walk, side-stepping, turning along an arc or sharply; start and
stop.

The planner places the midline of the feet along a path, one step length apart, and puts the
feet at ±step_width/2 across it, alternating right (F_0, F_2, …) and left (F_1, F_3, …). The walk
starts with both feet side by side at the origin and ends with a stop step beside the last one.
Beyond the stop the list continues with steps in place (the last two footsteps repeated), so that
footstep variables of the MPC that no sample uses still have a feasible reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walkopt.config import FootstepParams, GaitParams, RobotParams
from walkopt.exceptions import ConfigError
from walkopt.gait.timing import GaitTiming
from walkopt.geometry.sole import rotation


@dataclass(frozen=True)
class ReferenceSteps:
    """The planned footsteps F_0 … F_{n−1} (n = walk footsteps + in-place padding).

    Attributes:
        positions: (n, 2) foot centres [m].
        theta: (n,) yaw of each foot [rad].
        side: (n,) +1 for a left foot, −1 for a right foot.
        n_walk: footsteps of the walk itself (F_0 … F_{Q+1}); the rest is padding.
    """

    positions: np.ndarray
    theta: np.ndarray
    side: np.ndarray
    n_walk: int

    def get(self, j: int) -> tuple[np.ndarray, float, float]:
        """(position (2,), theta, side) of footstep j, padding in place past the end."""
        if j >= len(self.theta):
            j = len(self.theta) - 2 + (j - len(self.theta)) % 2
        return self.positions[j], float(self.theta[j]), float(self.side[j])


def plan_reference_steps(
    gait: GaitParams, footsteps: FootstepParams, robot: RobotParams, padding: int = 8
) -> ReferenceSteps:
    """Plan the reference footsteps of ``gait.path`` and check that they can be executed.

    Raises:
        ConfigError: if a reference step breaks the relative-placement box or the swing-speed
            limit (30), naming ``gait.step_length`` and the largest value allowed.
    """
    timing = GaitTiming.from_params(gait)
    n_walk = timing.n_footsteps
    L, w = gait.step_length, gait.step_width
    # Distance travelled by the midline when F_j lands: F_0, F_1 at 0, then one step per footstep,
    # and the stop step beside the last one.
    s = np.array([0.0, 0.0] + [(j - 1) * L for j in range(2, n_walk - 1)] + [(n_walk - 3) * L])
    side = np.array([-1.0 if j % 2 == 0 else 1.0 for j in range(n_walk)])
    if gait.path == "straight":
        mid, heading = np.column_stack([s, 0 * s]), 0 * s
    elif gait.path == "side":
        mid, heading = np.column_stack([0 * s, s]), 0 * s
    elif gait.path == "arc":
        R = gait.turn_radius
        heading = s / R
        mid = np.column_stack([R * np.sin(heading), R * (1 - np.cos(heading))])
    else:
        heading, mid = _sharp_turn(n_walk, L, math.radians(gait.turn_angle_deg), gait.turn_steps)
    across = np.column_stack([-np.sin(heading), np.cos(heading)])
    positions = mid + (side * w / 2)[:, None] * across
    pad = [(len(side) - 2 + i % 2) for i in range(padding)]
    ref = ReferenceSteps(
        positions=np.vstack([positions, positions[pad]]),
        theta=np.concatenate([heading, heading[pad]]),
        side=np.concatenate([side, side[pad]]),
        n_walk=n_walk,
    )
    _check_feasible(ref, gait, footsteps, robot)
    return ref


def _sharp_turn(
    n_walk: int, L: float, angle: float, steps: int, first: int = 4
) -> tuple[np.ndarray, np.ndarray]:
    """Headings (n,) and midline points (n, 2): straight up to F_{first−1}, then ``angle`` [rad]
    added in ``steps`` equal parts, then straight; each step advances L along the mean heading."""
    j = np.arange(n_walk)
    heading = angle * np.clip((j - first + 1) / steps, 0.0, 1.0)
    heading[-1] = heading[-2]  # the stop step beside the last one
    mid = np.zeros((n_walk, 2))
    for i in range(2, n_walk - 1):
        h = (heading[i - 1] + heading[i]) / 2 if i > 2 else heading[i]
        mid[i] = mid[i - 1] + L * np.array([math.cos(h), math.sin(h)])
    mid[-1] = mid[-2]
    return heading, mid


def _check_feasible(
    ref: ReferenceSteps, gait: GaitParams, footsteps: FootstepParams, robot: RobotParams
) -> None:
    """Each reference step must satisfy the relative box and (30) with the full swing time."""
    reach = np.array(robot.max_swing_speed) * gait.single_support
    for j in range(2, ref.n_walk):
        d = rotation(ref.theta[j - 1]).T @ (ref.positions[j] - ref.positions[j - 1])
        lateral = ref.side[j] * d[1]
        ok_x = footsteps.relative_x[0] - 1e-9 <= d[0] <= footsteps.relative_x[1] + 1e-9
        ok_y = footsteps.relative_y[0] - 1e-9 <= lateral <= footsteps.relative_y[1] + 1e-9
        if not (ok_x and ok_y):
            raise ConfigError(
                "gait.step_length/step_width",
                [gait.step_length, gait.step_width],
                f"steps inside footsteps.relative_x = {list(footsteps.relative_x)} and "
                f"relative_y = {list(footsteps.relative_y)} (step {j} is at {np.round(d, 4).tolist()})",
            )
        travel = np.abs(rotation(ref.theta[j]).T @ (ref.positions[j] - ref.positions[j - 2]))
        if np.any(travel > reach + 1e-9):
            raise ConfigError(
                "gait.step_length",
                gait.step_length,
                f"a swing of at most {reach.round(4).tolist()} m (forward, lateral) = "
                f"robot.max_swing_speed x gait.single_support; step {j} needs "
                f"{travel.round(4).tolist()} m",
            )
