"""Whole-body inverse kinematics: damped least squares on stacked tasks, joint limits by an
active set of clamped joints, warm-started frame to frame.

At each iteration, with task errors e_i and Jacobians J_i (world-aligned, nv columns) and weights
w_i, the step solves

    min_dq  Σ_i w_i ||J_i dq - e_i||² + λ ||dq||²        with dq_j fixed for clamped joints j,

λ = damping + error_damping · Σ_i w_i ||e_i||² (Levenberg-Marquardt),

then q ← q ⊕ dq. Any joint the step would carry past a limit is set to the limit and frozen, and
the step is solved again on the remaining joints (at most ``limit_passes`` times), so limits are
never exceeded and the tasks use the joints that are left. Tasks: both soles 6-D (position and a
flat orientation at the foot's yaw), the CoM 3-D, the pelvis 3-D orientation (flat, at the mean
yaw of the feet), the torso yaw, and a weak posture task pulling the upper body to the reference
posture (it leaves the legs and pelvis free, so it does not compete with the feet and the CoM).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkopt.simulation.progress import progress_bar
from walkopt.wholebody.robot import Humanoid


@dataclass(frozen=True)
class IKSettings:
    """Solver settings.

    Attributes:
        damping, error_damping: λ = damping + error_damping · Σ w e², the damping of the least
            squares [-] (Levenberg-Marquardt).
        weights: (feet, com, pelvis, torso, posture) task weights [-]; all tasks are met together
            when reachable, so the weights only say what gives way when not: the feet last.
        position_tolerance: a frame has converged when both feet and the CoM are this close [m] ...
        orientation_tolerance: ... and both feet are this close in orientation [rad].
        max_iterations: per frame (warm-started); the first frame gets ``first_iterations``.
        limit_passes: re-solves per iteration after clamping joints at their limits.
    """

    damping: float = 1e-6
    error_damping: float = 1e-2
    weights: tuple[float, float, float, float, float] = (100.0, 1.0, 0.1, 0.1, 1e-3)
    position_tolerance: float = 1e-5
    orientation_tolerance: float = 1e-4
    max_iterations: int = 20
    first_iterations: int = 200
    limit_passes: int = 4


@dataclass(frozen=True)
class Targets:
    """What the whole body tracks at M frames (index 0 = left foot, 1 = right foot).

    Attributes:
        times: (M,) [s].
        com: (M, 3) CoM position [m].
        foot_position: (M, 2, 3) sole-centre positions [m].
        foot_yaw: (M, 2) sole yaws [rad]; the soles are flat.
    """

    times: np.ndarray
    com: np.ndarray
    foot_position: np.ndarray
    foot_yaw: np.ndarray


@dataclass(frozen=True)
class IKTrajectory:
    """The solved motion and how well it tracks its targets, frame by frame.

    Attributes:
        times: (M,) [s].
        q: (M, nq) configurations.
        foot_position_error: (M, 2) distance of each sole from its target [m].
        foot_orientation_error: (M, 2) angle between each sole's orientation and its target [rad].
        com_error: (M,) distance of the CoM from its target [m].
        iterations: (M,) iterations used.
        converged: (M,) the frame met the tolerances of :class:`IKSettings`.
        limit_violation: (M,) largest joint-limit excess of q [rad or m]; 0 when respected.
    """

    times: np.ndarray
    q: np.ndarray
    foot_position_error: np.ndarray
    foot_orientation_error: np.ndarray
    com_error: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    limit_violation: np.ndarray

    def summary(self) -> dict:
        """Worst errors and the frames that did not converge (listed, never hidden)."""
        bad = np.flatnonzero(~self.converged)
        return {
            "frames": len(self.times),
            "max_foot_position_error_m": float(self.foot_position_error.max()),
            "max_foot_orientation_error_rad": float(self.foot_orientation_error.max()),
            "max_com_error_m": float(self.com_error.max()),
            "max_limit_violation": float(self.limit_violation.max()),
            "not_converged": len(bad),
            "first_not_converged_time_s": float(self.times[bad[0]]) if len(bad) else None,
            "median_iterations": float(np.median(self.iterations)),
        }


def _yaw_rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def mean_yaw(yaws: np.ndarray) -> float:
    """Circular mean of yaws [rad] (the pelvis faces between the feet)."""
    return float(np.arctan2(np.sin(yaws).sum(), np.cos(yaws).sum()))


class WholeBodyIK:
    """Damped-least-squares IK of one humanoid (see the module docstring)."""

    def __init__(self, humanoid: Humanoid, settings: IKSettings | None = None) -> None:
        import pinocchio as pin

        self.pin = pin
        self.humanoid = humanoid
        self.settings = settings or IKSettings()
        self.model = humanoid.model
        self.data = self.model.createData()
        spec = humanoid.spec
        self.feet = (humanoid.frame_id(spec.left_sole), humanoid.frame_id(spec.right_sole))
        self.pelvis = humanoid.frame_id(spec.pelvis)
        self.torso = humanoid.frame_id(spec.torso)
        nv = self.model.nv
        # Posture task on every joint not between the pelvis and the soles (arms, head, torso
        # pitch...): the legs and free flyer stay free for the feet and the CoM.
        legs = set()
        for fid in self.feet:
            j = self.model.frames[fid].parentJoint
            while j > 1:
                legs.add(j)
                j = self.model.parents[j]
        self.posture_dofs = np.array(
            [
                self.model.joints[j].idx_v + k
                for j in range(2, self.model.njoints)
                if j not in legs
                for k in range(self.model.joints[j].nv)
            ],
            dtype=int,
        )
        self.q_posture = humanoid.q_posture
        # Limits in the tangent space of the actuated joints (free flyer unbounded).
        self.lower = self.model.lowerPositionLimit
        self.upper = self.model.upperPositionLimit
        self.bounded_v = np.array(
            [
                (self.model.joints[j].idx_v + k, self.model.joints[j].idx_q + k)
                for j in range(2, self.model.njoints)
                if self.model.joints[j].nq == self.model.joints[j].nv
                for k in range(self.model.joints[j].nv)
            ],
            dtype=int,
        )
        self._nv = nv

    def _tasks(
        self, q: np.ndarray, com: np.ndarray, feet_p: np.ndarray, feet_yaw: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """Stacked (J (r, nv), e (r,), row weights (r,)) and the current errors."""
        pin, model, data = self.pin, self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        Jcom = pin.jacobianCenterOfMass(model, data, q, False)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        wf, wc, wp, wt, wq = self.settings.weights
        rows_J, rows_e, rows_w = [], [], []
        pos_err, rot_err = np.zeros(2), np.zeros(2)
        for i, fid in enumerate(self.feet):
            M = data.oMf[fid]
            R_target = _yaw_rotation(feet_yaw[i])
            e_p = feet_p[i] - M.translation
            e_r = M.rotation @ pin.log3(M.rotation.T @ R_target)
            pos_err[i], rot_err[i] = np.linalg.norm(e_p), np.linalg.norm(e_r)
            rows_J.append(pin.getFrameJacobian(model, data, fid, frame))
            rows_e.append(np.concatenate([e_p, e_r]))
            rows_w.append(np.full(6, wf))
        e_c = com - data.com[0]
        rows_J.append(Jcom)
        rows_e.append(e_c)
        rows_w.append(np.full(3, wc))
        yaw = mean_yaw(np.asarray(feet_yaw))
        M = data.oMf[self.pelvis]
        rows_J.append(pin.getFrameJacobian(model, data, self.pelvis, frame)[3:])
        rows_e.append(M.rotation @ pin.log3(M.rotation.T @ _yaw_rotation(yaw)))
        rows_w.append(np.full(3, wp))
        Rt = data.oMf[self.torso].rotation
        torso_yaw = np.arctan2(Rt[1, 0], Rt[0, 0])
        rows_J.append(pin.getFrameJacobian(model, data, self.torso, frame)[5:6])
        rows_e.append(np.array([np.angle(np.exp(1j * (yaw - torso_yaw)))]))
        rows_w.append(np.array([wt]))
        Jq = np.zeros((len(self.posture_dofs), self._nv))
        Jq[np.arange(len(self.posture_dofs)), self.posture_dofs] = 1.0
        rows_J.append(Jq)
        rows_e.append(pin.difference(model, q, self.q_posture)[self.posture_dofs])
        rows_w.append(np.full(len(self.posture_dofs), wq))
        errors = {"foot_position": pos_err, "foot_orientation": rot_err, "com": np.linalg.norm(e_c)}
        return np.vstack(rows_J), np.concatenate(rows_e), np.concatenate(rows_w), errors

    def _step(self, q: np.ndarray, J: np.ndarray, e: np.ndarray, w: np.ndarray) -> np.ndarray:
        """One damped least-squares step from q, with joints clamped at their limits frozen."""
        pin, model = self.pin, self.model
        nv = self._nv
        free = np.ones(nv, dtype=bool)
        dq = np.zeros(nv)
        # Levenberg-Marquardt damping grows with the error: tiny near a solution (exact
        # tracking), large when the targets are out of reach (a fall), where plain DLS would
        # throw the legs through their singular stretched posture.
        lam = self.settings.damping + self.settings.error_damping * float(w @ (e * e))
        for _ in range(self.settings.limit_passes + 1):
            Jf = J[:, free]
            rhs = e - J[:, ~free] @ dq[~free]
            H = Jf.T @ (w[:, None] * Jf) + lam * np.eye(Jf.shape[1])
            dq[free] = np.linalg.solve(H, Jf.T @ (w * rhs))
            q_new = pin.integrate(model, q, dq)
            iv, iq = self.bounded_v[:, 0], self.bounded_v[:, 1]
            over = (q_new[iq] > self.upper[iq]) | (q_new[iq] < self.lower[iq])
            newly = over & free[iv]
            if not newly.any():
                break
            # Freeze the offending joints exactly at their limits and re-solve the rest.
            target = np.clip(q_new[iq], self.lower[iq], self.upper[iq])
            dq[iv[newly]] = target[newly] - q[iq[newly]]
            free[iv[newly]] = False
        q_new = pin.integrate(model, q, dq)
        iq = self.bounded_v[:, 1]
        q_new[iq] = np.clip(q_new[iq], self.lower[iq], self.upper[iq])  # rounding only
        return q_new

    def solve_frame(
        self,
        q: np.ndarray,
        com: np.ndarray,
        feet_p: np.ndarray,
        feet_yaw: np.ndarray,
        max_iterations: int,
    ) -> tuple[np.ndarray, dict, int, bool]:
        """Iterate from q (nq,) toward one frame's targets; returns (q, errors, iterations, ok)."""
        s = self.settings
        for it in range(max_iterations + 1):
            J, e, w, err = self._tasks(q, com, feet_p, feet_yaw)
            ok = (
                err["foot_position"].max() <= s.position_tolerance
                and err["com"] <= s.position_tolerance
                and err["foot_orientation"].max() <= s.orientation_tolerance
            )
            if ok or it == max_iterations:
                return q, err, it, ok
            q = self._step(q, J, e, w)
        raise AssertionError("unreachable")

    def solve(self, targets: Targets, q0: np.ndarray | None = None) -> IKTrajectory:
        """Track ``targets`` frame by frame, each frame warm-started from the previous one."""
        q = (self.q_posture if q0 is None else q0).copy()
        if q0 is None:  # move the posture over the first frame's feet before iterating
            q[:2] += targets.foot_position[0, :, :2].mean(axis=0)
        M = len(targets.times)
        out_q = np.zeros((M, self.model.nq))
        pos_err, rot_err = np.zeros((M, 2)), np.zeros((M, 2))
        com_err, iters = np.zeros(M), np.zeros(M, dtype=int)
        conv = np.zeros(M, dtype=bool)
        with progress_bar(M, "IK", unit="frame") as bar:
            for i in range(M):
                n = self.settings.first_iterations if i == 0 else self.settings.max_iterations
                q, err, iters[i], conv[i] = self.solve_frame(
                    q, targets.com[i], targets.foot_position[i], targets.foot_yaw[i], n
                )
                out_q[i] = q
                pos_err[i], rot_err[i], com_err[i] = (
                    err["foot_position"],
                    err["foot_orientation"],
                    err["com"],
                )
                bar.update()
        iq = self.bounded_v[:, 1]
        excess = np.maximum(out_q[:, iq] - self.upper[iq], self.lower[iq] - out_q[:, iq])
        return IKTrajectory(
            times=targets.times,
            q=out_q,
            foot_position_error=pos_err,
            foot_orientation_error=rot_err,
            com_error=com_err,
            iterations=iters,
            converged=conv,
            limit_violation=np.maximum(excess.max(axis=1), 0.0),
        )
