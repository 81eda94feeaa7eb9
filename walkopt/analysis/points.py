"""The unit of push-recovery maps and parameter sweeps: a *point* is one push tolerance (one
controller, direction, push time, parameters) or one viability bound. Points are independent and
deterministic; :mod:`walkopt.analysis.parallel` runs many of them."""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass

from walkopt.analysis.controller_kinds import controller_params
from walkopt.analysis.push_tolerance import push_tolerance
from walkopt.analysis.viability import viability_bound
from walkopt.config import Params, parse_override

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
    params = Params.from_dict(base)
    if point.overrides:
        params = params.with_overrides(dict(parse_override(o) for o in point.overrides))
    start = time.perf_counter()
    if point.kind in BOUNDS:
        b = viability_bound(
            params, point.direction_deg, point.push_time, footsteps_free=BOUNDS[point.kind]
        )
        value, extra = b.max_dv_mps, {"status": b.status}
    else:
        tol = push_tolerance(
            controller_params(params, point.kind), point.direction_deg, point.push_time, bar=False
        )
        value, extra = tol.max_dv_mps, {"fall_reason_above": tol.first_fall_reason}
    return {**asdict(point), "overrides": list(point.overrides), "key": point.key,
            "max_dv_mps": value, "seconds": time.perf_counter() - start, **extra}  # fmt: skip
