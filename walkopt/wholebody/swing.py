"""Swing-foot trajectories in 3-D from a closed-loop run, and the contact state of each foot.

The closed loop gives only the horizontal position of the foot that lands next on its 5 ms grid
(``fine_swing``, a straight line to the latest planned footstep, re-aimed as the plan changes). In
the air, with ``s = (t - t_liftoff) / (t_touchdown - t_liftoff)`` in [0, 1]:

    horizontal(t) = fine_swing(t_liftoff + w(s) (t_touchdown - t_liftoff)),  w(s) = 10s³ - 15s⁴ + 6s⁵
    z(t) = apex · 64 s³ (1 - s)³                 (apex at s = 1/2)
    yaw(t) = θ_from + w(s) (θ_to - θ_from)

so position, velocity and acceleration are continuous, the foot is flat (roll = pitch = 0) all the
way, and it leaves and reaches the ground with zero velocity: no sliding at contact. The time warp w
keeps the sim's endpoints (it lands exactly where the closed loop says) while removing the sim's
velocity jumps at lift-off and touchdown.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkopt.simulation.closed_loop import SimulationResult


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """w(s) = 10s³ - 15s⁴ + 6s⁵ on s clipped to [0, 1]: zero velocity and acceleration at 0, 1."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def swing_height(s: np.ndarray, apex_height: float) -> np.ndarray:
    """z(s) = apex · 64 s³ (1 - s)³ [m]; zero, with zero velocity and acceleration, at 0 and 1."""
    s = np.clip(s, 0.0, 1.0)
    return apex_height * 64 * s**3 * (1 - s) ** 3


@dataclass(frozen=True)
class FootTrajectories:
    """Both feet over ``times`` (M,): index 0 = left, 1 = right.

    Attributes:
        times: (M,) [s].
        position: (M, 2, 3) sole-centre position [m].
        yaw: (M, 2) sole yaw [rad] (feet are flat).
        in_contact: (M, 2) the foot is on the ground (not between its lift-off and touchdown).
    """

    times: np.ndarray
    position: np.ndarray
    yaw: np.ndarray
    in_contact: np.ndarray


def foot_of(footstep: int) -> int:
    """0 (left) or 1 (right): F_0, F_2, … are right feet; F_1, F_3, … left."""
    return 1 if footstep % 2 == 0 else 0


def foot_trajectories(
    result: SimulationResult, times: np.ndarray, apex_height: float = 0.05
) -> FootTrajectories:
    """Both feet of ``result`` at ``times`` (M,) [s] (inside ``result.fine_times``)."""
    timing = result.timing  # the touchdowns the run made (moved by step_timing = adaptive)
    T = timing.T
    ft = result.fine_times
    times = np.asarray(times, dtype=float)
    # The fine grid holds which footstep the swinging foot is headed to; sample it (not
    # interpolate) at the grid point at or before each time.
    idx = np.clip(np.searchsorted(ft, times + 1e-9, side="right") - 1, 0, len(ft) - 1)
    steps = result.fine_swing_step[idx]
    position = np.zeros((len(times), 2, 3))
    yaw = np.zeros((len(times), 2))
    contact = np.ones((len(times), 2), dtype=bool)
    theta_ref = result.reference_theta
    for i, (t, j) in enumerate(zip(times, steps, strict=True)):
        j = int(j)
        stance = j - 1  # F_{j-1} has landed and carries the other foot
        position[i, foot_of(stance), :2] = result.footsteps[stance]
        yaw[i, foot_of(stance)] = result.theta[stance]
        swing_foot = foot_of(j)
        theta_from = result.theta[j - 2]
        if j >= timing.n_footsteps:  # after the stop step nothing swings
            position[i, swing_foot, :2] = result.footsteps[j - 2]
            yaw[i, swing_foot] = theta_from
            continue
        t0, t1 = timing.liftoff(j) * T, timing.touchdown(j) * T
        s = (t - t0) / (t1 - t0)
        warped = t0 + minimum_jerk(np.array(s)) * (t1 - t0)
        position[i, swing_foot, 0] = np.interp(warped, ft, result.fine_swing[:, 0])
        position[i, swing_foot, 1] = np.interp(warped, ft, result.fine_swing[:, 1])
        position[i, swing_foot, 2] = swing_height(np.array(s), apex_height)
        theta_to = theta_ref[j] if j < len(theta_ref) else theta_from
        yaw[i, swing_foot] = theta_from + minimum_jerk(np.array(s)) * (theta_to - theta_from)
        contact[i, swing_foot] = not (0.0 < s < 1.0)
    return FootTrajectories(times, position, yaw, contact)
