"""The unit of push-recovery maps and parameter sweeps: a *point* is one push tolerance (one
controller, direction, push time, parameters) or one viability bound. Points are independent and
deterministic; :mod:`walkopt.analysis.parallel` runs many of them.

A point's result is filed under :func:`point_key`: a hash of everything that determines it (the
point, its complete resolved parameters and :func:`code_version`), so a results file never serves
a result computed for other parameters or by other code (docs/guarantees.md, "Resumable results").
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from walkopt.analysis.controller_kinds import controller_params
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.analysis.viability import viability_bound
from walkopt.config import Params, parse_override
from walkopt.simulation.fast_loop import choose_loop
from walkopt.simulation.push import Push, check_push_time

# name -> footsteps free; "bound-timing" also enumerates the next touchdown (step timing).
BOUNDS = {"bound-adaptive": True, "bound-fixed": False, "bound-timing": True}

# The sources whose code computes a point (walkopt/...): a change to any of them changes
# code_version() and so every point key.
CODE_SOURCES = (
    "config.py",
    "default.toml",
    "model",
    "geometry",
    "gait",
    "formulation",
    "solvers",
    "codegen",
    "controllers",
    "simulation",
    "analysis/controller_kinds.py",
    "analysis/points.py",
    "analysis/push_tolerance.py",
    "analysis/viability.py",
)
# The C sources (codegen/: templates, solver) compute points too: hashed with the Python ones.
C_SOURCES = ("codegen/sources",)


@dataclass(frozen=True)
class Point:
    """One computation. ``kind`` is a controller (fixed | adaptive | relaxed | nonlinear | timing)
    for a push tolerance, or bound-adaptive | bound-fixed | bound-timing for a viability bound. ``overrides`` are the
    ``section.key=value`` settings of this point (parameter sweeps). ``loop``: the closed loop of a
    push tolerance's runs, auto | fast | python (:func:`~walkopt.simulation.fast_loop.choose_loop`)."""

    kind: str
    direction_deg: float
    push_time: float
    overrides: tuple[str, ...] = ()
    loop: str = "auto"

    @property
    def label(self) -> str:
        """The point in words, for people (its result key is :func:`point_key`)."""
        return json.dumps([self.kind, self.direction_deg, self.push_time, list(self.overrides)])


@functools.cache
def code_version() -> str:
    """SHA-256 (16 hex digits) of the walkopt sources in :data:`CODE_SOURCES` and the C sources
    in :data:`C_SOURCES`."""
    root = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    c_files = [f for e in C_SOURCES for f in sorted((root / e).rglob("*.[ch]"))]
    for entry in CODE_SOURCES:
        path = root / entry
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for f in files + (c_files if entry == "codegen" else []):
            digest.update(f.relative_to(root).as_posix().encode() + b"\0")
            digest.update(f.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def resolved_params(point: Point, base: dict) -> Params:
    """The complete parameters the point runs with: ``base`` (``Params.to_dict()``), then the
    point's overrides, then its controller's settings."""
    params = Params.from_dict(base)
    if point.overrides:
        params = params.with_overrides(dict(parse_override(o) for o in point.overrides))
    return params if point.kind in BOUNDS else controller_params(params, point.kind)


def check_point(point: Point, base: dict) -> None:
    """Raise :class:`~walkopt.exceptions.ConfigError` for a point that cannot be computed: a push
    time outside the walk (:func:`~walkopt.simulation.push.check_push_time`) or a direction that
    is not finite. Cheap: no MPC is built."""
    params = resolved_params(point, base)
    check_push_time(params, point.push_time)
    Push.from_direction(point.push_time, point.direction_deg, 0.0)


def point_loop(point: Point, base: dict) -> str:
    """The closed loop that computes ``point``: fast | python (a bound's unperturbed run is the
    Python loop's)."""
    if point.kind in BOUNDS:
        return "python"
    return choose_loop(resolved_params(point, base), point.loop)


def point_key(point: Point, base: dict, code: str | None = None) -> str:
    """The result key of ``point``: a hash of the point, its :func:`resolved_params`, the loop
    that computes it (:func:`point_loop`: the two solve with different solvers) and the code
    version (default :func:`code_version`)."""
    payload = {
        "point": [point.kind, point.direction_deg, point.push_time, list(point.overrides)],
        "params": resolved_params(point, base).to_dict(),
        "code": code_version() if code is None else code,
    }
    loop = point_loop(point, base)
    if loop != "python":  # keys of Python-loop points as before the fast loop existed
        payload["loop"] = loop
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def evaluate(point: Point, base: dict) -> dict:
    """Compute one point with parameters ``base`` (``Params.to_dict()``) plus its overrides."""
    params = resolved_params(point, base)
    start = time.perf_counter()
    if point.kind in BOUNDS:
        b = viability_bound(
            params,
            point.direction_deg,
            point.push_time,
            footsteps_free=BOUNDS[point.kind],
            step_timing=point.kind == "bound-timing",
        )
        value, extra = b.max_dv_mps, {"status": b.status, "loop": "python"}
    else:
        tol = push_tolerance(
            params, point.direction_deg, point.push_time, bar=False, loop=point.loop
        )
        value = tol.max_dv_mps
        extra = {"fall_reason_above": tol.first_fall_reason, "loop": tol.loop, "runs": tol.runs}
    return {**asdict(point), "overrides": list(point.overrides), "max_dv_mps": value,
            "seconds": time.perf_counter() - start, **extra}  # fmt: skip
