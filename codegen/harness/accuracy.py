"""How exactly H⁻¹ products can be formed on the worst-conditioned ticks (N = 60: cond(H) = 1e6,
|g| up to 1e6): for each tick of the recorded sequence (recorded by ``walkopt.analysis.bench.recording``, cached), the solution of
the KKT system of its final active set, refined in extended precision, against x computed as wqp
does (x_u = -H⁻¹g, λ from G_WW, x = x_u + H⁻¹ N_Wᵀ λ) with H⁻¹ b formed three ways: an explicit H⁻¹,
two triangular solves with L, and J (Jᵀ b) with J = L⁻ᵀ; qpOASES's solution beside them.

usage: PYTHONPATH=. python codegen/harness/accuracy.py [--horizon 60] [--cache DIR]
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np


def record(cache: Path, N: int) -> dict:
    """The closed-loop ticks of the paper's scenarios at horizon N (cached)."""
    path = cache / f"ticks-N{N}.npz"
    if not path.exists():
        from walkopt.analysis.bench.recording import record_ticks
        from walkopt.config import Params

        p = Params()
        rec = record_ticks(replace(p, gait=replace(p.gait, horizon=N)))
        f = rec.mpc.formulation
        landed = [t[4] for t in rec.ticks]
        np.savez(
            path,
            reference=rec.reference,
            sample=np.array([t[0] for t in rec.ticks]),
            com_x=np.array([t[1] for t in rec.ticks]),
            com_y=np.array([t[2] for t in rec.ticks]),
            swing=np.array([t[3] for t in rec.ticks]),
            n_landed=np.array([len(x) for x in landed]),
            landed=np.concatenate(landed),
            solutions=np.array(rec.solutions),
            H=np.array(rec.qps[0]["H"]),
            g=np.array([np.ravel(q["g"]) for q in rec.qps]),
            A=np.array([np.array(q["A"]) for q in rec.qps]),
            lba=np.array([np.ravel(q["lba"]) for q in rec.qps]),
            uba=np.array([np.ravel(q["uba"]) for q in rec.qps]),
            cop_rows=f.rows["cop"].stop,
            rows_per_sample=f.sole.n_rows,
        )
    return dict(np.load(path))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=int, default=60)
    ap.add_argument(
        "--cache", type=Path, default=Path(tempfile.gettempdir()) / "walkopt-bench-cache"
    )
    a = ap.parse_args()
    a.cache.mkdir(parents=True, exist_ok=True)
    d = record(a.cache, a.horizon)
    H = d["H"]
    n, ld = len(H), np.longdouble
    L = np.linalg.cholesky(H)
    J = np.linalg.inv(L).T
    Hinv = np.linalg.inv(H)
    ways = {
        "explicit H^-1": lambda b: Hinv @ b,
        "solves with L": lambda b: np.linalg.solve(L.T, np.linalg.solve(L, b)),
        "J (J' b)": lambda b: J @ (J.T @ b),
    }
    worst = dict.fromkeys([*ways, "qpOASES"], 0.0)
    for k in range(len(d["g"])):
        g, A, lb, ub, xq = d["g"][k], d["A"][k], d["lba"][k], d["uba"][k], d["solutions"][k]
        ax = A @ xq
        lo, up = np.abs(ax - lb) < 1e-9, np.abs(ax - ub) < 1e-9
        act = np.flatnonzero(lo | up)
        N, b = A[act], np.where(lo, lb, ub)[act]
        K = np.block([[H, N.T], [N, np.zeros((len(act), len(act)))]])
        rhs = np.concatenate([-g, b])
        sol = np.linalg.solve(K, rhs)
        for _ in range(4):  # iterative refinement with extended-precision residuals
            res = (rhs.astype(ld) - K.astype(ld) @ sol.astype(ld)).astype(float)
            sol = sol + np.linalg.solve(K, res)
        exact = sol[:n]
        for name, hinv in ways.items():
            xu = -hinv(g)
            M = np.column_stack([hinv(row) for row in N]) if len(act) else np.zeros((n, 0))
            lam = np.linalg.solve(N @ M, b - N @ xu) if len(act) else np.zeros(0)
            x = xu + hinv(N.T @ lam)
            worst[name] = max(worst[name], float(np.abs(x - exact).max()))
        worst["qpOASES"] = max(worst["qpOASES"], float(np.abs(xq - exact).max()))
    print(f"N = {a.horizon}, {len(d['g'])} ticks, cond(H) = {np.linalg.cond(H):.1e}; "
          "largest |x - x_KKT| over the ticks:")  # fmt: skip
    for name, e in worst.items():
        print(f"  {name:14s} {e:.1e}")


if __name__ == "__main__":
    main()
