"""The whole-body targets of a closed-loop run: CoM and both feet on a regular playback grid."""

from __future__ import annotations

import numpy as np

from walkopt.simulation.closed_loop import SimulationResult
from walkopt.wholebody.ik import Targets
from walkopt.wholebody.swing import FootTrajectories, foot_trajectories


def playback_times(result: SimulationResult, rate_hz: float = 50.0) -> np.ndarray:
    """(M,) frame times [s] from 0 to the end of the run at ``rate_hz`` (the end included)."""
    end = float(result.fine_times[-1])
    n = int(np.floor(end * rate_hz + 1e-9))
    times = np.arange(n + 1) / rate_hz
    return times if times[-1] >= end - 1e-9 else np.append(times, end)


def targets_from_result(
    result: SimulationResult, rate_hz: float = 50.0, apex_height: float = 0.05
) -> tuple[Targets, FootTrajectories]:
    """CoM (x, y of the plan, z = ``robot.com_height``) and feet of ``result`` at ``rate_hz``.

    The CoM is linearly interpolated on the 5 ms grid; ``apex_height`` [m] is the swing apex.
    """
    times = playback_times(result, rate_hz)
    ft = result.fine_times
    com = np.column_stack(
        [
            np.interp(times, ft, result.fine_com[:, 0, 0]),
            np.interp(times, ft, result.fine_com[:, 0, 1]),
            np.full(len(times), result.params.robot.com_height),
        ]
    )
    feet = foot_trajectories(result, times, apex_height)
    return Targets(times, com, feet.position, feet.yaw), feet
