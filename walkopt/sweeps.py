"""Push-recovery maps and parameter sweeps: many independent points, run in parallel, resumable.

A *point* is one push tolerance (one controller, direction, push time, parameters) or one viability
bound. Points are independent and deterministic, so they can run anywhere: in this process
(``workers=1``), on the local cores (``concurrent.futures`` processes, the default), or on a Dask
cluster (``scheduler="tcp://host:8786"``; the ``cluster`` extra installs ``dask[distributed]``).
The results are the same bit for bit whichever runs them (tested).

Every finished point is appended to a JSON-lines file; a sweep started again with the same file
skips the points already there, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

from walkopt.config import Params
from walkopt.exceptions import ConfigError

CONTROLLERS = ("fixed", "adaptive", "relaxed", "nonlinear")
# "relaxed": the adaptive scheme whose footstep weight drops to this γ for two steps after a
# detected push (footsteps.relaxed_weight, unless the parameters already set one).
RELAXED_WEIGHT = 1.0e4
BOUNDS = {"bound-adaptive": True, "bound-fixed": False}  # name -> footsteps free


@dataclass(frozen=True)
class Point:
    """One computation. ``kind`` is a controller (fixed | adaptive | nonlinear) for a push
    tolerance, or bound-adaptive | bound-fixed for a viability bound. ``overrides`` are the
    ``section.key=value`` settings of this point (parameter sweeps)."""

    kind: str
    direction_deg: float
    push_time: float
    overrides: tuple[str, ...] = ()

    @property
    def key(self) -> str:
        return json.dumps([self.kind, self.direction_deg, self.push_time, list(self.overrides)])


def evaluate(point: Point, base: dict) -> dict:
    """Compute one point with parameters ``base`` (``Params.to_dict()``) plus its overrides."""
    from walkopt.config import parse_override
    from walkopt.robustness import push_tolerance
    from walkopt.viability import viability_bound

    params = Params.from_dict(base)
    if point.overrides:
        params = params.with_overrides(dict(parse_override(o) for o in point.overrides))
    start = time.perf_counter()
    if point.kind in BOUNDS:
        b = viability_bound(params, point.direction_deg, point.push_time, BOUNDS[point.kind])
        value, extra = b.max_dv_mps, {"status": b.status}
    else:
        tol = push_tolerance(
            controller_params(params, point.kind), point.direction_deg, point.push_time
        )
        value, extra = tol.max_dv_mps, {"fall_reason_above": tol.first_fall_reason}
    return {**asdict(point), "overrides": list(point.overrides), "key": point.key,
            "max_dv_mps": value, "seconds": time.perf_counter() - start, **extra}  # fmt: skip


def controller_params(params: Params, kind: str) -> Params:
    """``params`` for a controller of :data:`CONTROLLERS`."""
    from dataclasses import replace

    from walkopt.scenarios import with_mode

    if kind != "relaxed":
        return with_mode(params, kind)
    p = with_mode(params, "adaptive")
    if p.footsteps.relaxed_weight == 0:
        p = replace(p, footsteps=replace(p.footsteps, relaxed_weight=RELAXED_WEIGHT))
    return p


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
    """Evaluate every point (skipping those already in ``results_file``) and return all results
    in the order of ``points``.

    Args:
        workers: local processes (default: the number of cores; 1 runs in this process).
        scheduler: address of a Dask scheduler; when given, the points run on that cluster.
    """
    points = list(points)
    base = params.to_dict()
    done = load_done(results_file)
    todo = [p for p in points if p.key not in done]
    say = progress or (lambda m: print(m, file=sys.stderr, flush=True))
    started = time.perf_counter()
    n_total = len(points)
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
        n_done = len([p for p in points if p.key in done])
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


def map_points(
    kinds: Iterable[str], directions: int = 16, push_times: Iterable[float] = ()
) -> list[Point]:
    """Points of a push-recovery map: ``directions`` evenly spread over 360°, each push time."""
    kinds = list(kinds)
    for k in kinds:
        if k not in (*CONTROLLERS, *BOUNDS):
            raise ConfigError("--controllers", k, " | ".join((*CONTROLLERS, *BOUNDS)))
    if directions < 1:
        raise ConfigError("--directions", directions, "an integer >= 1")
    angles = [round(360.0 * i / directions, 6) for i in range(directions)]
    # Grouped by push time so that a worker reuses its cached long-horizon formulation.
    return [Point(k, a, t) for t in push_times for k in kinds for a in angles]


def cycle_push_times(params: Params, cycle: int = 2) -> list[float]:
    """One push time in every sampling interval of step cycle ``cycle`` (the middle of each)."""
    from walkopt.gait.timing import GaitTiming

    t = GaitTiming.from_params(params.gait)
    start = t.single_support_start(cycle)
    return [round((start + i + 0.5) * t.T, 9) for i in range(t.n_cycle)]
