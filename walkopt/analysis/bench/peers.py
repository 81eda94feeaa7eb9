"""quadprog (Goldfarb-Idnani, dense) on the recorded QPs, through its Python API: it has no C API
of its own to call and no workspace to keep, so its Python call is its best mode. DAQP is timed from
its C API with a kept workspace in :mod:`walkopt.analysis.bench.c_mpc` (its Python call rebuilds
the workspace and factorises H every time: 84 % of its time there is setup, not a fair peer)."""

from __future__ import annotations

import time

import numpy as np

from walkopt.analysis.bench.recording import Recording


def run_python_peers(recording: Recording) -> dict:
    """Wall time per QP of ``quadprog.solve_qp`` [µs]: median, p99, max."""
    import quadprog  # dev extra: imported here so that the rest of the benchmark runs without it

    big = 1e30
    times = []
    for qp in recording.qps:
        H = np.array(qp["H"])
        g = np.array(qp["g"]).ravel()
        A = np.array(qp["A"])
        lb = np.clip(np.array(qp["lba"]).ravel(), -big, big)
        ub = np.clip(np.array(qp["uba"]).ravel(), -big, big)
        C = np.vstack([A, -A]).T
        b = np.concatenate([lb, -ub])
        keep = np.abs(b) < big
        t0 = time.perf_counter()
        quadprog.solve_qp(H, -g, C[:, keep], b[keep], 0)
        times.append(time.perf_counter() - t0)
    a = np.array(times) * 1e6
    return {"quadprog (python call)": {"median_us": float(np.median(a)),
                                       "p99_us": float(np.percentile(a, 99)),
                                       "max_us": float(a.max())}}  # fmt: skip
