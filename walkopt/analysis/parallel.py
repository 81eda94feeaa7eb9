"""Many independent points (:mod:`walkopt.analysis.points`), run in parallel and resumable.

Points run in this process (``workers=1``), on the local cores (``concurrent.futures``
processes, the default; the viability bounds of one push time and kind go to one worker
together, which then builds their long-horizon formulation once), or on a Dask cluster
(``scheduler="tcp://host:8786"``; the ``cluster`` extra installs ``dask[distributed]``). The
results are the same bit for bit whichever runs them (tested).

Resumable results (docs/guarantees.md): a results file is JSON lines, a header (the base
parameters and the code version) then one row per finished point, filed under its
:func:`~walkopt.analysis.points.point_key`. A run started again with the same file skips the
points already there. A file written for other base parameters or by other code is refused
(:class:`StaleResultsError`, one line saying what differs), never resumed from; a corrupt line is
a :class:`ConfigError` naming the file and the line; a last line cut by an interruption is removed
from the file and its point computed again.

Local workers die with the run: SIGINT or SIGTERM of the parent shuts the pool down, and a worker
whose parent died (even by SIGKILL) exits (``PR_SET_PDEATHSIG`` on Linux, and a watchdog thread).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from walkopt.analysis.points import (
    BOUNDS,
    Point,
    check_point,
    code_version,
    evaluate,
    point_key,
)
from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.simulation.progress import progress_bar

RESULTS_FORMAT = 1
PR_SET_PDEATHSIG = 1  # linux/prctl.h
WATCHDOG_PERIOD_S = 0.5


class StaleResultsError(ConfigError):
    """A results file written for other base parameters or by other code: refused, not resumed."""

    def __init__(self, path: Path, what: str) -> None:
        super().__init__(str(path), what, "a results file of these parameters and this code")
        self.args = (
            f"{path} was written for {what}: refusing to resume from it "
            "(delete it or choose another --out)",
        )


def _header(base: dict, code: str) -> dict:
    return {"walkopt_results": RESULTS_FORMAT, "code": code, "params": base}


def _read_lines(path: Path) -> tuple[list[tuple[int, str]], int | None]:
    """Complete lines of ``path`` as (line number, text), and the byte length to keep when the
    last line was cut (no newline and not a JSON object), else None."""
    data = path.read_bytes()
    cut = None
    if data and not data.endswith(b"\n"):
        start = data.rfind(b"\n") + 1
        try:
            complete = isinstance(json.loads(data[start:]), dict)
        except (json.JSONDecodeError, UnicodeDecodeError):
            complete = False
        if not complete:
            cut, data = start, data[:start]
    text = data.decode("utf-8", errors="replace")
    return [(i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip()], cut


def _parse(path: Path, number: int, line: str) -> dict:
    try:
        row = json.loads(line)
    except json.JSONDecodeError:
        row = None
    if not isinstance(row, dict):
        raise ConfigError(
            f"{path}, line {number}", line[:80], "one JSON object per line, as walkopt writes them"
        )
    return row


def load_done(path: Path | None) -> dict[str, dict]:
    """Rows already in the results file ``path``, by key (a last line cut by an interruption is
    left out). Raises :class:`ConfigError` naming the file and line of a corrupt line."""
    done: dict[str, dict] = {}
    if path is None or not path.exists():
        return done
    lines, _ = _read_lines(path)
    for number, line in lines:
        row = _parse(path, number, line)
        if "walkopt_results" in row:
            continue
        if not isinstance(row.get("key"), str) or "max_dv_mps" not in row:
            raise ConfigError(
                f"{path}, line {number}", line[:80], "a results row with key and max_dv_mps"
            )
        done[row["key"]] = row
    return done


def _differences(old: dict, new: dict) -> list[str]:
    out = []
    for section in sorted(set(old) | set(new)):
        a, b = old.get(section, {}), new.get(section, {})
        if not isinstance(a, dict) or not isinstance(b, dict):
            if a != b:
                out.append(f"{section}: {a!r} there, {b!r} now")
            continue
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                out.append(f"{section}.{key} = {a.get(key)!r} there, {b.get(key)!r} now")
    return out


def open_results(path: Path, base: dict, code: str) -> dict[str, dict]:
    """Check the header of ``path`` against ``base`` and ``code`` (write it to a new file), remove
    a cut last line, and return the rows already there."""
    path.parent.mkdir(parents=True, exist_ok=True)
    header = _header(base, code)
    if path.exists():
        lines, cut = _read_lines(path)
        if cut is not None:
            with open(path, "r+b") as f:
                f.truncate(cut)
        if lines:
            first = _parse(path, *lines[0])
            if "walkopt_results" not in first:
                raise StaleResultsError(path, "an older walkopt (no header line)")
            if first.get("walkopt_results") != RESULTS_FORMAT or first.get("code") != code:
                raise StaleResultsError(
                    path, f"other code (version {first.get('code')}, this is {code})"
                )
            diff = _differences(first.get("params", {}), base)
            if diff:
                more = f" and {len(diff) - 3} more" if len(diff) > 3 else ""
                raise StaleResultsError(path, "other parameters: " + "; ".join(diff[:3]) + more)
            return load_done(path)
    with open(path, "w") as f:  # new, or nothing but blank space and a cut line
        f.write(json.dumps(header) + "\n")
    return {}


def _progress_line(n_done: int, n_total: int, n_new: int, started: float) -> str:
    """A progress line; the time left extrapolates from the ``n_new`` points computed this run."""
    elapsed = time.perf_counter() - started
    width = 30
    filled = int(width * n_done / max(n_total, 1))
    eta = elapsed / n_new * (n_total - n_done) if n_new else float("nan")
    return f"[{'#' * filled}{'.' * (width - filled)}] {n_done}/{n_total} points, {elapsed:.0f} s, eta {eta:.0f} s"


def run_points(
    points: Iterable[Point],
    params: Params,
    results_file: Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[dict]:
    """Evaluate every distinct point (by :func:`point_key`, skipping those already in
    ``results_file``) and return all results in the order of ``points``.

    Args:
        workers: local processes, >= 1 (default: the number of cores; 1 runs in this process).
        scheduler: address of a Dask scheduler; when given, the points run on that cluster.
        progress: receives the "resuming" line and, when stderr is not a terminal (no bar is
            shown), one line per finished point. Default: the resuming line on stderr.

    Raises:
        ConfigError: ``workers`` < 1; a point outside the walk (push time) or of a direction
            that is not finite; a corrupt line in ``results_file`` (naming its line); all
            before any computation.
        StaleResultsError: ``results_file`` was written for other parameters or code.
    """
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ConfigError("--workers", workers, "an integer >= 1 (1 runs in this process)")
    points = list(points)
    base = params.to_dict()
    code = code_version()
    for p in points:
        check_point(p, base)
    keys = [point_key(p, base, code) for p in points]
    done = open_results(results_file, base, code) if results_file is not None else {}
    todo = list({k: p for p, k in zip(points, keys, strict=True) if k not in done}.items())
    say = progress or (lambda m: print(m, file=sys.stderr, flush=True))
    started = time.perf_counter()
    n_total = len(points)
    wanted = set(keys)
    n_resumed = len(wanted & set(done))
    if n_resumed:
        say(f"resuming: {n_resumed} of {n_total} points already in {results_file}")
    bar = progress_bar(len(wanted), "points", initial=n_resumed, unit="point")
    sink = open(results_file, "a") if results_file is not None else None  # noqa: SIM115

    def record(key: str, row: dict) -> None:
        row = {**row, "key": key}
        done[key] = row
        if sink is not None:
            sink.write(json.dumps(row) + "\n")
            sink.flush()
        bar.update()
        if progress is not None and bar.disable:
            n_done = len(wanted & set(done))
            progress(_progress_line(n_done, len(wanted), n_done - n_resumed, started))

    try:
        if scheduler is not None:
            _run_dask(todo, base, scheduler, record)
        elif (workers or os.cpu_count() or 1) <= 1:
            for key, p in todo:
                record(key, evaluate(p, base))
        elif todo:
            _run_pool(todo, base, workers or os.cpu_count() or 1, record)
    finally:
        bar.close()
        if sink is not None:
            sink.close()
    return [done[k] for k in keys]


def _worker_init(parent: int) -> None:
    """In each worker: leave SIGINT to the parent, and exit when the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):  # the watchdog below still works
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    ppid = os.getppid()
    if not _alive(parent):
        os._exit(1)
    threading.Thread(target=_watchdog, args=(parent, ppid), daemon=True).start()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie has died)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True  # no /proc: kill(0) said it exists
    return stat.rpartition(")")[2].split()[0] not in ("Z", "X")


