"""Figures of a run: the top view of the paper's Fig. 1-3 and x/y time series with CoP bounds;
the contrast of two runs (footprints overlaid, yaw per step, CoP margin over time).

Legends sit outside the axes (below the figure), never over the data; titles say what happened
(walked, recovered from the push, fell at t).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from walkopt.geometry.sole import Sole  # noqa: E402
from walkopt.simulation.closed_loop import SimulationResult  # noqa: E402
from walkopt.simulation.metrics import fine_supports, sole_distances  # noqa: E402


def _shrunk_vertices(sole: Sole, margin: float, position: np.ndarray, theta: float) -> np.ndarray:
    """Vertices of the sole shrunk by ``margin`` (intersection of consecutive shifted edges)."""
    b = sole.shrunk(margin)
    n = sole.normals
    verts = []
    for e in range(len(b)):
        f = (e - 1) % len(b)
        verts.append(np.linalg.solve(np.array([n[f], n[e]]), np.array([b[f], b[e]])))
    c, s = math.cos(theta), math.sin(theta)
    return position + np.array(verts) @ np.array([[c, -s], [s, c]]).T


def draw_top_view(ax: plt.Axes, result: SimulationResult, title: str = "") -> None:
    """Footprints (true sole, margin, reference), CoM, CoP, swing foot path and the push arrow."""
    p = result.params
    sole = Sole.from_robot(p.robot)
    n = len(result.footsteps)
    for j in range(n):
        ref = result.reference_positions[j]
        ax.add_patch(
            PolygonPatch(
                sole.world_vertices(ref, result.reference_theta[j]),
                fill=False,
                ec="tab:blue",
                ls=":",
                lw=0.8,
                label="reference footprint" if j == 0 else None,
            )
        )
        ax.add_patch(
            PolygonPatch(
                sole.world_vertices(result.footsteps[j], result.theta[j]),
                fill=False,
                ec="k",
                lw=1.0,
                label="footprint" if j == 0 else None,
            )
        )
        ax.add_patch(
            PolygonPatch(
                _shrunk_vertices(sole, p.robot.safety_margin, result.footsteps[j], result.theta[j]),
                fill=False,
                ec="0.5",
                ls="--",
                lw=0.6,
                label="safety margin" if j == 0 else None,
            )
        )
    ax.plot(*result.fine_swing.T, color="0.7", lw=0.8, label="swing foot")
    ax.plot(*result.fine_com[:, 0, :].T, color="tab:red", lw=1.5, label="CoM")
    ax.plot(*result.fine_cop.T, color="k", lw=0.8, label="CoP")
    if result.push is not None:
        k = int(np.searchsorted(result.fine_times, result.push.time))
        k = min(k, len(result.fine_com) - 1)
        base = result.fine_com[k, 0, :]
        d = result.push.dv / max(result.push.magnitude, 1e-9) * 0.15
        ax.annotate(
            "",
            xy=base + d,
            xytext=base,
            arrowprops={"arrowstyle": "->", "color": "tab:orange", "lw": 2},
        )
        ax.plot([], [], color="tab:orange", lw=2, label=f"push {result.push.magnitude:.3f} m/s")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.autoscale_view()
    ax.grid(alpha=0.3)


def support_bounds(result: SimulationResult) -> np.ndarray:
    """(F, 2, 2) [min, max] of the true support along x and y at each fine time [m]."""
    sole = Sole.from_robot(result.params.robot)
    supports = fine_supports(result)
    out = np.empty((len(supports), 2, 2))
    for i, key in enumerate(supports):
        verts = np.vstack([sole.world_vertices(result.footsteps[j], result.theta[j]) for j in key])
        out[i, :, 0], out[i, :, 1] = verts.min(axis=0), verts.max(axis=0)
    return out


def plot_top_view(result: SimulationResult, path: Path, title: str = "") -> Path:
    """Write the top view of one run to ``path`` (PNG)."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    draw_top_view(ax, result, title)
    _legend_below(fig, ax)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_time_series(result: SimulationResult, path: Path, title: str = "") -> Path:
    """Write CoM and CoP along x and y over time, with the support's bounds, to ``path``."""
    bounds = support_bounds(result)
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for a, (ax, name) in enumerate(zip(axes, "xy", strict=True)):
        ax.fill_between(
            result.fine_times,
            bounds[:, a, 0],
            bounds[:, a, 1],
            color="tab:blue",
            alpha=0.15,
            label="support (true sole / hull)",
        )
        ax.plot(result.fine_times, result.fine_com[:, 0, a], color="tab:red", label="CoM")
        ax.plot(result.fine_times, result.fine_cop[:, a], color="k", lw=0.8, label="CoP")
        if result.push is not None:
            ax.axvline(result.push.time, color="tab:orange", ls="--", label="push")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    axes[1].set_xlabel("time [s]")
    _legend_below(fig, axes[0])
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_comparison(
    results: dict[str, SimulationResult], path: Path, title: str = "", side_by_side: bool = False
) -> Path:
    """Top views of several runs (e.g. fixed vs adaptive), stacked or side by side, same axes."""
    n = len(results)
    if side_by_side:
        fig, axes = plt.subplots(1, n, figsize=(6.5 * n, 6.5), sharex=True, sharey=True)
    else:
        fig, axes = plt.subplots(n, 1, figsize=(10, 3.6 * n), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, (name, r) in zip(axes, results.items(), strict=True):
        draw_top_view(ax, r, f"{name} — {outcome(r)}")
        ax.tick_params(labelbottom=True)  # every panel keeps its x tick labels
    fig.suptitle(title)
    _legend_below(fig, axes[0])
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def outcome(result: SimulationResult) -> str:
    """What happened: ``walked`` (no push), ``recovered from the push``, ``fell at 4.10 s``."""
    s = result.summary
    if s.get("fell"):
        t = s.get("fall_time_s")
        return f"fell at {t:.2f} s" if t is not None else "fell"
    return "walked" if result.push is None else "recovered from the push"


def _legend_below(fig: plt.Figure, ax: plt.Axes, ncol: int = 5) -> None:
    """The legend of ``ax``'s labelled artists below the axes, outside the data."""
    handles, labels = ax.get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)


