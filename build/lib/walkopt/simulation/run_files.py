"""Run files: ``trajectory.csv``, ``footsteps.csv`` and the JSON summary, so a run can be checked
independently of walkopt."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from walkopt.simulation.closed_loop import SimulationResult
from walkopt.simulation.metrics import fine_supports


def _side(j: int) -> str:
    return "left" if j % 2 else "right"


def write_trajectory_csv(result: SimulationResult, path: Path) -> Path:
    """Fine grid: time; CoM x, y position/velocity/acceleration; CoP x, y; the support."""
    supports = fine_supports(result)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["time_s", "com_x_m", "com_y_m", "com_vx_mps", "com_vy_mps", "com_ax_mps2",
             "com_ay_mps2", "cop_x_m", "cop_y_m", "support"]
        )  # fmt: skip
        rows = zip(result.fine_times, result.fine_com, result.fine_cop, supports, strict=True)
        for t, s, z, sup in rows:
            support = "double" if len(sup) == 2 else _side(sup[0])
            w.writerow([f"{t:.4f}", *(f"{v:.9g}" for v in s.T.ravel()[[0, 3, 1, 4, 2, 5]]),
                        f"{z[0]:.9g}", f"{z[1]:.9g}", support])  # fmt: skip
    return path


def write_footsteps_csv(result: SimulationResult, path: Path) -> Path:
    """Per footstep: index, side, reference and actual position and yaw, touchdown time."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["index", "side", "ref_x_m", "ref_y_m", "ref_theta_rad", "x_m", "y_m", "theta_rad",
             "touchdown_s"]
        )  # fmt: skip
        for j in range(len(result.footsteps)):
            r, a = result.reference_positions[j], result.footsteps[j]
            w.writerow([j, _side(j), f"{r[0]:.9g}", f"{r[1]:.9g}", f"{result.reference_theta[j]:.9g}",
                        f"{a[0]:.9g}", f"{a[1]:.9g}", f"{result.theta[j]:.9g}",
                        f"{result.touchdown_times[j]:.4f}"])  # fmt: skip
    return path


def write_json(data: dict, path: Path) -> Path:
    """Write ``data`` as indented JSON (numpy values converted)."""

    def default(o: object) -> object:
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
        raise TypeError(type(o).__name__)

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(data, indent=2, default=default) + "\n")
    return Path(path)
