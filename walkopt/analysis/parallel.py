"""Many independent points (:mod:`walkopt.analysis.points`), run in parallel and resumable.

Points run in this process (``workers=1``), on the local cores (``concurrent.futures``
processes, the default), or on a Dask cluster (``scheduler="tcp://host:8786"``; the ``cluster``
extra installs ``dask[distributed]``). The results are the same bit for bit whichever runs them
(tested). Every finished point is appended to a JSON-lines file; a run started again with the same
file skips the points already there, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from walkopt.analysis.points import Point, evaluate
from walkopt.config import Params
from walkopt.exceptions import ConfigError


def load_done(path: Path | None) -> dict[str, dict]:
    """Results already in the JSON-lines file ``path`` (an interrupted last line is ignored)."""
    done: dict[str, dict] = {}
    if path is None or not path.exists():
        return done
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by an interruption
        done[row["key"]] = row
    return done


def _progress_line(n_done: int, n_total: int, n_new: int, started: float) -> str:
    """A progress bar; the time left extrapolates from the ``n_new`` points computed this run."""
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
    """Evaluate every distinct point (by :attr:`Point.key`, skipping those already in
    ``results_file``) and return all results in the order of ``points``.

    Args:
        workers: local processes (default: the number of cores; 1 runs in this process).
        scheduler: address of a Dask scheduler; when given, the points run on that cluster.
    """
    points = list(points)
    distinct = {p.key: p for p in points}  # a point listed twice (shared by studies) runs once
    base = params.to_dict()
    done = load_done(results_file)
    todo = [p for key, p in distinct.items() if key not in done]
    say = progress or (lambda m: print(m, file=sys.stderr, flush=True))
    started = time.perf_counter()
    n_total = len(distinct)
    if results_file is not None:
        results_file.parent.mkdir(parents=True, exist_ok=True)
    sink = open(results_file, "a") if results_file is not None else None  # noqa: SIM115
    if (
        sink is not None
        and results_file.stat().st_size
        and not results_file.read_bytes().endswith(b"\n")
    ):
        sink.write("\n")  # the last run was cut mid-line: start a fresh one

    n_resumed = n_total - len(todo)

    def record(row: dict) -> None:
        done[row["key"]] = row
        if sink is not None:
            sink.write(json.dumps(row) + "\n")
            sink.flush()
        n_done = len([key for key in distinct if key in done])
        say(_progress_line(n_done, n_total, n_done - n_resumed, started))

    try:
        if len(done):
            say(f"resuming: {n_total - len(todo)} of {n_total} points already in {results_file}")
        if scheduler is not None:
            _run_dask(todo, base, scheduler, record)
        elif (workers or os.cpu_count() or 1) <= 1:
            for p in todo:
                record(evaluate(p, base))
        else:
            with cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as pool:
                futures = [pool.submit(evaluate, p, base) for p in todo]
                for fut in cf.as_completed(futures):
                    record(fut.result())
    finally:
        if sink is not None:
            sink.close()
    return [done[p.key] for p in points]


def _run_dask(
    todo: list[Point], base: dict, scheduler: str, record: Callable[[dict], None]
) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError(
            "--scheduler", scheduler, "the cluster extra installed (pip install 'walkopt[cluster]')"
        ) from None
    with Client(scheduler) as client:
        futures = client.map(evaluate, todo, base=base, pure=False)
        for fut in as_completed(futures):
            record(fut.result())
