"""The generated C MPC timed in a C loop (assembly + solve per tick) for each horizon N."""

from __future__ import annotations

import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from walkopt.analysis.bench.recording import record_ticks  # noqa: E402
from walkopt.codegen.build import build  # noqa: E402
from walkopt.codegen.generator import ROOT  # noqa: E402
from walkopt.config import Params  # noqa: E402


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
