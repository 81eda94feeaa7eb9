"""The tick's parameters: from the time in the gait and the feet on the ground, fill the inputs
of the QP Function (:class:`walkopt.formulation.ParameterSymbols`).

This is where U^c x_c and U of (17)/(18) are made: each horizon sample's support is one footstep
(a known foot or a future one) or, in the start and stop double supports, the midpoint of two.

It is done in two parts, each written once and shared by the Python MPC and the generated C:

- :meth:`Schedule.layout`, everything positional (which footsteps support which sample, the swing
  times, which reference row each future footstep takes, padding included), as a
  :class:`TickLayout` of numbers. The generator writes the layouts of the walk as C tables.
- :func:`tick_function`, the arithmetic from a layout, the CoM state, the landed feet and the
  reference footsteps to the parameter values: one CasADi Function, evaluated here and generated
  to C (``walkopt_tick_parameters``).

The footsteps a tick refers to are its *slots*: slot 0 and 1 are the landed F_{c-1} and F_c, slots
2 … m + 1 the future F_{c+1} … F_{c+m}.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.gait.planner import ReferenceSteps, plan_reference_steps
from walkopt.gait.timing import GaitTiming
from walkopt.geometry.sole import Sole
from walkopt.model.dynamics import CoMState


@dataclass(frozen=True)
class FeetState:
    """The feet at a tick.

    Attributes:
        positions: (c + 1, 2) footsteps F_0 … F_c that have landed [m].
        theta: (c + 1,) their yaw [rad].
        swing_position: (2,) where the foot of the next footstep F_{c+1} is now [m].
    """

    positions: np.ndarray
    theta: np.ndarray
    swing_position: np.ndarray


LANDED_SLOTS = 2  # F_{c-1}, F_c: the only landed feet a support can include


@dataclass(frozen=True)
class TickLayout:
    """What is positional in a tick's parameters, as numbers (S = 2 + m slots, see the module).

    Attributes:
        sample: k, the tick's sample.
        landed: c, the last footstep on the ground.
        share: (N, S) weight of each slot in sample i's support centre (1, or 1/2 in double
            support).
        yaw_of: (N, S) one-hot: the slot whose yaw orients sample i's polygon.
        pair: (N, S) in double support on (a, b), +1 at b and −1 at a (p_b − p_a = pair @ p);
            zero in single support.
        reference_rows: (m,) reference row of F_{c+1} … F_{c+m} (steps in place past the end).
        step_side: (m,) +1 left, −1 right, of F_{c+1} … F_{c+m}.
        swing_time: (m,) time each footstep's foot has left to reach it [s].
    """

    sample: int
    landed: int
    share: np.ndarray
    yaw_of: np.ndarray
    pair: np.ndarray
    reference_rows: np.ndarray
    step_side: np.ndarray
    swing_time: np.ndarray


_TICK_FUNCTIONS: dict[tuple, ca.Function] = {}


def tick_function(sole: Sole, margin: float, N: int, m: int) -> ca.Function:
    """The parameter values of a tick from its layout (cached per sole, margin, N, m).

    Inputs: ``com_x``, ``com_y`` (3,), the CoM state; ``slots`` (S, 3), x, y [m] and yaw [rad] of
    each slot's footstep (landed, or its reference row); ``swing`` (2,), where the swing foot is
    [m]; and the layout's ``share``, ``yaw_of``, ``pair`` (N, S), ``sides`` (its ``step_side``)
    and ``time_left`` (its ``swing_time``) (m,). Outputs: the
    parameters of :class:`walkopt.formulation.ParameterSymbols`, in its order, and ``p``, all of
    them stacked column-major (the vector the generated C passes to the QP data)::

        support_offset = share[:, :2] @ slots[:2, :2]        support_weights = share[:, 2:]
        support_theta  = yaw_of @ slots[:, 2]                support_theta_weights = yaw_of[:, 2:]
        support_offsets[i] = b − margin + extension(R(θ_i)ᵀ (pair[i] @ slots[:, :2]))
    """
    key = (sole.vertices.tobytes(), float(margin), N, m)
    if key in _TICK_FUNCTIONS:
        return _TICK_FUNCTIONS[key]
    S = LANDED_SLOTS + m
    x_hat, y_hat = ca.SX.sym("x_hat", 3), ca.SX.sym("y_hat", 3)
    slots, origin = ca.SX.sym("slots", S, 3), ca.SX.sym("swing_origin", 2)
    share, yaw_of, pair = (ca.SX.sym(n, N, S) for n in ("share", "yaw_of", "pair"))
    side, swing_time = ca.SX.sym("step_side", m), ca.SX.sym("swing_time", m)
    positions, yaws = slots[:, :2], slots[:, 2]
    theta = ca.mtimes(yaw_of, yaws)
    base = sole.shrunk(margin)
    bounds = []
    for i in range(N):
        d = ca.mtimes(pair[i, :], positions).T  # p_b − p_a (world), zero in single support
        c, s = ca.cos(theta[i]), ca.sin(theta[i])
        v = ca.vertcat(c * d[0] + s * d[1], -s * d[0] + c * d[1])  # R(θ_i)ᵀ d
        bounds.append((ca.DM(base) + sole.double_support_extension(v)).T)
    values = {
        "x_hat": x_hat,
        "y_hat": y_hat,
        "support_offset": ca.mtimes(share[:, :LANDED_SLOTS], positions[:LANDED_SLOTS, :]),
        "support_weights": share[:, LANDED_SLOTS:],
        "support_theta": theta,
        "support_theta_weights": yaw_of[:, LANDED_SLOTS:],
        "support_offsets": ca.vertcat(*bounds),
        "footstep_ref": positions[LANDED_SLOTS:, :],
        "footstep_theta": yaws[LANDED_SLOTS:],
        "step_side": side,
        "previous_foot": positions[LANDED_SLOTS - 1, :].T,
        "previous_theta": yaws[LANDED_SLOTS - 1],
        "swing_origin": origin,
        "swing_time": swing_time,
    }
    stacked = ca.vertcat(*(ca.vec(v) for v in values.values()))
    f = ca.Function(
        "walkopt_tick_parameters",
        [x_hat, y_hat, slots, origin, share, yaw_of, pair, side, swing_time],
        [*values.values(), stacked],
        ["com_x", "com_y", "slots", "swing", "share", "yaw_of", "pair", "sides", "time_left"],
        [*values, "p"],
    )
    _TICK_FUNCTIONS[key] = f
    return f


@dataclass(frozen=True)
class Schedule:
    """Builds the parameter values of the tick at sample k.

    Attributes:
        timing: gait timing.
        reference: planned footsteps.
        sole: the sole polygon.
        margin: safety margin [m].
        N, m: horizon samples and future footsteps of the formulation.
    """

    timing: GaitTiming
    reference: ReferenceSteps
    sole: Sole
    margin: float
    N: int
    m: int

    @staticmethod
    def from_params(params: Params, sole: Sole, N: int, m: int) -> Schedule:
        """The schedule of ``params``' gait and reference steps, for a formulation of N samples
        and m future footsteps over the polygon ``sole``."""
        timing = GaitTiming.from_params(params.gait)
        reference = plan_reference_steps(params.gait, params.footsteps, params.robot)
        return Schedule(timing, reference, sole, params.robot.safety_margin, N, m)

    def initial_state(self) -> tuple[CoMState, FeetState]:
        """CoM at rest between the two starting feet, both feet on the ground."""
        p = self.reference.positions[:2]
        com = CoMState.at_rest(*p.mean(axis=0))
        return com, FeetState(p.copy(), self.reference.theta[:2].copy(), p[0].copy())

    def _swing_time(self, k: int, j: int) -> float:
        """Time [s] the foot of footstep j has left to reach it at sample k: from now, or from its
        lift-off if later. Steps in place past the stop get a full swing (they never happen)."""
        t = self.timing
        if j >= t.n_footsteps:
            return t.n_single * t.T
        return (t.touchdown(j) - max(k, t.liftoff(j))) * t.T

    def layout(self, k: int) -> TickLayout:
        """The positional part of the tick at sample ``k`` (0 <= k <= the walk's last sample)."""
        t, ref, N, m = self.timing, self.reference, self.N, self.m
        if not (isinstance(k, (int, np.integer)) and 0 <= k <= t.end_sample):
            raise ConfigError(
                "sample k", k, f"an integer from 0 to {t.end_sample} (the walk's samples)"
            )
        c = t.known(k)
        first = c - LANDED_SLOTS + 1  # footstep of slot 0
        S = LANDED_SLOTS + m
        share, yaw_of, pair = np.zeros((N, S)), np.zeros((N, S)), np.zeros((N, S))
        for i in range(N):
            support = [j - first for j in t.support(k + 1 + i).footsteps]
            if min(support) < 0 or max(support) >= S:
                raise ConfigError("horizon", f"support {support} at sample {k}", f"slots 0 … {S}")
            share[i, support] += 1.0 / len(support)
            yaw_of[i, support[0]] = 1.0
            if len(support) == 2:
                pair[i, support[1]] += 1.0
                pair[i, support[0]] -= 1.0
        n = len(ref.theta)
        future = np.arange(c + 1, c + 1 + m)
        rows = np.where(future < n, future, n - 2 + (future - n) % 2)  # steps in place
        return TickLayout(
            sample=int(k),
            landed=c,
            share=share,
            yaw_of=yaw_of,
            pair=pair,
            reference_rows=rows,
            step_side=ref.side[rows].astype(float),
            swing_time=np.array([self._swing_time(k, j) for j in future]),
        )

    def slots(self, layout: TickLayout, feet: FeetState) -> np.ndarray:
        """(S, 3) x, y [m] and yaw [rad] of the tick's slots: F_{c-1}, F_c landed, then the
        reference rows of the future footsteps."""
        c = layout.landed
        if len(feet.positions) - 1 != c:
            raise ConfigError(
                "feet.positions",
                f"{len(feet.positions)} landed footsteps",
                f"{c + 1} at sample k = {layout.sample}",
            )
        landed = slice(c - LANDED_SLOTS + 1, c + 1)
        rows = layout.reference_rows
        return np.vstack(
            [
                np.column_stack([feet.positions[landed], feet.theta[landed]]),
                np.column_stack([self.reference.positions[rows], self.reference.theta[rows]]),
            ]
        )

    def parameters(self, k: int, state: CoMState, feet: FeetState) -> dict[str, np.ndarray]:
        """Values of every QP input at sample ``k`` (shapes of ``ParameterSymbols.shapes``)."""
        layout = self.layout(k)
        f = tick_function(self.sole, self.margin, self.N, self.m)
        out = f(
            com_x=state.x,
            com_y=state.y,
            slots=self.slots(layout, feet),
            swing=np.asarray(feet.swing_position, dtype=float),
            share=layout.share,
            yaw_of=layout.yaw_of,
            pair=layout.pair,
            sides=layout.step_side,
            time_left=layout.swing_time,
        )
        shapes = {"x_hat", "y_hat", "support_theta", "footstep_theta", "step_side"}
        shapes |= {"previous_foot", "previous_theta", "swing_origin", "swing_time"}
        return {
            n: np.array(v).ravel() if n in shapes else np.array(v)
            for n, v in out.items()
            if n != "p"
        }
