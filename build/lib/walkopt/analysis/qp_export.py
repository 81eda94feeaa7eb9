"""Every tick's QP of a closed-loop run, with its solution and active set, in one ``.npz`` file,
so that anyone can compare solvers on our QPs without walkopt.

Arrays (K ticks, n variables, r rows): ``H`` (K, n, n), ``g`` (K, n), ``A`` (K, r, n), ``lba``,
``uba`` (K, r), ``lbx``, ``ubx`` (K, n) (no variable bounds: ±inf), ``x`` (K, n) the solution of the
configured solver, ``active`` (K, r) int8 (−1 at the lower bound, +1 at the upper, 0 inactive, to
1e-9 relative), ``sample`` (K,) the tick's sample index; ``solver`` and ``scenario`` as strings.
The QP is ``min 1/2 xᵀHx + gᵀx  s.t.  lba <= Ax <= uba, lbx <= x <= ubx``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from walkopt.config import Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.exceptions import ConfigError
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.scenarios import get_scenario, scenario_push


def active_set(Ax: np.ndarray, lba: np.ndarray, uba: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """(r,) int8: −1 where a row is at its lower bound, +1 at its upper bound, else 0."""
    scale = 1.0 + np.abs(Ax)
    out = np.zeros(Ax.shape, dtype=np.int8)
    out[np.isfinite(lba) & (Ax - lba <= tol * scale)] = -1
    out[np.isfinite(uba) & (uba - Ax <= tol * scale)] = 1
    return out


def export_qps(params: Params, scenario: str, path: Path) -> dict:
    """Run ``scenario`` with the linear MPC of ``params`` and write its QPs to ``path``."""
    if params.footsteps.mode == "nonlinear":
        raise ConfigError("footsteps.mode", "nonlinear", "adaptive | fixed (QPs of the linear MPC)")
    mpc = WalkingMPC(params)
    qps: list[dict] = []
    plans: list = []
    push = scenario_push(get_scenario(scenario), params)
    simulate(params, push, mpc=mpc, qp_log=qps, plan_log=plans)
    mat = {key: np.array([np.array(q[key]) for q in qps]) for key in ("H", "g", "A", "lba", "uba")}
    for key in ("g", "lba", "uba"):
        mat[key] = mat[key][..., 0]
    x = np.array([p.decision for p in plans])
    Ax = np.einsum("krn,kn->kr", mat["A"], x)
    active = np.array(
        [active_set(a, lo, up) for a, lo, up in zip(Ax, mat["lba"], mat["uba"], strict=True)]
    )
    n = x.shape[1]
    data = {
        **mat,
        "lbx": np.full((len(x), n), -np.inf),
        "ubx": np.full((len(x), n), np.inf),
        "x": x,
        "active": active,
        "sample": np.array([p.sample for p in plans]),
        "solver": np.array(mpc.solver.name),
        "scenario": np.array(scenario),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **data)
    return {"ticks": len(x), "variables": n, "rows": mat["A"].shape[1], "path": str(path)}
