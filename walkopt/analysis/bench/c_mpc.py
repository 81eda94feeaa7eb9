"""The generated C MPC against DAQP from its C API, on the same recorded ticks, interleaved on one
pinned core, the same compiler flags for both.

For each horizon N the paper's three scenarios are recorded once in closed loop through the Python
MPC (:func:`~walkopt.analysis.bench.recording.record_ticks`); then, in each of ``rounds`` rounds
(the order alternating), C programs replay the whole sequence, each tick timed as the best of
``repeats`` replays:

- ``bench_lmpc`` (``codegen/harness/bench_lmpc.c``): ``walkopt_lmpc_step`` per tick, QP data
  assembly + solve, warm start and workspace carried from tick to tick as in a control loop; and
  per tick the assembly alone, so that "solve only" (the step's best less the assembly's best) is
  set beside DAQP's solve;
- ``bench_daqp`` (``codegen/harness/bench_daqp.c``): DAQP from its C API at its best documented
  mode: workspace set up once (H factorised once), per tick f, A and the bounds updated and solved
  from the previous working set shifted one sample: solve only, the QP data given;
- optionally ``baseline``: another version's generated directory (e.g. before a change), timed
  for the horizon it was generated for.

DAQP is fetched by pip into ``cache`` (``pip download daqp==0.11.0 --no-binary :all:``) and built
there; its source is never kept in the repository. Both programs' solutions are checked against the
Python MPC's (qpOASES). Ratios are taken within a round; the figures are medians over rounds.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from walkopt.analysis.bench.recording import Recording, record_ticks  # noqa: E402
from walkopt.codegen.generator import ROOT, generate  # noqa: E402
from walkopt.config import Params, cache_dir  # noqa: E402
from walkopt.exceptions import ConfigError, WalkoptError  # noqa: E402
from walkopt.simulation.progress import progress_bar  # noqa: E402

HARNESS = ROOT / "harness"
DAQP_VERSION = "0.11.0"


def fetch_daqp(cache: Path) -> Path:
    """DAQP's C sources (csrc) from its sdist, downloaded by pip into ``cache``."""
    src = cache / f"daqp-{DAQP_VERSION}" / "csrc"
    if not src.is_dir():
        r = subprocess.run([sys.executable, "-m", "pip", "download", f"daqp=={DAQP_VERSION}",
                            "--no-binary", ":all:", "--no-deps", "-d", str(cache)],
                           capture_output=True, text=True)  # fmt: skip
        if r.returncode != 0:
            raise WalkoptError(
                f"pip could not fetch daqp=={DAQP_VERSION}'s sources: {r.stderr[-200:]}"
            )
        with tarfile.open(cache / f"daqp-{DAQP_VERSION}.tar.gz") as tar:
            tar.extractall(cache, filter="data")
    return src


def _write_inputs(rec: Recording, ticks: Path, qps: Path) -> None:
    """The harnesses' input files: the MPC's per-tick inputs, and the QPs for DAQP."""
    parts = [np.array([len(rec.reference), len(rec.ticks)], dtype=np.int32).tobytes(),
             rec.reference.astype(float).tobytes()]  # fmt: skip
    for k, x, y, swing, landed in rec.ticks:
        parts.append(np.array([k, len(landed)], dtype=np.int32).tobytes())
        parts.append(np.concatenate([x, y, swing, landed.ravel()]).astype(float).tobytes())
    ticks.write_bytes(b"".join(parts))
    f = rec.mpc.formulation
    A0 = np.array(rec.qps[0]["A"])
    header = [A0.shape[1], A0.shape[0], len(rec.qps), f.rows["cop"].stop, f.sole.n_rows]
    parts = [np.array(header, dtype=np.int32).tobytes(), np.array(rec.qps[0]["H"]).tobytes()]
    for (k, *_), q in zip(rec.ticks, rec.qps, strict=True):
        row = [[float(k)], *(np.array(q[n]).ravel() for n in ("g", "A", "lba", "uba"))]
        parts.append(np.concatenate(row).astype(float).tobytes())
    qps.write_bytes(b"".join(parts))


def _compile(
    out: Path, main: Path, sources: Sequence[Path], includes: Sequence[Path], flags: str
) -> Path:
    r = subprocess.run(["cc", *flags.split(), *(f"-I{i}" for i in includes), str(main),
                        *map(str, sources), "-o", str(out), "-lm"], capture_output=True, text=True)  # fmt: skip
    if r.returncode != 0:
        raise WalkoptError(f"cc failed on {main.name}: {r.stderr.strip()[-300:]}")
    return out


def _bench_lmpc(directory: Path, exe: Path, flags: str) -> Path:
    srcs = [directory / f for f in ("walkopt_lmpc.c", "walkopt_qp_data.c", "wqp.c")]
    return _compile(exe, HARNESS / "bench_lmpc.c", srcs, [directory, HARNESS], flags)


