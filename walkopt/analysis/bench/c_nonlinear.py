"""The generated nonlinear C MPC (θ free) per tick, in both modes, on the turning scenarios.

For each turning scenario the nonlinear C MPC is generated and run in closed loop once per mode
(``converged`` SQP and ``rti``, real-time iteration) through :class:`CNonlinearMPC`; each mode's
own tick sequence is recorded. Then, in each of ``rounds`` rounds (the order alternating),
``bench_nmpc`` (``codegen/harness/bench_nmpc.c``) replays every sequence in C, on one pinned core,
timing ``walkopt_nmpc_step`` per tick (parameters, NLP functions, SQP) as the best of
``repeats`` replays, workspace and warm start carried from tick to tick. Per mode the ticks of the
three scenarios are pooled; figures are medians over rounds. The replayed solutions are checked
against the closed loop's, and the closed-loop difference of RTI from converged is reported.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from walkopt.codegen.generator import ROOT
from walkopt.codegen.nonlinear import generate_nonlinear
from walkopt.config import Params
from walkopt.controllers.c_nonlinear import CNonlinearMPC
from walkopt.exceptions import ConfigError, WalkoptError
from walkopt.simulation.closed_loop import SimulationResult, simulate
from walkopt.simulation.metrics import summarize
from walkopt.simulation.scenarios import (
    TURN_SCENARIOS,
    get_scenario,
    load_scenario_params,
    scenario_push,
)

MODES = ("converged", "rti")
SOURCES = ("walkopt_nmpc.c", "walkopt_nlp.c", "walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")


def c_nonlinear_params(scenario: str, mode: str) -> Params:
    """The scenario's parameters with the nonlinear C MPC in ``mode`` (converged | rti)."""
    return load_scenario_params(
        scenario,
        overrides=["footsteps.mode=nonlinear", "solver.backend=c", f"nonlinear.c_mode={mode}"],
    )


def closed_loop(
    params: Params, scenario: str
) -> tuple[SimulationResult, np.ndarray, list[tuple], np.ndarray]:
    """One closed loop with the nonlinear C MPC: the result, the reference footsteps it was given
    (n, 3: x, y, yaw; padding included), the C inputs of every tick (sample,
    CoM x (3,), CoM y (3,), swing (2,), landed (c + 1, 3)) and the solutions (K, n_variables).
    The summary (falls judged against the unperturbed run for a push) is in ``result.summary``."""
    mpc = CNonlinearMPC(params)
    plans: list = []
    push = scenario_push(get_scenario(scenario), params)
    r = simulate(params, push, mpc=mpc, plan_log=plans)
    r.summary = summarize(r, simulate(params, mpc=mpc) if push is not None else None)
    n_sub = round(params.gait.sampling_period / params.simulation.fine_step)
    ticks = []
    for k in range(r.ticks):
        c = mpc.timing.known(k)
        landed = np.column_stack([r.footsteps[: c + 1], r.theta[: c + 1]])
        swing = r.fine_swing[min(k * n_sub, len(r.fine_swing) - 1)]
        ticks.append((k, r.states[k][:, 0], r.states[k][:, 1], swing, landed))
    reference = np.column_stack([mpc.reference.positions, mpc.reference.theta])
    return r, reference, ticks, np.array([p.decision for p in plans])


def _write_ticks(reference: np.ndarray, ticks: list[tuple], path: Path) -> None:
    parts = [np.array([len(reference), len(ticks)], dtype=np.int32).tobytes(),
             reference.astype(float).tobytes()]  # fmt: skip
    for k, x, y, swing, landed in ticks:
        parts.append(np.array([k, len(landed)], dtype=np.int32).tobytes())
        parts.append(np.concatenate([x, y, swing, landed.ravel()]).astype(float).tobytes())
    path.write_bytes(b"".join(parts))


def rti_difference(converged: SimulationResult, rti: SimulationResult) -> dict:
    """Closed-loop difference of RTI from converged: largest footstep [m], θ [rad] and CoM
    position [m] differences, and whether either fell."""
    n = min(len(converged.footsteps), len(rti.footsteps))
    k = min(len(converged.states), len(rti.states))
    return {
        "max_footstep_diff_m": float(np.abs(converged.footsteps[:n] - rti.footsteps[:n]).max()),
        "max_theta_diff_rad": float(np.abs(converged.theta[:n] - rti.theta[:n]).max()),
        "max_com_diff_m": float(np.abs(converged.states[:k, 0] - rti.states[:k, 0]).max()),
        "converged_fell": bool(converged.summary["fell"]),
        "rti_fell": bool(rti.summary["fell"]),
    }


