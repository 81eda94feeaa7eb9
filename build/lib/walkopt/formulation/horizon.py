"""The named symbolic quantities of one horizon, which every cost term and constraint set receives.

Decision variables (per axis, paper (16)): the N jerks and, when footsteps are free, the m future
footsteps. Everything else is a parameter of the tick, filled by :mod:`walkopt.gait.schedule`.

The support of horizon sample i is generalised from (17)/(18): its centre is

    support_position[i] = support_offset[i] + support_weights[i] @ footsteps

``support_offset`` holds the part known at this tick (``U^c x_c``: the current support foot, or the
midpoint of two known feet in a double support) and ``support_weights`` (N, m) the matrix U of the
paper, with 1/2 entries in the start and stop double supports (midpoint of two feet).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from walkopt.model.predictions import Predictions


@dataclass(frozen=True)
class ParameterSymbols:
    """The tick's parameters as CasADi symbols; shapes with N samples, m footsteps, V sole edges.

    Attributes:
        x_hat, y_hat: (3,) CoM state per axis [m, m/s, m/s²].
        support_offset: (N, 2) known part of each sample's support centre [m].
        support_weights: (N, m) weight of each future footstep in each sample's support centre.
        support_theta: (N,) planned yaw of each sample's support polygon [rad].
        support_theta_weights: (N, m) one-hot: the future footstep whose yaw orients sample i's
            polygon (zero rows for known feet); used when orientations are free.
        support_offsets: (N, V) edge offsets of each sample's support polygon, margin included [m].
        footstep_ref: (m, 2) reference positions of the future footsteps [m].
        footstep_theta: (m,) planned yaw of the future footsteps [rad].
        step_side: (m,) +1 if the footstep is a left foot, −1 if right.
        previous_foot: (2,) position of the last footstep on the ground [m].
        previous_theta: (1,) its yaw [rad].
        swing_origin: (2,) where the foot of the next footstep is now (in the air or not) [m].
        swing_time: (m,) time each footstep's foot has left to reach it, from now or lift-off [s].
    """

    x_hat: ca.SX
    y_hat: ca.SX
    support_offset: ca.SX
    support_weights: ca.SX
    support_theta: ca.SX
    support_theta_weights: ca.SX
    support_offsets: ca.SX
    footstep_ref: ca.SX
    footstep_theta: ca.SX
    step_side: ca.SX
    previous_foot: ca.SX
    previous_theta: ca.SX
    swing_origin: ca.SX
    swing_time: ca.SX

    @staticmethod
    def create(N: int, m: int, V: int) -> ParameterSymbols:
        """Fresh symbols for horizon N, m future footsteps and a V-edge sole."""
        shapes = ParameterSymbols.shapes(N, m, V)
        return ParameterSymbols(**{k: ca.SX.sym(k, *s) for k, s in shapes.items()})

    @staticmethod
    def shapes(N: int, m: int, V: int) -> dict[str, tuple[int, int]]:
        """Name -> (rows, columns) of every parameter, in Function input order."""
        return {
            "x_hat": (3, 1),
            "y_hat": (3, 1),
            "support_offset": (N, 2),
            "support_weights": (N, m),
            "support_theta": (N, 1),
            "support_theta_weights": (N, m),
            "support_offsets": (N, V),
            "footstep_ref": (m, 2),
            "footstep_theta": (m, 1),
            "step_side": (m, 1),
            "previous_foot": (2, 1),
            "previous_theta": (1, 1),
            "swing_origin": (2, 1),
            "swing_time": (m, 1),
        }

    def as_dict(self) -> dict[str, ca.SX]:
        return {k: getattr(self, k) for k in self.shapes(1, 1, 1)}


@dataclass(frozen=True)
class Horizon:
    """What cost terms and constraint sets see: symbolic (N, 2) trajectories, column 0 = x, 1 = y.

    Attributes:
        N, m: samples in the horizon, future footsteps.
        sampling_period: T [s].
        jerk: (N, 2) CoM jerks X⃛_k [m/s³] (decision variables).
        com, com_velocity, com_acceleration: (N, 2) at samples k+1 … k+N, by (5)-(6).
        cop: (N, 2) CoP Z_{k+1} by (7) [m].
        footsteps: (m, 2) future footsteps: decision variables, or ``p.footstep_ref`` when fixed.
        footstep_theta: (m,) yaw of the future footsteps: parameters (the planner's) in the linear
            MPC, decision variables in the nonlinear one.
        footsteps_free: whether ``footsteps`` are decision variables.
        orientations_free: whether ``footstep_theta`` are decision variables.
        support_theta: (N,) yaw of each sample's support polygon (follows ``footstep_theta``).
        support_position: (N, 2) support centre of each sample with the actual footsteps (17).
        support_position_ref: (N, 2) the same with the reference footsteps (18).
        p: the tick's parameters.
        decision: the decision vector u of (16) as one column.
    """

    N: int
    m: int
    sampling_period: float
    jerk: ca.SX
    com: ca.SX
    com_velocity: ca.SX
    com_acceleration: ca.SX
    cop: ca.SX
    footsteps: ca.SX
    footstep_theta: ca.SX
    footsteps_free: bool
    orientations_free: bool
    support_theta: ca.SX
    support_position: ca.SX
    support_position_ref: ca.SX
    p: ParameterSymbols
    decision: ca.SX

    @staticmethod
    def build(
        pred: Predictions,
        T: float,
        m: int,
        V: int,
        *,
        footsteps_free: bool,
        orientations_free: bool = False,
    ) -> Horizon:
        """Symbols for one horizon: u = (X⃛, X^f, Y⃛, Y^f) as in (16), or (X⃛, Y⃛) when fixed;
        the nonlinear MPC appends θ (m,)."""
        N = pred.Ppu.shape[0]
        p = ParameterSymbols.create(N, m, V)
        jx, jy = ca.SX.sym("jerk_x", N), ca.SX.sym("jerk_y", N)
        if footsteps_free:
            fx, fy = ca.SX.sym("footstep_x", m), ca.SX.sym("footstep_y", m)
            decision = ca.vertcat(jx, fx, jy, fy)
            footsteps = ca.horzcat(fx, fy)
        else:
            decision = ca.vertcat(jx, jy)
            footsteps = p.footstep_ref
        theta = p.footstep_theta
        support_theta = p.support_theta
        if orientations_free:
            theta = ca.SX.sym("theta", m)
            decision = ca.vertcat(decision, theta)
            support_theta = p.support_theta + p.support_theta_weights @ (theta - p.footstep_theta)
        state = ca.horzcat(p.x_hat, p.y_hat)
        jerk = ca.horzcat(jx, jy)

        def predict(Ps, Pu):
            return ca.DM(Ps) @ state + ca.DM(Pu) @ jerk

        return Horizon(
            N=N,
            m=m,
            sampling_period=T,
            jerk=jerk,
            com=predict(pred.Pps, pred.Ppu),
            com_velocity=predict(pred.Pvs, pred.Pvu),
            com_acceleration=predict(pred.Pas, pred.Pau),
            cop=predict(pred.Pzs, pred.Pzu),
            footsteps=footsteps,
            footstep_theta=theta,
            footsteps_free=footsteps_free,
            orientations_free=orientations_free,
            support_theta=support_theta,
            support_position=p.support_offset + p.support_weights @ footsteps,
            support_position_ref=p.support_offset + p.support_weights @ p.footstep_ref,
            p=p,
            decision=decision,
        )
