"""Push tolerance: the largest CoM velocity change a controller recovers from, by bisection.

For a push direction and time, a run with velocity change ``dv`` is recovered when
:func:`walkopt.simulation.metrics.judge_fall` finds no fall. Recovery is assumed monotone in ``dv``
(checked at the bracket ends); the bisection stops when the bracket is narrower than ``tol``.

The runs go through the fast loop (:mod:`walkopt.simulation.fast_loop`: the closed loop and the fall
judgement in C, each run stopped at its first fall event and resumed from the run up to the push,
which every push size shares) when it supports the controller and a C compiler is present
(``loop="auto"``), else through the Python loop (:func:`~walkopt.simulation.closed_loop.simulate`,
the reference). The fast loop solves with the generated C MPC, the Python loop with
``solver.backend``; :attr:`Tolerance.loop` says which ran.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass

from walkopt.config import Params
from walkopt.controllers import MPCBase, make_mpc
from walkopt.exceptions import ConfigError
from walkopt.simulation.closed_loop import SimulationResult, simulate
from walkopt.simulation.fast_loop import FastLoop, choose_loop
from walkopt.simulation.metrics import judge_fall, sole_distances
from walkopt.simulation.progress import progress_bar
from walkopt.simulation.push import Push, check_push_time, mass_ratio_of_dv

DV_MAX = 1.5  # m/s, upper end of the bisection bracket
TOL = 0.005  # m/s, the bisection stops once the bracket is narrower


@dataclass(frozen=True)
class Tolerance:
    """Attributes: max_dv_mps, the largest recovered velocity change [m/s]; mass_ratio, the ball
    mass ratio giving it; first_fall_reason, why the smallest failing push fell; runs; loop, the
    closed loop that ran them (fast | python)."""

    max_dv_mps: float
    mass_ratio: float
    first_fall_reason: str | None
    runs: int
    loop: str = "python"


@functools.lru_cache(maxsize=16)
def controller(params: Params) -> tuple[MPCBase, SimulationResult]:
    """The MPC of ``params`` and its unperturbed run, built once per process (sweeps evaluate
    many points with the same parameters). Runs are deterministic, so sharing is safe."""
    mpc = make_mpc(params)
    return mpc, simulate(params, mpc=mpc)


@functools.lru_cache(maxsize=16)
def fast_controller(params: Params) -> tuple[FastLoop, SimulationResult]:
    """The fast loop of ``params`` and its unperturbed run, built once per process."""
    fast = FastLoop(params)
    return fast, fast.simulate()


def recovers(
    params: Params,
    push: Push,
    mpc: MPCBase | FastLoop,
    unperturbed: SimulationResult,
) -> tuple[bool, str | None]:
    """(recovered, fall reason) of one pushed run, in the fast loop when ``mpc`` is one."""
    if isinstance(mpc, FastLoop):
        fall = mpc.judge(push, unperturbed)
    else:
        result = simulate(params, push, mpc=mpc)
        fall = judge_fall(result, unperturbed, sole_distances(result))
    return (not fall.fell), fall.reason


def push_tolerance(
    params: Params,
    direction_deg: float,
    push_time: float | None = None,
    dv_max: float = DV_MAX,
    tol: float = TOL,
    progress: Callable[[str], None] | None = None,
    *,
    bar: bool | None = None,
    loop: str = "auto",
) -> Tolerance:
    """Bisect the largest recoverable ``dv`` in [0, dv_max] [m/s] for one controller.

    Progress: a bar on stderr when it is a terminal (``bar=None``; ``False``: never); when there is
    no bar, ``progress`` (if given) receives one line per run instead. ``loop``: auto | fast |
    python (:func:`~walkopt.simulation.fast_loop.choose_loop`).

    Raises:
        ConfigError: a push time outside :func:`~walkopt.simulation.push.push_window`, a direction
            that is not finite, ``dv_max`` or ``tol`` not a finite positive number (checked before
            any computation); ``loop="fast"`` for a controller the fast loop does not support.
    """
    which = choose_loop(params, loop)
    t = params.push.time if push_time is None else push_time
    check_push_time(params, t)
    Push.from_direction(t, direction_deg, 0.0)  # checks the direction
    if not isinstance(dv_max, (int, float)) or not 0 < dv_max < math.inf:
        raise ConfigError("dv_max", dv_max, "a finite number > 0 [m/s]")
    if not isinstance(tol, (int, float)) or not 0 < tol < math.inf:
        raise ConfigError("tol", tol, "a finite number > 0 [m/s]")
    if which == "fast":
        try:
            mpc, unperturbed = fast_controller(params)
        except ConfigError as e:  # the C does not build here: the reference loop, said so
            if loop == "fast":
                raise
            warnings.warn(f"fast loop unavailable, Python loop used: {e}", stacklevel=2)
            which = "python"
    if which == "python":
        mpc, unperturbed = controller(params)
    lo, hi, runs, reason = 0.0, dv_max, 0, None
    total = 1 + max(0, math.ceil(math.log2(dv_max / tol)))
    label = f"{params.footsteps.mode} {direction_deg:g} deg"
    with progress_bar(total, label, show=bar) as shown:
        ok, why = recovers(params, Push.from_direction(t, direction_deg, hi), mpc, unperturbed)
        runs += 1
        shown.update()
        if ok:
            return Tolerance(hi, mass_ratio_of_dv(hi, params.robot.gravity), None, runs, which)
        reason = why
        while hi - lo > tol:
            mid = (lo + hi) / 2
            ok, why = recovers(params, Push.from_direction(t, direction_deg, mid), mpc, unperturbed)
            runs += 1
            if ok:
                lo = mid
            else:
                hi, reason = mid, why
            shown.set_postfix_str(f"[{lo:.3f}, {hi:.3f}] m/s", refresh=False)
            shown.update()
            if progress and shown.disable:
                progress(
                    f"  {params.footsteps.mode:8s} dir {direction_deg:5.1f} deg: "
                    f"[{lo:.3f}, {hi:.3f}] m/s after {runs} runs"
                )
    return Tolerance(lo, mass_ratio_of_dv(lo, params.robot.gravity), reason, runs, which)
