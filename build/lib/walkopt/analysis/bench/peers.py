"""Other solvers on the recorded QPs: DAQP and quadprog."""

from __future__ import annotations

import time

import numpy as np

from walkopt.analysis.bench.recording import Recording


def run_python_peers(recording: Recording) -> dict:
    """DAQP 0.11 (its Python package) and quadprog on the same QPs.

    DAQP is timed two ways: the wall time of the Python call, and its own C-level time
    (``setup_time + solve_time`` from its ``info``: no Python, the fair figure beside our C loop);
    cold, and warm-started from the previous tick's active set shifted by one sample (``sense``).
    quadprog: wall time of the Python call (it reports no internal time).
    """
    import daqp  # dev extra: imported here so that the rest of the benchmark runs without it
    import quadprog

    f = recording.mpc.formulation
    rows_per_sample, cop_rows = f.sole.n_rows, f.rows["cop"].stop
    big = 1e30
    names = (
        "daqp cold (python call)",
        "daqp cold (C time)",
        "daqp warm shifted (C time)",
        "quadprog (python call)",
    )
    times: dict[str, list[float]] = {n: [] for n in names}
    sense_prev = None
    for qp in recording.qps:
        H = np.array(qp["H"])
        g = np.array(qp["g"]).ravel()
        A = np.array(qp["A"])
        lb = np.clip(np.array(qp["lba"]).ravel(), -big, big)
        ub = np.clip(np.array(qp["uba"]).ravel(), -big, big)
        t0 = time.perf_counter()
        _, _, _, info = daqp.solve(H, g, A, ub, lb)
        times["daqp cold (python call)"].append(time.perf_counter() - t0)
        times["daqp cold (C time)"].append(info["setup_time"] + info["solve_time"])
        sense = np.zeros(len(lb), dtype=np.int32)
        if sense_prev is not None:  # the CoP rows one sample earlier, the other rows as they were
            sense[: cop_rows - rows_per_sample] = sense_prev[rows_per_sample:cop_rows]
            sense[cop_rows:] = sense_prev[cop_rows:]
        _, _, _, info = daqp.solve(H, g, A, ub, lb, sense)
        times["daqp warm shifted (C time)"].append(info["setup_time"] + info["solve_time"])
        lam = np.asarray(info["lam"])[-len(lb) :]
        sense_prev = np.where(lam > 0, 1, np.where(lam < 0, 3, 0)).astype(
            np.int32
        )  # 3: active lower
        C = np.vstack([A, -A]).T
        b = np.concatenate([lb, -ub])
        keep = np.abs(b) < big
        t0 = time.perf_counter()
        quadprog.solve_qp(H, -g, C[:, keep], b[keep], 0)
        times["quadprog (python call)"].append(time.perf_counter() - t0)
    out = {}
    for name, t in times.items():
        a = np.array(t) * 1e6
        out[name] = {
            "median_us": float(np.median(a)),
            "p99_us": float(np.percentile(a, 99)),
            "max_us": float(a.max()),
        }
    return out