def _run(cmd: list[str], core: int | None) -> dict[str, float]:
    """One replay of the sequence: median, p99 and max per tick [µs]."""
    pin = ["taskset", "-c", str(core)] if core is not None and shutil.which("taskset") else []
    r = subprocess.run([*pin, *cmd], capture_output=True, text=True, check=True)
    words = r.stdout.split()
    return {
        k.replace("_ns", "_us"): float(v) / 1e3
        for k, v in zip(words[::2], words[1::2], strict=True)
    }


def run_c_bench(
    params: Params | None = None,
    horizons: Sequence[int] = (15, 30, 60, 100),
    repeats: int = 20,
    flags: str = "-std=c99 -O2",
    rounds: int = 5,
    core: int | None = 1,
    cache: Path | None = None,
    baselines: Sequence[Path] = (),
    progress: Callable[[str], None] = print,
    recording: Recording | None = None,
) -> dict:
    """Per horizon N: ours (``walkopt_lmpc_step``) and DAQP warm, median / p99 per tick [µs], their
    ratios (medians over rounds of the per-round ratios), failures and the largest difference of
    each from the Python MPC's solutions. ``recording`` (at the horizon of ``params``) is reused."""
    params = params or Params()
    if core is not None and core not in os.sched_getaffinity(0):
        raise ConfigError(
            "--core", core, f"one of this process's cores {sorted(os.sched_getaffinity(0))}"
        )
    cache = cache or cache_dir("bench")
    cache.mkdir(parents=True, exist_ok=True)
    daqp_src = fetch_daqp(cache)
    tag = hashlib.sha256(flags.encode()).hexdigest()[:8]
    daqp = cache / f"bench_daqp-{DAQP_VERSION}-{tag}"
    if not daqp.exists():
        srcs = sorted((daqp_src / "src").glob("*.c"))
        _compile(daqp, HARNESS / "bench_daqp.c", srcs, [daqp_src / "include", HARNESS], flags)
    by_horizon = {}  # N -> a generated folder of another version
    for folder in baselines:
        tables = (folder / "walkopt_tables.h").read_text()
        by_horizon[int(tables.split("#define WALKOPT_N ")[1].split()[0])] = folder
    rows: dict[int, dict] = {}
    bar = progress_bar(len(horizons) * rounds, "C bench", unit="round")
    with bar, tempfile.TemporaryDirectory(prefix="walkopt-bench-") as tmp:
        tmp = Path(tmp)
        for N in horizons:
            p = replace(params, gait=replace(params.gait, horizon=N))
            progress(f"  C MPC, N = {N}: recording, generating and compiling ...")
            rec = (
                recording
                if recording is not None and recording.mpc.formulation.N == N
                else record_ticks(p)
            )
            generate(tmp / f"gen{N}", p)
            ours = _bench_lmpc(tmp / f"gen{N}", tmp / f"bench_lmpc{N}", flags)
            ticks, qps = tmp / f"ticks{N}.bin", tmp / f"qps{N}.bin"
            _write_inputs(rec, ticks, qps)
            progs = {"ours": [str(ours), str(ticks), str(repeats), str(tmp / "o_ours")],
                     "daqp": [str(daqp), str(qps), str(repeats), str(tmp / "o_daqp")]}  # fmt: skip
            references = {"ours": rec.solutions, "daqp": rec.solutions}
            if N == 15:  # the C MPC with gait.step_timing = adaptive, on its own closed loops
                progress("  C MPC with adaptive step timing, N = 15: recording, generating ...")
                pt = replace(p, gait=replace(p.gait, step_timing="adaptive"))
                rec_t = record_ticks(pt)
                generate(tmp / "gen_timing", pt)
                exe = _bench_lmpc(tmp / "gen_timing", tmp / "bench_timing", flags)
                ticks_t, qps_t = tmp / "ticks_timing.bin", tmp / "qps_timing.bin"
                _write_inputs(rec_t, ticks_t, qps_t)
                progs["timing"] = [str(exe), str(ticks_t), str(repeats), str(tmp / "o_timing")]
                references["timing"] = rec_t.solutions
            if N in by_horizon:
                exe = _bench_lmpc(by_horizon[N], tmp / f"bench_baseline{N}", flags)
                progs["baseline"] = [str(exe), str(ticks), str(repeats), str(tmp / "o_base")]
                references["baseline"] = rec.solutions
            per_round = []
            for r in range(rounds):
                order = list(progs) if r % 2 == 0 else list(progs)[::-1]
                per_round.append({name: _run(progs[name], core) for name in order})
                bar.update()
                progress(f"  C MPC, N = {N}: round {r + 1}/{rounds}")
            nv = len(rec.solutions[0])
            dtype = np.dtype([("s", np.int32), ("u", np.float64, (nv,))])
            out = {"ticks": len(rec.ticks)}
            if "timing" in progs:
                out["timing_ticks"] = len(rec_t.ticks)
            for name in progs:
                res = np.frombuffer(
                    (tmp / f"o_{'base' if name == 'baseline' else name}").read_bytes(), dtype
                )
                for key in ("median_us", "p99_us", "max_us", "solve_median_us", "solve_p99_us"):
                    if key in per_round[0][name]:
                        out[f"{name}_{key}"] = float(np.median([x[name][key] for x in per_round]))
                out[f"{name}_failures"] = int((res["s"] != 0).sum())
                reference = np.array(references[name])
                out[f"{name}_max_diff_to_qpoases"] = float(np.abs(res["u"] - reference).max())
                if name != "ours":
                    for key in ("median_us", "p99_us"):
                        ratios = [x[name][key] / x["ours"][key] for x in per_round]
                        out[f"{name}_over_ours_{key.split('_')[0]}"] = float(np.median(ratios))
            rows[N] = out
            progress(f"  C MPC, N = {N}: {_line(N, out)}")
    return {"flags": flags, "rounds": rounds, "repeats": repeats, "core": core, "horizons": rows}


