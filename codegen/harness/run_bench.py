"""Timing of the generated C MPC against DAQP, interleaved on one pinned core.

For each horizon N: the paper's three scenarios run once in closed loop through the Python MPC
(:func:`walkopt.bench.record_ticks`: every tick's inputs, QP and solution); then, in each of
``--rounds`` rounds (the order alternating), two C programs replay the whole sequence:

- ``bench_lmpc`` (codegen/harness/bench_lmpc.c): ``walkopt_lmpc_step`` per tick, QP data assembly
  + solve, warm start and workspace carried from tick to tick;
- ``bench_daqp`` (codegen/harness/bench_daqp.c): DAQP 0.11 from its C API, workspace set up once
  (H factorised once), per tick f, A, bounds updated and solved from the previous working set
  shifted one sample: solve only, the QP data given.

DAQP is fetched by pip into the cache (``pip download daqp==0.11.0 --no-binary :all: --no-deps``)
and built there; its source is never kept in the repository. Both programs' solutions are checked
against the Python MPC's (qpOASES). Prints a Markdown table; ratios are within one round.

With ``--baseline DIR`` (a generated directory of another version, e.g. before a change; read,
never written) its ``walkopt_lmpc_step`` is timed in the same rounds, for the horizon it was
generated for.

usage: PYTHONPATH=. python codegen/harness/run_bench.py [--horizons 15 30 60] [--rounds 5]
       [--repeats 20] [--flags "-std=c99 -O2"] [--cache DIR] [--core 1] [--baseline DIR ...]
"""

from __future__ import annotations

import argparse
import hashlib
import subprocess
import sys
import tarfile
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

HARNESS = Path(__file__).resolve().parent
DAQP_VERSION = "0.11.0"


def fetch_daqp(cache: Path) -> Path:
    """DAQP's C sources (csrc) from its sdist, downloaded by pip into ``cache``."""
    src = cache / f"daqp-{DAQP_VERSION}" / "csrc"
    if not src.is_dir():
        subprocess.run([sys.executable, "-m", "pip", "download", f"daqp=={DAQP_VERSION}",
                        "--no-binary", ":all:", "--no-deps", "-d", str(cache)],
                       check=True, capture_output=True)  # fmt: skip
        with tarfile.open(cache / f"daqp-{DAQP_VERSION}.tar.gz") as tar:
            tar.extractall(cache, filter="data")
    return src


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


def write_inputs(d: dict, ticks: Path, qps: Path) -> None:
    parts = [np.array([len(d["reference"]), len(d["sample"])], dtype=np.int32).tobytes(),
             d["reference"].astype(float).tobytes()]  # fmt: skip
    start = 0
    for k in range(len(d["sample"])):
        c1 = int(d["n_landed"][k])
        parts.append(np.array([d["sample"][k], c1], dtype=np.int32).tobytes())
        x = [d["com_x"][k], d["com_y"][k], d["swing"][k], d["landed"][start : start + c1].ravel()]
        parts.append(np.concatenate(x).astype(float).tobytes())
        start += c1
    ticks.write_bytes(b"".join(parts))
    K, m, n = d["A"].shape
    parts = [np.array([n, m, K, d["cop_rows"], d["rows_per_sample"]], dtype=np.int32).tobytes(),
             d["H"].astype(float).tobytes()]  # fmt: skip
    for k in range(K):
        row = [[float(d["sample"][k])], d["g"][k], d["A"][k].ravel(), d["lba"][k], d["uba"][k]]
        parts.append(np.concatenate(row).astype(float).tobytes())
    qps.write_bytes(b"".join(parts))


