"""What a run is judged by: footstep deviations, CoP violations, recovery, falls, solve times.

Signed distances follow :func:`walkopt.geometry.signed_distance`: negative inside a polygon.
- At the samples the CoP is checked against the polygon the QP used (sole shrunk by the margin;
  the start/stop double-support polygon around the midpoint of the feet).
- On the fine grid it is checked against the *true* support: the sole in single support, the convex
  hull of both soles in double support.
A fall is the first of: a solver failure; the CoM farther than ``fall_distance`` from the feet; the
true CoP outside the true support; the CoM farther than ``return_tolerance`` from the unperturbed run
``return_after_steps`` steps after the push (the gait did not return to the nominal one).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walkopt.geometry.sole import Sole, convex_hull, rotation, signed_distances
from walkopt.simulation.closed_loop import SimulationResult

RECOVERED_M = 0.01  # a step within 1 cm of its reference counts as back on the reference
SOLE_TOLERANCE_M = 1e-9


@dataclass(frozen=True)
class FallReport:
    """Attributes: fell; reason (solver_failure | com_diverged | cop_outside_sole | not_recovered);
    time_s of the event; detail, a sentence."""

    fell: bool
    reason: str | None
    time_s: float | None
    detail: str


def margin_distances(result: SimulationResult) -> np.ndarray:
    """(K,) signed distance of the CoP at each tick k >= 1 to the QP's (shrunk) polygon [m]."""
    p = result.params
    timing, sole = result.timing, Sole.from_robot(p.robot)
    offsets = sole.shrunk(p.robot.safety_margin)
    out = []
    for k in range(1, len(result.states)):
        support = [j for j in timing.support(k).footsteps if j < len(result.footsteps)]
        if not support:
            continue
        theta = result.theta[support[0]]
        centre = result.footsteps[support].mean(axis=0)
        b = offsets.copy()
        if len(support) == 2:
            v = rotation(theta).T @ (result.footsteps[support[1]] - result.footsteps[support[0]])
            b = b + sole.double_support_extension(v)
        z = result.states[k][0] - p.robot.com_height / p.robot.gravity * result.states[k][2]
        normals = sole.normals @ rotation(theta).T
        out.append(np.max(normals @ (z - centre) - b))
    return np.array(out)


def fine_supports(result: SimulationResult) -> list[tuple[int, ...]]:
    """(F,) the footsteps supporting the robot at each fine time: the sample's support at a
    sample time, the interval's (both feet in a double support) between samples."""
    timing = result.timing
    T, n = timing.T, len(result.footsteps)
    out = []
    for t in result.fine_times:
        s = int(math.floor(t / T + 1e-9))
        on_sample = abs(t - s * T) < 1e-9
        support = (timing.support(s) if on_sample else timing.interval_support(s)).footsteps
        out.append(tuple(j for j in support if j < n))
    return out


def sole_distances(result: SimulationResult) -> np.ndarray:
    """(F,) signed distance of the true CoP on the fine grid to the true support polygon [m]."""
    sole = Sole.from_robot(result.params.robot)
    supports = fine_supports(result)
    out = np.empty(len(supports))
    groups: dict[tuple[int, ...], list[int]] = {}
    for i, key in enumerate(supports):
        groups.setdefault(key, []).append(i)
    for key, idx in groups.items():
        verts = np.vstack([sole.world_vertices(result.footsteps[j], result.theta[j]) for j in key])
        out[idx] = signed_distances(result.fine_cop[idx], convex_hull(verts))
    return out


def swing_speed_excess(result: SimulationResult) -> float:
    """Largest excess [m/s] of the swing foot's speed over (30)'s limit on the fine grid, forward
    and lateral in the frame of the footstep it goes to (<= 0: (30) held by every swing)."""
    v_max = np.asarray(result.params.robot.max_swing_speed)
    dt = np.diff(result.fine_times)
    step = result.fine_swing_step
    same = (step[1:] == step[:-1]) & (dt > 0)
    theta = np.concatenate([result.theta, result.reference_theta[len(result.theta) :]])
    worst = -float(v_max.max())
    for i in np.nonzero(same)[0]:
        j = int(step[i])
        yaw = theta[j] if j < len(theta) else theta[-1]
        v = rotation(yaw).T @ (result.fine_swing[i + 1] - result.fine_swing[i]) / dt[i]
        worst = max(worst, float(np.max(np.abs(v) - v_max)))
    return worst


def footstep_deviations(result: SimulationResult) -> np.ndarray:
    """(n,) distance of each landed footstep to its reference [m] (0 for F_0, F_1)."""
    ref = result.reference_positions[: len(result.footsteps)]
    return np.linalg.norm(result.footsteps - ref, axis=1)