def _line(N: int, r: dict) -> str:
    return (f"ours {r['ours_median_us']:.2f} / {r['ours_p99_us']:.2f} us, DAQP warm "
            f"{r['daqp_median_us']:.2f} / {r['daqp_p99_us']:.2f} us, DAQP/ours "
            f"{r['daqp_over_ours_median']:.2f} / {r['daqp_over_ours_p99']:.2f}")  # fmt: skip


def c_table(c: dict, peers: dict | None = None) -> str:
    """Markdown: per horizon ours and DAQP (median / p99 µs, ratios, exactness); then each Python
    peer's time as a ratio of ours at N = 15."""
    lines = [f"{c['flags']}; {c['rounds']} rounds, best of {c['repeats']} replays per tick, core {c['core']}", "",
             "| N | ticks | ours: walkopt_lmpc_step, assembly + solve, median / p99 [µs] | ours: solve only, median / p99 [µs] | DAQP warm, solve only, median / p99 [µs] | DAQP / ours, median | DAQP / ours, p99 | ours: failures, max diff to qpOASES | DAQP: max diff |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for N, r in c["horizons"].items():
        solve = (
            f"{r['ours_solve_median_us']:.2f} / {r['ours_solve_p99_us']:.2f}"
            if "ours_solve_median_us" in r
            else "—"
        )
        lines.append(f"| {N} | {r['ticks']} | {r['ours_median_us']:.2f} / {r['ours_p99_us']:.2f} | {solve} | "
                     f"{r['daqp_median_us']:.2f} / {r['daqp_p99_us']:.2f} | {r['daqp_over_ours_median']:.2f} | "
                     f"{r['daqp_over_ours_p99']:.2f} | {r['ours_failures']}, {r['ours_max_diff_to_qpoases']:.1e} | "
                     f"{r['daqp_max_diff_to_qpoases']:.1e} |")  # fmt: skip
    for N, r in c["horizons"].items():
        if "timing_median_us" in r:
            lines += ["", f"adaptive step timing (`gait.step_timing = adaptive`), N = {N}, the same scenarios in its own closed loop ({r['timing_ticks']} ticks) "
                      f"(the ticks after a push solve every touchdown candidate): {r['timing_median_us']:.2f} / "
                      f"{r['timing_p99_us']:.2f} / {r['timing_max_us']:.2f} µs median / p99 / max, "
                      f"{r['timing_failures']} failures, max diff to the Python MPC (qpOASES) {r['timing_max_diff_to_qpoases']:.1e}"]  # fmt: skip
    base = [(N, r) for N, r in c["horizons"].items() if "baseline_median_us" in r]
    for N, r in base:
        lines += ["", f"baseline at N = {N}: {r['baseline_median_us']:.2f} / {r['baseline_p99_us']:.2f} us, "
                  f"baseline / ours {r['baseline_over_ours_median']:.2f} (median), {r['baseline_over_ours_p99']:.2f} (p99)"]  # fmt: skip
    ours = c["horizons"].get(15) or next(iter(c["horizons"].values()))
    if peers:
        lines += ["", "| Python peer (same QPs, N = 15; a Python call each) | median [µs] | p99 [µs] | median / ours | p99 / ours |",
                  "|---|---|---|---|---|"]  # fmt: skip
        for name, r in peers.items():
            lines.append(f"| {name} | {r['median_us']:.1f} | {r['p99_us']:.1f} | {r['median_us'] / ours['ours_median_us']:.2f} | "
                         f"{r['p99_us'] / ours['ours_p99_us']:.2f} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def plot_horizons(c: dict, path: Path) -> Path:
    """Median and p99 per tick of ours and of DAQP against the horizon N."""
    Ns = sorted(c["horizons"])
    fig, ax = plt.subplots(figsize=(6, 4))
    for who, style in (("ours", "-"), ("daqp", "--")):
        for key, label in (("median_us", "median"), ("p99_us", "p99")):
            name = (
                "generated C MPC (assembly + solve)" if who == "ours" else "DAQP warm (solve only)"
            )
            ax.plot(Ns, [c["horizons"][n][f"{who}_{key}"] for n in Ns], style, marker="o",
                    label=f"{name}, {label}")  # fmt: skip
    ax.set_xlabel("horizon N [samples]")
    ax.set_ylabel("time per tick [µs]")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title(f"per tick, {c['flags']}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
