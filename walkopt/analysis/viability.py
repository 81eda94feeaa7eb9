"""The viability bound: the largest push that *any* controller could absorb under our constraints.

For a push of direction d at time t_p, take the state of the unperturbed closed loop just before the
push, with the push convention of the closed loop (:func:`walkopt.simulation.push.push_instant`,
docs/guarantees.md): at a sample instant the push of size s is felt before that sample's decision,
so the LP decides from that sample, at the pushed state; inside an interval the jerk already
applied in that interval goes on, and the state at the next sample is affine in s. From there, over the rest of the walk (to its end, standing in the
final double support), look for *any* jerks and footsteps that satisfy the constraints our MPCs
satisfy: CoP in the shrunk sole at every sample (26)-(28), relative placement, and the swing speed
(30) for every step (``all``: what a closed loop that respects (30) on the next step realises), and
that end *captured*: the capture point ξ = c + ċ/ω, ω = √(g/h), inside the last support (shrunk).
Maximising s is a linear program (every row is affine in the jerks, the footsteps and s), solved
with HiGHS through ``casadi.conic``.

With footsteps free it bounds the adaptive scheme; with footsteps fixed to the reference it bounds
the fixed scheme. A controller's push tolerance can be reported as a percentage of its bound. The
bound does not include the controllers' other fall criteria (true sole between samples, return to
the nominal gait), so it is an upper bound for them.

With ``step_timing=True`` the LP is solved for every touchdown sample of the next footstep (single
support from ``gait.single_support_min`` to ``gait.single_support_max``, never earlier than
``gait.min_reaction_time`` after the push, later phases shifted alike) and the largest bound is
kept: a bound for the controllers of ``gait.step_timing = adaptive``, which react one tick after an
interval push and choose the touchdown by cost.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from walkopt.analysis.push_tolerance import controller
from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.formulation import Formulation
from walkopt.gait.planner import ReferenceSteps
from walkopt.gait.schedule import FeetState, Schedule
from walkopt.gait.timing import GaitTiming
from walkopt.model.dynamics import LIPM, CoMState
from walkopt.simulation.closed_loop import SimulationResult
from walkopt.simulation.push import check_push_time, push_offset

S_MAX = 3.0  # m/s, beyond any push a walking LIPM survives


@dataclass(frozen=True)
class ViabilityBound:
    """Attributes: max_dv_mps (the bound [m/s]); footsteps_free; status of the LP; samples, the
    horizon the LP looked over (to the end of the walk); touchdown_s, with step timing, the
    touchdown time [s] of the next footstep that gives the bound (None otherwise)."""

    max_dv_mps: float
    footsteps_free: bool
    status: str
    samples: int
    touchdown_s: float | None = None


def viability_bound(
    params: Params,
    direction_deg: float,
    push_time: float,
    *,
    footsteps_free: bool = True,
    unperturbed: SimulationResult | None = None,
    step_timing: bool = False,
) -> ViabilityBound:
    """The largest CoM velocity change [m/s] toward ``direction_deg`` at ``push_time`` [s] from
    which the constraints can still be satisfied and the robot captured (see the module doc).

    Raises:
        ConfigError: ``push_time`` outside :func:`~walkopt.simulation.push.push_window` or a
            direction that is not finite (checked before any computation).
    """
    if not isinstance(direction_deg, (int, float, np.number)) or not math.isfinite(direction_deg):
        raise ConfigError("direction_deg", direction_deg, "a finite angle in degrees")
    kp, i_push = check_push_time(params, push_time)
    mode = "adaptive" if footsteps_free else "fixed"
    base = replace(params, footsteps=replace(params.footsteps, mode=mode))
    mpc, run = controller(base)
    unperturbed = unperturbed or run
    T = base.gait.sampling_period
    n_sub = round(T / base.simulation.fine_step)
    a = math.radians(direction_deg)
    if i_push == 0:  # at sample kp: felt before its decision, which the LP makes
        k1, tau = kp, 0.0
        x1 = unperturbed.states[kp]
        dstate = np.outer([0.0, 1.0, 0.0], [math.cos(a), math.sin(a)])  # d x̂(k1) / d s
    else:  # inside interval kp: its jerk goes on to sample kp + 1
        k1, tau = kp + 1, push_offset(push_time, kp, i_push, T, n_sub)
        model = LIPM(base.robot.com_height, base.robot.gravity)
        x_push = model.step(unperturbed.states[kp], unperturbed.jerks[kp], tau)
        x1 = model.step(x_push, unperturbed.jerks[kp], T - tau)  # (3, 2) at s = 0
        dstate = np.outer([T - tau, 1.0, 0.0], [math.cos(a), math.sin(a)])  # d x̂(k1) / d s

    nominal = GaitTiming.from_params(base.gait)
    c = nominal.known(k1)
    feet = FeetState(
        unperturbed.footsteps[: c + 1],
        unperturbed.theta[: c + 1],
        unperturbed.fine_swing[min(k1 * n_sub, len(unperturbed.fine_swing) - 1)],
    )
    state = CoMState(x1[:, 0], x1[:, 1])
    if not step_timing:
        return _bound(base, mpc.reference, nominal, k1, state, feet, dstate, footsteps_free)
    j, g = c + 1, base.gait
    if not 2 <= j < nominal.n_footsteps:  # nothing left to re-time
        return _bound(base, mpc.reference, nominal, k1, state, feet, dstate, footsteps_free)
    liftoff = nominal.liftoff(j)
    earliest = max(
        k1 + 1,
        liftoff + round(g.single_support_min / T),
        math.ceil((push_time + g.min_reaction_time) / T - 1e-9),
    )
    samples = {
        nominal.touchdown(j),
        *range(earliest, liftoff + round(g.single_support_max / T) + 1),
    }
    bounds = {
        s: _bound(base, mpc.reference, nominal.with_touchdown(j, s), k1, state, feet, dstate,
                  footsteps_free)
        for s in sorted(samples)
    }  # fmt: skip
    # A timing whose LP has no solution (a touchdown the swing foot cannot make even unpushed)
    # bounds nothing; the nominal timing is always a candidate.
    solved = [s for s, b in bounds.items() if not math.isnan(b.max_dv_mps)] or [
        nominal.touchdown(j)
    ]
    best = max(solved, key=lambda s: bounds[s].max_dv_mps)
    return replace(bounds[best], touchdown_s=best * T)


def _bound(
    base: Params,
    reference: ReferenceSteps,
    timing: GaitTiming,
    k1: int,
    state: CoMState,
    feet: FeetState,
    dstate: np.ndarray,
    footsteps_free: bool,
) -> ViabilityBound:
    """The LP from sample k1 at ``state`` (moved by ``dstate`` per m/s of push) to the end of the
    walk under ``timing``."""
    n = timing.end_sample - k1
    long = replace(
        base,
        gait=replace(base.gait, horizon=n),
        footsteps=replace(base.footsteps, swing_speed="all"),
    )
    f = _formulation(long, footsteps_free)
    schedule = Schedule(timing, reference, f.sole, base.robot.safety_margin, f.N, f.m)
    values = schedule.parameters(k1, state, feet)
    p0 = f.pack(values)

    A_w, dg_dstate, g0 = (np.array(v) for v in _lp_functions_cached(long, footsteps_free)(p0))
    column = dg_dstate @ np.concatenate([dstate[:, 0], dstate[:, 1]])  # the push moves the state
    lbg, ubg = (np.array(v).ravel() for v in f_bounds(f, p0))
    A = np.hstack([A_w, column[:, None]])
    g0 = g0.ravel()
    cost = np.zeros(A.shape[1])
    cost[-1] = -1.0  # maximise s
    lbx = np.full(A.shape[1], -np.inf)
    ubx = np.full(A.shape[1], np.inf)
    lbx[-1], ubx[-1] = 0.0, S_MAX
    solver = ca.conic(
        "viability",
        "highs",
        {"a": ca.DM(A).sparsity()},
        {"highs": {"output_flag": False}, "error_on_fail": False},
    )
    out = solver(g=cost, a=A, lba=lbg - g0, uba=ubg - g0, lbx=lbx, ubx=ubx)
    stats = solver.stats()
    value = float(np.array(out["x"]).ravel()[-1]) if stats.get("success") else float("nan")
    return ViabilityBound(value, footsteps_free, str(stats.get("return_status")), n)


def _capture_rows(f: Formulation) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Capture point of the last sample inside its (shrunk) support: rows, lower, upper."""
    h, n = f.horizon, f.N
    omega = math.sqrt(f.params.robot.gravity / f.params.robot.com_height)
    xi = h.com[n - 1, :] + h.com_velocity[n - 1, :] / omega
    d = xi - h.support_position[n - 1, :]
    rows = [nx * d[0] + ny * d[1] for nx, ny in f.sole.row_normals(h.support_theta[n - 1])]
    bounds = f.sole.row_bounds(h.p.support_offsets[n - 1, :].T)
    return (
        ca.vertcat(*rows),
        ca.vertcat(*[lo for lo, _ in bounds]),
        ca.vertcat(*[up for _, up in bounds]),
    )