def _watchdog(parent: int, ppid: int) -> None:
    while os.getppid() == ppid and _alive(parent):
        time.sleep(WATCHDOG_PERIOD_S)
    os._exit(1)


def tasks(todo: list[tuple[str, Point]]) -> list[list[tuple[str, Point]]]:
    """The pool's tasks: the viability bounds of one kind, push time and overrides together (their
    long-horizon formulation, the costly part, built once in one worker instead of in every worker),
    every other point alone; in the order of their first point."""
    groups: dict[tuple, list[tuple[str, Point]]] = {}
    out = []
    for key, p in todo:
        if p.kind not in BOUNDS:
            out.append([(key, p)])
            continue
        group = groups.get((p.kind, p.push_time, p.overrides))
        if group is None:
            group = groups[(p.kind, p.push_time, p.overrides)] = []
            out.append(group)
        group.append((key, p))
    return out


def evaluate_many(points: list[Point], base: dict) -> list[dict]:
    """:func:`~walkopt.analysis.points.evaluate` of each point, in one worker."""
    return [evaluate(p, base) for p in points]


def _run_pool(
    todo: list[tuple[str, Point]], base: dict, workers: int, record: Callable[[str, dict], None]
) -> None:
    """``todo`` on a local process pool that SIGINT, SIGTERM and the parent's death stop."""
    pool = cf.ProcessPoolExecutor(
        max_workers=min(workers, len(todo)), initializer=_worker_init, initargs=(os.getpid(),)
    )
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.getsignal(signal.SIGTERM)

        def stop(signum: int, frame: object) -> None:
            raise SystemExit(128 + signum)

        signal.signal(signal.SIGTERM, stop)
    finished = False
    try:
        futures = {pool.submit(evaluate_many, [p for _, p in task], base): task
                   for task in tasks(todo)}  # fmt: skip
        for fut in cf.as_completed(futures):
            for (key, _), row in zip(futures[fut], fut.result(), strict=True):
                record(key, row)
        finished = True
    finally:
        if not finished:  # interrupted or failed: no worker goes on computing
            _kill_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _kill_workers(pool: cf.ProcessPoolExecutor) -> None:
    kill = getattr(pool, "kill_workers", None)  # Python >= 3.14
    if kill is not None:
        kill()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.kill()


def _run_dask(
    todo: list[tuple[str, Point]],
    base: dict,
    scheduler: str,
    record: Callable[[str, dict], None],
) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError(
            "--scheduler", scheduler, "the cluster extra installed (pip install 'walkopt[cluster]')"
        ) from None
    with Client(scheduler) as client:
        futures = client.map(evaluate, [p for _, p in todo], base=base, pure=False)
        keys = {f.key: k for f, (k, _) in zip(futures, todo, strict=True)}
        for fut in as_completed(futures):
            record(keys[fut.key], fut.result())
