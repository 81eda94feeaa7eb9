"""The solution of one tick, with accessors: the output of :class:`walkopt.controllers.linear.WalkingMPC`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plan:
    """What the MPC decided at sample k (column 0 = x, 1 = y).

    Attributes:
        sample: k, the tick's sample index.
        jerk: (N, 2) CoM jerks over the horizon [m/s³]; ``jerk[0]`` is applied.
        com, com_velocity, com_acceleration: (N, 2) predicted at samples k+1 … k+N.
        cop: (N, 2) predicted CoP [m].
        footsteps: (m, 2) planned future footsteps F_{c+1} … F_{c+m} [m].
        footstep_theta: (m,) their yaw [rad] (the planner's in the linear MPC).
        first_footstep: c + 1, index of ``footsteps[0]`` in the walk.
        success: the solver reported an optimal solution.
        status: the solver's status string.
        solve_time_s: wall time of assembly and solve [s].
        decision: the decision vector (the solver's solution, or the fallback's).
    """

    sample: int
    jerk: np.ndarray
    com: np.ndarray
    com_velocity: np.ndarray
    com_acceleration: np.ndarray
    cop: np.ndarray
    footsteps: np.ndarray
    footstep_theta: np.ndarray
    first_footstep: int
    success: bool
    status: str
    solve_time_s: float
    decision: np.ndarray

    @property
    def next_footstep(self) -> np.ndarray:
        """(2,) where the foot in the air (or about to lift) will land [m]."""
        return self.footsteps[0]