def build(cache: Path, N: int, flags: str, daqp_src: Path) -> tuple[Path, Path]:
    from walkopt.codegen.generator import generate
    from walkopt.config import Params

    p = Params()
    tag = hashlib.sha256(flags.encode()).hexdigest()[:8]
    gen = cache / f"gen-N{N}"
    generate(gen, replace(p, gait=replace(p.gait, horizon=N)))
    ours = cache / f"bench_lmpc-N{N}-{tag}"
    srcs = [str(gen / f) for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    subprocess.run(["cc", *flags.split(), f"-I{gen}", f"-I{HARNESS}", str(HARNESS / "bench_lmpc.c"), *srcs,
                    "-o", str(ours), "-lm"], check=True)  # fmt: skip
    daqp = cache / f"bench_daqp-{tag}"
    if not daqp.exists():
        srcs = sorted(str(s) for s in (daqp_src / "src").glob("*.c"))
        subprocess.run(["cc", *flags.split(), f"-I{daqp_src / 'include'}", f"-I{HARNESS}",
                        str(HARNESS / "bench_daqp.c"), *srcs, "-o", str(daqp), "-lm"], check=True)  # fmt: skip
    return ours, daqp


def build_baseline(cache: Path, directory: Path, flags: str) -> tuple[int, Path]:
    """(N, bench_lmpc binary) of a generated directory, compiled into the cache."""
    tables = (directory / "walkopt_tables.h").read_text()
    N = int(tables.split("#define WALKOPT_N ")[1].split()[0])
    tag = hashlib.sha256((str(directory.resolve()) + flags).encode()).hexdigest()[:8]
    exe = cache / f"bench_baseline-N{N}-{tag}"
    srcs = [str(directory / f) for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    subprocess.run(["cc", *flags.split(), f"-I{directory}", f"-I{HARNESS}", str(HARNESS / "bench_lmpc.c"), *srcs,
                    "-o", str(exe), "-lm"], check=True)  # fmt: skip
    return N, exe


def run(cmd: list[str], core: int) -> dict:
    r = subprocess.run(
        ["taskset", "-c", str(core), *cmd], capture_output=True, text=True, check=True
    )
    words = r.stdout.split()
    return {k: float(v) / 1e3 for k, v in zip(words[::2], words[1::2], strict=True)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizons", type=int, nargs="+", default=[15, 30, 60])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--flags", default="-std=c99 -O2")
    ap.add_argument(
        "--cache", type=Path, default=Path(tempfile.gettempdir()) / "walkopt-bench-cache"
    )
    ap.add_argument("--core", type=int, default=1)
    ap.add_argument("--baseline", type=Path, action="append", default=[])
    a = ap.parse_args()
    a.cache.mkdir(parents=True, exist_ok=True)
    daqp_src = fetch_daqp(a.cache)
    baselines = dict(build_baseline(a.cache, b, a.flags) for b in a.baseline)
    print(
        f"flags: {a.flags}; {a.rounds} rounds, best of {a.repeats} replays per tick, core {a.core}\n"
    )
    print("| N | ticks | ours step median / p99 [µs] | DAQP warm solve median / p99 [µs] "
          "| DAQP/ours median | DAQP/ours p99 | ours max err | DAQP max err | baseline step median / p99 [µs] "
          "| baseline/ours median | baseline/ours p99 |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for N in a.horizons:
        d = record(a.cache, N)
        ours, daqp = build(a.cache, N, a.flags, daqp_src)
        with tempfile.TemporaryDirectory() as tmp:
            t, q, o1, o2, o3 = (
                Path(tmp) / s for s in ("ticks.bin", "qps.bin", "o1.bin", "o2.bin", "o3.bin")
            )
            write_inputs(d, t, q)
            rows = []
            for r in range(a.rounds):
                progs = [("ours", [str(ours), str(t), str(a.repeats), str(o1)]),
                         ("daqp", [str(daqp), str(q), str(a.repeats), str(o2)])]  # fmt: skip
                if N in baselines:
                    progs.append(("base", [str(baselines[N]), str(t), str(a.repeats), str(o3)]))
                res = dict(
                    (name, run(cmd, a.core)) for name, cmd in (progs if r % 2 == 0 else progs[::-1])
                )
                rows.append(res)
            nv = d["solutions"].shape[1]
            rec = np.dtype([("s", np.int32), ("u", np.float64, (nv,))])
            ro, rd = np.frombuffer(o1.read_bytes(), rec), np.frombuffer(o2.read_bytes(), rec)
        err_o = float(np.abs(ro["u"] - d["solutions"]).max())
        err_d = float(np.abs(rd["u"] - d["solutions"]).max())
        bad = f" ({int((ro['s'] != 0).sum())} not solved)" if (ro["s"] != 0).any() else ""

        def med(name: str, key: str, rows: list[dict] = rows) -> float:
            return float(np.median([r[name][key] for r in rows]))

        rm = np.median([r["daqp"]["median_ns"] / r["ours"]["median_ns"] for r in rows])
        rp = np.median([r["daqp"]["p99_ns"] / r["ours"]["p99_ns"] for r in rows])
        base = "| – | – | – |"
        if N in baselines:
            bm = np.median([r["base"]["median_ns"] / r["ours"]["median_ns"] for r in rows])
            bp = np.median([r["base"]["p99_ns"] / r["ours"]["p99_ns"] for r in rows])
            base = f"| {med('base', 'median_ns'):.2f} / {med('base', 'p99_ns'):.2f} | {bm:.2f} | {bp:.2f} |"
        print(f"| {N} | {len(d['sample'])} | {med('ours', 'median_ns'):.2f} / {med('ours', 'p99_ns'):.2f} "
              f"| {med('daqp', 'median_ns'):.2f} / {med('daqp', 'p99_ns'):.2f} | {rm:.2f} | {rp:.2f} "
              f"| {err_o:.1e}{bad} | {err_d:.1e} {base}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
