"""Figures of a run: the top view of the paper's Fig. 1-3 and x/y time series with CoP bounds."""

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
from walkopt.simulation.metrics import fine_supports  # noqa: E402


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
    ax.legend(loc="upper left", fontsize=7, ncol=4)
    fig.tight_layout()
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
    axes[0].legend(loc="upper left", fontsize=7, ncol=4)
    axes[1].set_xlabel("time [s]")
    fig.tight_layout()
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
        fell = r.summary.get("fell")
        status = (
            ""
            if fell is None
            else (f" — fell ({r.summary['fall_reason']})" if fell else " — recovered")
        )
        draw_top_view(ax, r, f"{name}{status}")
    axes[0].legend(loc="upper left", fontsize=7, ncol=4)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
