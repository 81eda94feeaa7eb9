"""The controllers that studies (push tolerance, maps, sweeps, comparisons) name, as parameters."""

from __future__ import annotations

from dataclasses import replace

from walkopt.config import Params
from walkopt.simulation.scenarios import with_mode, with_timing

CONTROLLERS = ("fixed", "adaptive", "relaxed", "nonlinear", "timing")
# "fixed" and "nonlinear" keep the nominal timing whatever gait.step_timing says; "timing" is the
# adaptive scheme that also chooses the next touchdown after a detected push (gait.step_timing =
# adaptive); "adaptive" and "relaxed" follow the parameters' gait.step_timing.
# "relaxed": the adaptive scheme whose footstep weight drops to this γ for two steps after a
# detected push (footsteps.relaxed_weight, unless the parameters already set one).
RELAXED_WEIGHT = 1.0e4


def controller_params(params: Params, kind: str) -> Params:
    """``params`` for a controller of :data:`CONTROLLERS`."""
    if kind in ("fixed", "nonlinear"):
        return with_timing(params, kind, "fixed")
    if kind == "timing":
        return with_timing(params, "adaptive", "adaptive")
    if kind != "relaxed":
        return with_mode(params, kind)
    p = with_mode(params, "adaptive")
    if p.footsteps.relaxed_weight == 0:
        p = replace(p, footsteps=replace(p.footsteps, relaxed_weight=RELAXED_WEIGHT))
    return p
