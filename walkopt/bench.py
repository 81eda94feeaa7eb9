"""Benchmark: every QP backend on the same closed-loop QP sequence, and the full tick time.

The sequence is every tick of the paper's three scenarios with adaptive footsteps (pushes
included). Each backend solves each QP cold, from Python through CasADi; times are wall clock per
solve. Machines drift, so only ratios measured in the same run are meaningful.
"""

from __future__ import annotations

import platform
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from walkopt.config import SOLVERS, Params
from walkopt.mpc import WalkingMPC
from walkopt.scenarios import PAPER_SCENARIOS, TURN_SCENARIOS, get_scenario, scenario_push
from walkopt.simulation.closed_loop import simulate
from walkopt.solvers import QPSolver


@dataclass(frozen=True)
class Recording:
    """Every tick of the paper's three scenarios in closed loop (adaptive footsteps, CasADi path).

    Attributes:
        mpc: the MPC that ran them.
        reference: (n, 3) reference footsteps (x, y, yaw), padding included.
        ticks: per tick, the C MPC's inputs (sample, CoM x (3,), CoM y (3,), swing (2,),
            landed footsteps (c + 1, 3)).
        solutions: per tick, the decision vector u (n_variables,).
        qps: per tick, the QP data (H, g, A, lba, uba).
        tick_times: per tick, the full Python tick time [s].
    """

    mpc: WalkingMPC
    reference: np.ndarray
    ticks: list[tuple]
    solutions: list[np.ndarray]
    qps: list[dict]
    tick_times: list[float]


def record_ticks(params: Params) -> Recording:
    """Run the paper's three scenarios once and keep every tick (the benchmarks' QP sequence)."""
    mpc = WalkingMPC(params)
    ticks, solutions, qps, times = [], [], [], []
    n_sub = round(params.gait.sampling_period / params.simulation.fine_step)
    for name in PAPER_SCENARIOS:
        plans: list = []
        push = scenario_push(get_scenario(name), params)
        r = simulate(params, push, mpc=mpc, qp_log=qps, plan_log=plans)
        times += r.solve_times.tolist()
        for k in range(r.ticks):
            c = mpc.timing.known(k)
            landed = np.column_stack([r.footsteps[: c + 1], r.theta[: c + 1]])
            swing = r.fine_swing[min(k * n_sub, len(r.fine_swing) - 1)]
            ticks.append((k, r.states[k][:, 0], r.states[k][:, 1], swing, landed))
            solutions.append(plans[k].decision)
    reference = np.column_stack([mpc.reference.positions, mpc.reference.theta])
    return Recording(mpc, reference, ticks, solutions, qps, times)