CONTRAST_COLORS = ("tab:orange", "tab:green", "tab:blue", "tab:purple")


def cop_margin(result: SimulationResult) -> np.ndarray:
    """(F,) distance of the CoP inside the true support polygon [m] (negative: outside)."""
    return -sole_distances(result)


def plot_contrast(results: dict[str, SimulationResult], path: Path, title: str = "") -> Path:
    """Two (or more) runs of one scenario: footprints overlaid (top view), the yaw of every
    footstep against the planned one, and the CoP margin over time; outcomes in the titles."""
    fig = plt.figure(figsize=(11, 7.5))
    grid = fig.add_gridspec(2, 2, height_ratios=(1.15, 1))
    top = fig.add_subplot(grid[0, :])
    yaw_ax = fig.add_subplot(grid[1, 0])
    margin_ax = fig.add_subplot(grid[1, 1])
    first = next(iter(results.values()))
    sole = Sole.from_robot(first.params.robot)
    for j, (p, th) in enumerate(zip(first.reference_positions, first.reference_theta, strict=True)):
        top.add_patch(
            PolygonPatch(
                sole.world_vertices(p, th),
                fill=False,
                ec="0.6",
                ls=":",
                lw=0.8,
                label="planned footprint" if j == 0 else None,
            )
        )
    for (name, r), color in zip(results.items(), CONTRAST_COLORS, strict=False):
        label = f"{name}: {outcome(r)}"
        for j, (p, th) in enumerate(zip(r.footsteps, r.theta, strict=True)):
            top.add_patch(
                PolygonPatch(
                    sole.world_vertices(p, th),
                    fill=True,
                    fc=color,
                    alpha=0.25,
                    ec=color,
                    lw=1.2,
                    label=f"{name} footprints" if j == 0 else None,
                )
            )
        top.plot(*r.fine_com[:, 0, :].T, color=color, lw=1.6, label=f"{name} CoM")
        steps = np.arange(len(r.theta))
        n = min(len(r.theta), len(r.reference_theta))
        yaw_ax.plot(steps[:n], r.theta[:n] - r.reference_theta[:n], "o-", color=color, label=label)
        margin_ax.plot(r.fine_times, cop_margin(r) * 1e3, color=color, lw=1.0)
        if r.summary.get("fell") and r.summary.get("fall_time_s") is not None:
            margin_ax.axvline(r.summary["fall_time_s"], color=color, ls=":", lw=1.2)
    if first.push is not None:
        for ax in (yaw_ax,):
            ax.axhline(0, color="0.5", lw=0.6)
        margin_ax.axvline(first.push.time, color="gold", lw=2, label="push")
        k = min(int(np.searchsorted(first.fine_times, first.push.time)), len(first.fine_com) - 1)
        base = first.fine_com[k, 0, :]
        d = first.push.dv / max(first.push.magnitude, 1e-9) * 0.25
        top.annotate(
            "",
            xy=base + d,
            xytext=base,
            arrowprops={"arrowstyle": "->", "color": "gold", "lw": 2.5},
        )
    margin_ax.axhline(first.params.robot.safety_margin * 1e3, color="0.4", ls="--", lw=0.8)
    margin_ax.axhline(0, color="k", lw=0.8)
    top.set_aspect("equal")
    top.autoscale_view()
    feet = np.vstack([r.footsteps for r in results.values()])
    lo, hi = feet.min(axis=0) - 0.35, feet.max(axis=0) + 0.35  # a diverging CoM is cut off
    top.set_xlim(lo[0], hi[0])
    top.set_ylim(lo[1], hi[1])
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.grid(alpha=0.3)
    top.set_title(title or " vs ".join(f"{n}: {outcome(r)}" for n, r in results.items()))
    yaw_ax.set_xlabel("footstep")
    yaw_ax.set_ylabel("yaw - planned yaw [rad]")
    yaw_ax.set_title("orientation used beyond the plan")
    yaw_ax.grid(alpha=0.3)
    margin_ax.set_xlabel("time [s]")
    margin_ax.set_ylabel("CoP inside the support [mm]")
    margin_ax.set_title("CoP margin (dashed: safety margin; dotted: fall)")
    margin_ax.grid(alpha=0.3)
    handles, labels = top.get_legend_handles_labels()
    h2, l2 = yaw_ax.get_legend_handles_labels()
    h3, l3 = margin_ax.get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.legend(
        handles + h2 + h3, labels + l2 + l3, loc="lower center", ncol=4, fontsize=8, frameon=False
    )
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