def run_c_nonlinear_bench(
    repeats: int = 20,
    flags: str = "-std=c99 -O2",
    rounds: int = 5,
    core: int | None = 1,
    progress: Callable[[str], None] = print,
) -> dict:
    """Per mode: median / p99 / max per tick [µs] of ``walkopt_nmpc_step`` over the turning
    scenarios with their own parameters (N = 15), SQP iterations per tick, failures, the largest difference of the
    replayed solutions from the closed loop's; per scenario the RTI-vs-converged difference."""
    if core is not None and core not in os.sched_getaffinity(0):
        raise ConfigError(
            "--core", core, f"one of this process's cores {sorted(os.sched_getaffinity(0))}"
        )
    out: dict = {"flags": flags, "rounds": rounds, "repeats": repeats, "core": core}
    pin = ["taskset", "-c", str(core)] if core is not None and shutil.which("taskset") else []
    with tempfile.TemporaryDirectory(prefix="walkopt-nbench-") as tmp:
        tmp = Path(tmp)
        jobs, results = [], {}
        for name in TURN_SCENARIOS:
            folder = generate_nonlinear(tmp / name, c_nonlinear_params(name, "converged"))
            exe = tmp / f"bench_nmpc_{name}"
            r = subprocess.run(["cc", *flags.split(), f"-I{folder}", f"-I{ROOT / 'harness'}",
                                str(ROOT / "harness" / "bench_nmpc.c"),
                                *(str(folder / s) for s in SOURCES), "-o", str(exe), "-lm"],
                               capture_output=True, text=True)  # fmt: skip
            if r.returncode != 0:
                raise WalkoptError(f"cc failed on bench_nmpc.c: {r.stderr.strip()[-300:]}")
            for mode in MODES:
                progress(f"  nonlinear C, {name}, {mode}: closed loop ...")
                p = c_nonlinear_params(name, mode)
                res, reference, ticks, solutions = closed_loop(p, name)
                results[name, mode] = res
                _write_ticks(reference, ticks, tmp / f"{name}-{mode}.bin")
                jobs.append((name, mode, exe, solutions))
        per_round: list[dict] = []
        last: dict = {}
        for r_ in range(rounds):
            order = jobs if r_ % 2 == 0 else jobs[::-1]
            times: dict = {m: [] for m in MODES}
            for name, mode, exe, solutions in order:
                o = tmp / f"o-{name}-{mode}"
                cmd = [*pin, str(exe), str(tmp / f"{name}-{mode}.bin"), str(repeats), str(o), mode]
                subprocess.run(cmd, capture_output=True, text=True, check=True)
                nw = solutions.shape[1]
                dtype = np.dtype([("s", np.int32), ("it", np.int32), ("t", np.float64),
                                  ("w", np.float64, (nw,))])  # fmt: skip
                data = np.frombuffer(o.read_bytes(), dtype)
                times[mode].append(data["t"])
                last[name, mode] = (data, solutions)
            per_round.append({m: np.concatenate(times[m]) * 1e6 for m in MODES})
            progress(f"  nonlinear C: round {r_ + 1}/{rounds}")
        for mode in MODES:
            row: dict = {}
            for key, q in (("median_us", 50), ("p99_us", 99)):
                row[key] = float(np.median([np.percentile(x[mode], q) for x in per_round]))
            row["max_us"] = float(np.median([x[mode].max() for x in per_round]))
            data = [last[n, mode][0] for n in TURN_SCENARIOS]
            row["ticks"] = int(sum(len(d) for d in data))
            row["failures"] = int(sum((d["s"] != 0).sum() for d in data))
            its = np.concatenate([d["it"] for d in data])
            row["sqp_iterations_median"] = float(np.median(its))
            row["sqp_iterations_max"] = int(its.max())
            row["max_diff_to_closed_loop"] = float(
                max(np.abs(last[n, mode][0]["w"] - last[n, mode][1]).max() for n in TURN_SCENARIOS)
            )
            out[mode] = row
            progress(
                f"  nonlinear C {mode:9s} median {row['median_us']:.2f} us  p99 "
                f"{row['p99_us']:.2f} us  (SQP iterations median {row['sqp_iterations_median']:.0f}"
                f", max {row['sqp_iterations_max']})"
            )
        out["rti_vs_converged"] = {
            n: rti_difference(results[n, "converged"], results[n, "rti"]) for n in TURN_SCENARIOS
        }
    return out


def c_nonlinear_table(c: dict, python: dict | None = None) -> str:
    """Markdown table of :func:`run_c_nonlinear_bench`, beside the Python SQP and ipopt of
    :func:`walkopt.analysis.bench.nonlinear.run_nonlinear_bench` (same run) when given."""
    lines = [
        "| nonlinear MPC, per tick | ticks | median [µs] | p99 [µs] | max [µs] |",
        "|---|---|---|---|---|",
    ]
    for mode in MODES:
        r = c[mode]
        lines.append(
            f"| C {mode} (walkopt_nmpc_step) | {r['ticks']} | {r['median_us']:.2f} | "
            f"{r['p99_us']:.2f} | {r['max_us']:.2f} |"
        )
    for name in ("sqp", "ipopt"):
        if python and name in python:
            r = python[name]
            lines.append(
                f"| Python {name} (schedule + NLP + plan) | {r['ticks']} | "
                f"{r['median_ms'] * 1e3:.0f} | {r['p99_ms'] * 1e3:.0f} | {r['max_ms'] * 1e3:.0f} |"
            )
    lines += ["", "| scenario | RTI vs converged: max footstep diff [mm] | max θ diff [rad] | "
              "max CoM diff [mm] | fell (converged, RTI) |", "|---|---|---|---|---|"]  # fmt: skip
    for n, d in c["rti_vs_converged"].items():
        lines.append(
            f"| {n} | {d['max_footstep_diff_m'] * 1e3:.4f} | {d['max_theta_diff_rad']:.2e} | "
            f"{d['max_com_diff_m'] * 1e3:.4f} | {d['converged_fell']}, {d['rti_fell']} |"
        )
    return "\n".join(lines) + "\n"