def inward_deviations(result: SimulationResult) -> np.ndarray:
    """(n,) lateral deviation of each footstep toward the other foot, in its own frame [m]."""
    n = len(result.footsteps)
    out = np.zeros(n)
    for j in range(n):
        d = rotation(result.reference_theta[j]).T @ (
            result.footsteps[j] - result.reference_positions[j]
        )
        side = 1.0 if j % 2 else -1.0
        out[j] = -side * d[1]
    return out


def judge_fall(
    result: SimulationResult, unperturbed: SimulationResult | None, sole_d: np.ndarray
) -> FallReport:
    """The first fall event in time, or ``fell = False``."""
    p = result.params
    events: list[tuple[float, str, str]] = []
    if result.failure is not None:
        events.append((result.failure[0], "solver_failure", f"QP solver: {result.failure[1]}"))
    if result.diverged is not None:
        events.append(
            (result.diverged, "com_diverged", f"CoM > {p.simulation.fall_distance} m from the feet")
        )
    outside = np.nonzero(sole_d > SOLE_TOLERANCE_M)[0]
    if len(outside):
        i = outside[0]
        events.append(
            (
                float(result.fine_times[i]),
                "cop_outside_sole",
                f"true CoP {sole_d[i] * 1000:.1f} mm outside the support",
            )
        )
    if unperturbed is not None and result.push is not None:
        timing = result.timing
        t_check = result.push.time + p.simulation.return_after_steps * timing.n_cycle * timing.T
        k = min(int(round(t_check / timing.T)), len(unperturbed.states) - 1)
        if k < len(result.states):
            gap = np.linalg.norm(result.states[k][0] - unperturbed.states[k][0])
            if gap > p.simulation.return_tolerance:
                events.append(
                    (k * timing.T, "not_recovered", f"CoM {gap:.3f} m off the unperturbed run")
                )
    if not events:
        return FallReport(False, None, None, "walked to the end")
    t, reason, detail = min(events)
    return FallReport(True, reason, t, detail)


def summarize(result: SimulationResult, unperturbed: SimulationResult | None = None) -> dict:
    """The JSON summary of a run (keys documented in the README)."""
    p = result.params
    timing = result.timing
    sole_d = sole_distances(result)
    margin_d = margin_distances(result)
    fall = judge_fall(result, unperturbed, sole_d)
    dev = footstep_deviations(result)
    walk = dev[2:] if len(dev) > 2 else np.zeros(1)
    inward = inward_deviations(result)[2:]
    out: dict = {
        "fell": fall.fell,
        "fall_reason": fall.reason,
        "fall_time_s": fall.time_s,
        "fall_detail": fall.detail,
        "footsteps_mode": p.footsteps.mode,
        "max_footstep_deviation_m": float(walk.max()),
        "mean_inward_deviation_m": float(inward.mean()) if len(inward) else 0.0,
        "first_recovery_step_deviation_m": None,
        "first_recovery_step_index": None,
        "first_recovery_step_lateral_bound_m": None,
        "steps_to_recover": None,
        "cop_margin_violation_max_m": float(margin_d.max()) if len(margin_d) else None,
        "cop_sole_violation_max_m": float(sole_d.max()) if len(sole_d) else None,
        "solve_time_median_s": float(np.median(result.solve_times))
        if len(result.solve_times)
        else None,
        "solve_time_p99_s": float(np.percentile(result.solve_times, 99))
        if len(result.solve_times)
        else None,
        "ticks": result.ticks,
        "push_dv_mps": result.push.dv.tolist() if result.push else None,
        "push_time_s": result.push.time if result.push else None,
    }
    if result.push is not None:
        after = [j for j in range(2, len(dev)) if result.touchdown_times[j] > result.push.time]
        if after:
            j0 = after[0]
            out["first_recovery_step_index"] = j0
            out["first_recovery_step_deviation_m"] = float(dev[j0])
            remaining = result.touchdown_times[j0] - result.push.time
            out["first_recovery_step_lateral_bound_m"] = float(
                min(remaining, p.gait.single_support) * p.robot.max_swing_speed[1]
            )
            off = [n for n, j in enumerate(after, start=1) if dev[j] > RECOVERED_M]
            out["steps_to_recover"] = (off[-1] + 1) if off else 0
            if off and off[-1] == len(after):
                out["steps_to_recover"] = None  # never back within 1 cm before the run ended
    out["touchdown_steps"] = int(timing.n_footsteps)
    return out