def run_bench(
    params: Params | None = None,
    repeats: int = 3,
    progress: Callable[[str], None] = print,
    recording: Recording | None = None,
) -> dict:
    """Time each backend ``repeats`` times over the sequence; best of the repeats per QP."""
    recording = recording or record_ticks(params or Params())
    qps, ticks = recording.qps, recording.tick_times
    f = recording.mpc.formulation
    reference = None
    rows = {}
    for name in SOLVERS:
        solver = QPSolver(name, f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
        best = np.full(len(qps), np.inf)
        xs, failures = [], 0
        for rep in range(repeats):
            for i, qp in enumerate(qps):
                r = solver.solve(qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
                best[i] = min(best[i], r.solve_time_s)
                if rep == 0:
                    xs.append(r.x)
                    failures += not r.success
        xs = np.array(xs)
        if reference is None:
            reference = xs
        rows[name] = {
            "median_us": float(np.median(best) * 1e6),
            "p99_us": float(np.percentile(best, 99) * 1e6),
            "failures": failures,
            "max_diff_to_qpoases": float(np.nanmax(np.abs(xs - reference))),
        }
        progress(
            f"  {name:8s} median {rows[name]['median_us']:8.1f} us  p99 {rows[name]['p99_us']:8.1f} us"
        )
    fastest = min(r["median_us"] for r in rows.values())
    for r in rows.values():
        r["ratio_to_fastest"] = r["median_us"] / fastest
        r["ratio_to_qpoases"] = r["median_us"] / rows["qpoases"]["median_us"]
    return {
        "qps": len(qps),
        "variables": f.n_variables,
        "rows": int(qps[0]["A"].shape[0]),
        "solvers": rows,
        "tick_median_us": float(np.median(ticks) * 1e6),
        "tick_p99_us": float(np.percentile(ticks, 99) * 1e6),
        "machine": f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}",
    }


def run_nonlinear_bench(progress: Callable[[str], None] = print) -> dict:
    """Per-tick wall time (schedule + NLP solve + plan) of the nonlinear MPC's SQP and ipopt in
    closed loop on the turning scenarios, N = 15."""
    from walkopt.runner import run_scenario
    from walkopt.scenarios import load_scenario_params

    rows: dict = {}
    for solver in ("sqp", "ipopt"):
        times: list[float] = []
        for name in TURN_SCENARIOS:
            p = load_scenario_params(
                name, overrides=["footsteps.mode=nonlinear", f"nonlinear.solver={solver}"]
            )
            r = run_scenario(p, name)
            times += r.solve_times.tolist()
        t = np.array(times)
        rows[solver] = {
            "ticks": len(t),
            "median_ms": float(np.median(t) * 1e3),
            "p99_ms": float(np.percentile(t, 99) * 1e3),
            "max_ms": float(t.max() * 1e3),
        }
        progress(
            f"  nonlinear {solver:5s} median {rows[solver]['median_ms']:.2f} ms  p99 {rows[solver]['p99_ms']:.2f} ms"
        )
    rows["ipopt_over_sqp"] = rows["ipopt"]["median_ms"] / rows["sqp"]["median_ms"]
    return rows


def nonlinear_table(rows: dict) -> str:
    """Markdown table of :func:`run_nonlinear_bench`."""
    lines = [
        "| nonlinear solver | ticks | median [ms] | p99 [ms] | max [ms] |",
        "|---|---|---|---|---|",
    ]
    for name in ("sqp", "ipopt"):
        r = rows[name]
        lines.append(
            f"| {name} | {r['ticks']} | {r['median_ms']:.2f} | {r['p99_ms']:.2f} | {r['max_ms']:.2f} |"
        )
    lines.append(f"\nipopt / SQP (median): {rows['ipopt_over_sqp']:.1f}x")
    return "\n".join(lines) + "\n"


def bench_table(result: dict) -> str:
    """Markdown table of :func:`run_bench`."""
    lines = [
        f"{result['qps']} closed-loop QPs ({result['variables']} variables, {result['rows']} rows); "
        f"full tick (schedule + QP assembly + qpOASES + plan) median {result['tick_median_us']:.0f} us, "
        f"p99 {result['tick_p99_us']:.0f} us.",
        "",
        "| solver | median [us] | p99 [us] | x median/fastest | x median/qpOASES | failures | max diff to qpOASES |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in result["solvers"].items():
        lines.append(
            f"| {name} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['ratio_to_fastest']:.2f} | "
            f"{r['ratio_to_qpoases']:.2f} | {r['failures']} | {r['max_diff_to_qpoases']:.1e} |"
        )
    return "\n".join(lines) + "\n"


def _write_ticks(path: Path, reference: np.ndarray, ticks: list[tuple]) -> None:
    parts = [
        np.array([len(reference), len(ticks)], dtype=np.int32).tobytes(),
        reference.astype(float).tobytes(),
    ]
    for k, x, y, swing, landed in ticks:
        parts.append(np.array([k, len(landed)], dtype=np.int32).tobytes())
        parts.append(np.concatenate([x, y, swing, landed.ravel()]).astype(float).tobytes())
    path.write_bytes(b"".join(parts))


def run_c_bench(
    params: Params | None = None,
    horizons: tuple[int, ...] = (15, 30, 60, 100),
    repeats: int = 20,
    flags: str = "-std=c99 -O2",
    progress: Callable[[str], None] = print,
) -> dict:
    """The generated C MPC timed in a C loop (assembly + solve per tick) on the paper's three
    scenarios, for each horizon N; N = 15 is checked against the CasADi solutions."""
    import subprocess

    from walkopt.cmpc import build
    from walkopt.codegen import ROOT

    params = params or Params()
    rows = {}
    for N in horizons:
        p = replace(params, gait=replace(params.gait, horizon=N))
        progress(f"  C MPC, N = {N}: generating and compiling ...")
        lib = build(p, flags=flags + " -Wall -Wextra -pedantic")
        directory = lib.parent
        exe = directory / "bench_lmpc"
        subprocess.run(["cc", *flags.split(), f"-I{directory}", f"-I{ROOT / 'harness'}", str(ROOT / "harness" / "bench_lmpc.c"),
                        *(str(directory / f) for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")),
                        "-o", str(exe), "-lm"], check=True, capture_output=True)  # fmt: skip
        rec = record_ticks(p)
        reference, ticks, solutions = rec.reference, rec.ticks, rec.solutions
        with tempfile.TemporaryDirectory() as tmp:
            inp, outp = Path(tmp) / "ticks.bin", Path(tmp) / "out.bin"
            _write_ticks(inp, reference, ticks)
            r = subprocess.run(
                [str(exe), str(inp), str(repeats), str(outp)],
                capture_output=True,
                text=True,
                check=True,
            )
            nv = len(solutions[0])
            rec = np.frombuffer(
                outp.read_bytes(), dtype=np.dtype([("s", np.int32), ("u", np.float64, (nv,))])
            )
        stats = dict(zip(r.stdout.split()[::2], map(float, r.stdout.split()[1::2]), strict=True))
        rows[N] = {
            "ticks": len(ticks),
            "median_us": stats["median_ns"] / 1e3,
            "p99_us": stats["p99_ns"] / 1e3,
            "max_us": stats["max_ns"] / 1e3,
            "failures": int((rec["s"] != 0).sum()),
            "max_diff_to_casadi": float(np.abs(rec["u"] - np.array(solutions)).max()),
        }
        progress(
            f"  C MPC, N = {N}: median {rows[N]['median_us']:.1f} us, p99 {rows[N]['p99_us']:.1f} us"
        )
    return {"horizons": rows, "flags": flags}


def run_python_peers(recording: Recording) -> dict:
    """DAQP 0.11 (its Python package) and quadprog on the same QPs.

    DAQP is timed two ways: the wall time of the Python call, and its own C-level time
    (``setup_time + solve_time`` from its ``info``: no Python, the fair figure beside our C loop);
    cold, and warm-started from the previous tick's active set shifted by one sample (``sense``).
    quadprog: wall time of the Python call (it reports no internal time).
    """
    import daqp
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


def c_table(c: dict, peers: dict) -> str:
    """Markdown: our C loop per horizon, and each peer's time as a ratio of ours at N = 15."""
    lines = ["| generated C MPC (C loop, assembly + solve) | ticks | median [us] | p99 [us] | max [us] | failures | max diff to CasADi |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for N, r in c["horizons"].items():
        lines.append(f"| N = {N} | {r['ticks']} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['max_us']:.1f} | "
                     f"{r['failures']} | {r['max_diff_to_casadi']:.1e} |")  # fmt: skip
    ours = c["horizons"].get(15) or next(iter(c["horizons"].values()))
    lines += ["", "| peer (same QPs, N = 15) | median [us] | p99 [us] | median / ours | p99 / ours |",
              "|---|---|---|---|---|"]  # fmt: skip
    for name, r in peers.items():
        lines.append(f"| {name} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['median_us'] / ours['median_us']:.2f} | "
                     f"{r['p99_us'] / ours['p99_us']:.2f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def plot_horizons(c: dict, path: Path) -> Path:
    """Median and p99 per tick of the C MPC against the horizon N."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    Ns = sorted(c["horizons"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label in (("median_us", "median"), ("p99_us", "p99"), ("max_us", "max")):
        ax.plot(Ns, [c["horizons"][n][key] for n in Ns], marker="o", label=label)
    ax.set_xlabel("horizon N [samples]")
    ax.set_ylabel("time per tick [us]")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title("generated C MPC: assembly + solve per tick")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