@functools.lru_cache(maxsize=32)
def _formulation(params: Params, footsteps_free: bool) -> Formulation:
    return Formulation(params, footsteps_free=footsteps_free, orientations_free=False)


@functools.lru_cache(maxsize=32)
def _lp_functions_cached(params: Params, footsteps_free: bool) -> ca.Function:
    return _lp_functions(_formulation(params, footsteps_free))


def _lp_functions(f: Formulation) -> ca.Function:
    """Function(p) -> (d rows/d w, d rows/d (x̂, ŷ), rows at w = 0): every row is affine in w
    and in the state, so these give the LP exactly."""
    w, p = f.nlp.w, f.nlp.p
    state = ca.vertcat(f.horizon.p.x_hat, f.horizon.p.y_hat)
    cap, _, _ = _capture_rows(f)
    g = ca.vertcat(f.nlp.g, cap)
    zero = ca.DM.zeros(w.shape)
    return ca.Function(
        "viability_lp",
        [p],
        [
            ca.substitute(ca.jacobian(g, w), w, zero),
            ca.substitute(ca.jacobian(g, state), w, zero),
            ca.substitute(g, w, zero),
        ],
    )


def f_bounds(f: Formulation, p0: np.ndarray) -> tuple[ca.DM, ca.DM]:
    """Lower and upper bounds of every row (constraint sets, then the capture rows) at p0."""
    _, lo, up = _capture_rows(f)
    bounds = ca.Function("viability_bounds", [f.nlp.p], [lo, up])(p0)
    lbg, ubg = f.nlp.bounds(p0)
    return ca.vertcat(lbg, bounds[0]), ca.vertcat(ubg, bounds[1])
