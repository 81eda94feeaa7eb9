"""The closed loop of :func:`~walkopt.simulation.closed_loop.simulate` run whole in generated C.

``walkopt_loop.c`` (``codegen/templates``, built into the same shared library as the C MPC) runs a
walk in one call: every tick ``walkopt_lmpc_step`` (the solver of ``solver.backend = c``), the
exact LIPM on the fine grid, the push (:mod:`walkopt.simulation.push`'s convention), the swing
foot, the touchdowns and the divergence stop, each written as in ``closed_loop.py``, which stays the
readable reference: :meth:`FastLoop.simulate` returns the same :class:`SimulationResult` as
``simulate(params, push, mpc=CMPC(params))`` (tests/test_fast_loop.py: to 1e-12).

For push tolerances, :meth:`FastLoop.judge` also runs :func:`~walkopt.simulation.metrics.judge_fall`
in C (the true CoP on the fine grid, the return to the unperturbed run) and stops the run at the
first fall event; the run up to the push, the same for every push size, is computed once and
resumed from a copy of the C state.

Only what the C MPC solves is supported (:func:`fast_loop_unsupported`): the linear MPC with
adaptive footsteps, the constant Hessian (``footsteps.com_reference = reference``), no relaxed
footstep weight and the fixed gait timing. Everything else runs in the Python loop.
"""

from __future__ import annotations

import ctypes
import shutil

import numpy as np

from walkopt.config import Params
from walkopt.controllers.c import CMPC, FALLBACKS, reference_rows
from walkopt.exceptions import ConfigError
from walkopt.geometry.sole import Sole
from walkopt.model.dynamics import LIPM
from walkopt.simulation.closed_loop import SimulationResult
from walkopt.simulation.metrics import SOLE_TOLERANCE_M, FallReport
from walkopt.simulation.push import Push, check_push_time, push_offset
from walkopt.solvers.status import status_text

# The loops a study can run: "fast" (this module), "python" (closed_loop.simulate); "auto" picks
# the fast one when it supports the parameters and a C compiler is present.
LOOPS = ("auto", "fast", "python")
EVENTS = {1: "com_diverged", 2: "cop_outside_sole", 3: "not_recovered", 4: "solver_failure"}
BAD_INPUT = 3  # WALKOPT_BAD_INPUT


def fast_loop_unsupported(params: Params) -> str | None:
    """Why the fast loop cannot run ``params`` (a phrase), or None when it can."""
    f, g = params.footsteps, params.gait
    if f.mode not in ("adaptive", "fixed"):
        return f"footsteps.mode = {f.mode} (the C loop runs the linear C MPC)"
    if f.com_reference != "reference":
        return f"footsteps.com_reference = {f.com_reference} (the C MPC needs a constant Hessian)"
    if g.step_timing != "fixed":
        return f"gait.step_timing = {g.step_timing} (the C plant keeps the fixed touchdowns)"
    if shutil.which("cc") is None or shutil.which("make") is None:
        return "no C compiler (cc and make) on this machine"
    return None


def choose_loop(params: Params, loop: str = "auto") -> str:
    """``"fast"`` or ``"python"``: the loop ``loop`` (auto | fast | python) means for ``params``.

    Raises:
        ConfigError: an unknown ``loop``, or ``"fast"`` for parameters it does not support.
    """
    if loop not in LOOPS:
        raise ConfigError("--loop", loop, " | ".join(LOOPS))
    if loop == "python":
        return "python"
    reason = fast_loop_unsupported(params)
    if reason is not None and loop == "fast":
        raise ConfigError("--loop", "fast", f"parameters the C loop supports, not {reason}")
    return "python" if reason else "fast"


class FastLoop:
    """Closed-loop runs of ``params`` in C (see the module doc).

    Raises:
        ConfigError: parameters the fast loop does not support (:func:`fast_loop_unsupported`).
    """

    def __init__(self, params: Params, mpc: CMPC | None = None) -> None:
        reason = fast_loop_unsupported(params)
        if reason is not None:
            raise ConfigError("loop", "fast", f"parameters the C loop supports, not {reason}")
        self.params = params
        self.mpc = mpc or CMPC(params)
        if not isinstance(self.mpc, CMPC) or self.mpc.params != params:
            raise ConfigError("mpc", type(self.mpc).__name__, "a CMPC of the same parameters")
        self.lib = self.mpc.lib
        timing = self.mpc.timing
        self.T, self.ticks, nf = timing.T, timing.end_sample, timing.n_footsteps
        self.n_sub = round(self.T / params.simulation.fine_step)
        V = len(self.mpc.formulation.sole.offsets)
        self._structs(nf, V)
        com, feet = self.mpc.initial_state()
        self._reference = reference_rows(self.mpc.reference)  # kept alive for the C pointer
        sole = Sole.from_robot(params.robot).vertices
        self._sole = np.ascontiguousarray(sole, dtype=float)
        if self._sole.shape != (V, 2):
            raise ConfigError("robot.sole", sole.tolist(), f"{V} vertices, as the C MPC's sole")
        dp = ctypes.POINTER(ctypes.c_double)
        cfg = self._Config()
        cfg.com_x[:] = list(com.x)
        cfg.com_y[:] = list(com.y)
        for i in range(2):
            cfg.feet[i][:] = [*feet.positions[i], feet.theta[i]]
        cfg.swing[:] = list(feet.swing_position)
        cfg.reference = self._reference.ctypes.data_as(dp)
        cfg.n_reference = len(self._reference)
        cfg.n_sub = self.n_sub
        cfg.fall_distance = params.simulation.fall_distance
        cfg.push_sample = -1
        cfg.sole = self._sole.ctypes.data_as(dp)
        cfg.sole_tolerance = SOLE_TOLERANCE_M
        cfg.check_sample = -1
        cfg.return_tolerance = params.simulation.return_tolerance
        self._cfg = cfg
        size = self.lib.walkopt_loop_state_size()
        self._state = ctypes.create_string_buffer(size)
        self._snapshot: tuple[int, ctypes.Array] | None = None  # (push sample, state before it)
        F = self.ticks * self.n_sub + 1
        self._arrays = {
            "states": np.zeros((self.ticks + 1, 3, 2)),
            "jerks": np.zeros((self.ticks, 2)),
            "planned": np.zeros((self.ticks, 2)),
            "solve_time": np.zeros(self.ticks),
            "fine_time": np.zeros(F),
            "fine_com": np.zeros((F, 3, 2)),
            "fine_swing": np.zeros((F, 2)),
            "fine_step": np.zeros(F, dtype=np.intc),
        }
        ip = ctypes.POINTER(ctypes.c_int)
        rec = self._Record()
        rec.fine_capacity = F
        for name, a in self._arrays.items():
            setattr(rec, name, a.ctypes.data_as(ip if a.dtype == np.intc else dp))
        self._rec = rec
        self.model = LIPM(params.robot.com_height, params.robot.gravity)
        self.judged_ticks = 0  # MPC ticks the last judge() solved (from the copy, with reuse)

    def _structs(self, nf: int, V: int) -> None:
        """The ctypes mirrors of walkopt_loop.h's structs (the state's leading fields only)."""
        d, i = ctypes.c_double, ctypes.c_int
        dp, ip = ctypes.POINTER(d), ctypes.POINTER(i)

        class Config(ctypes.Structure):
            _fields_ = [("com_x", d * 3), ("com_y", d * 3), ("feet", (d * 3) * 2),
                        ("swing", d * 2), ("reference", dp), ("n_reference", i), ("n_sub", i),
                        ("fall_distance", d), ("push_sample", i), ("push_index", i),
                        ("push_offset", d), ("push_dv", d * 2), ("judge", i), ("sole", dp),
                        ("sole_tolerance", d), ("check_sample", i), ("check_com", d * 2),
                        ("return_tolerance", d)]  # fmt: skip

        class Record(ctypes.Structure):
            _fields_ = [("fine_capacity", i), ("states", dp), ("jerks", dp), ("planned", dp),
                        ("solve_time", dp), ("fine_time", dp), ("fine_com", dp),
                        ("fine_swing", dp), ("fine_step", ip)]  # fmt: skip

        class State(ctypes.Structure):
            _fields_ = [("sample", i), ("finished", i), ("n_landed", i), ("n_ticks", i),
                        ("n_fine", i), ("failure_sample", i), ("failure_status", i),
                        ("failure_fallback", i), ("diverged_sample", i), ("event", i),
                        ("event_time", d), ("event_value", d), ("x", d * 6),
                        ("feet", (d * 3) * nf), ("touchdown_time", d * nf),
                        ("swing", d * 2)]  # fmt: skip

        self._Config, self._Record, self._State = Config, Record, State
        self.lib.walkopt_loop_state_size.restype = ctypes.c_ulong

    def _set_push(self, push: Push | None) -> None:
        cfg = self._cfg
        if push is None:
            cfg.push_sample, cfg.push_index, cfg.push_offset = -1, 0, 0.0
            cfg.push_dv[:] = [0.0, 0.0]
            return
        if not isinstance(push, Push):
            raise ConfigError("push", push, "a walkopt Push or None")
        k, i = check_push_time(self.params, push.time)
        cfg.push_sample, cfg.push_index = k, i
        cfg.push_offset = push_offset(push.time, k, i, self.T, self.n_sub) if i > 0 else 0.0
        cfg.push_dv[:] = list(push.dv)

    def _call(self, name: str, *args: object) -> None:
        """Call C entry point ``name``; its status other than 0 is a one-line ConfigError."""
        status = getattr(self.lib, name)(*args)
        if status != 0:
            raise ConfigError(
                f"{name} (C)",
                f"status {status}, {status_text(status)}",
                "0: the C loop refused its input (a value out of its range or not finite)",
            )

    def simulate(self, push: Push | None = None) -> SimulationResult:
        """The whole walk with an optional push: what ``simulate(params, push, mpc=CMPC(params))``
        returns (solve_times: the CPU time of each ``walkopt_lmpc_step`` in C).

        Raises:
            ConfigError: ``push`` is not a :class:`Push` or its time is outside the walk.
        """
        self._set_push(push)
        self._cfg.judge = 0
        self._cfg.check_sample = -1
        cfg, rec, st = ctypes.byref(self._cfg), ctypes.byref(self._rec), self._state
        self._call("walkopt_loop_simulate", cfg, st, rec)
        return self._result(push)

    def _result(self, push: Push | None) -> SimulationResult:
        s = self._State.from_buffer(self._state)
        a, K, F, n = self._arrays, s.n_ticks, s.n_fine, s.n_landed
        feet = np.array(s.feet)[:n]
        if F:
            fine_com = a["fine_com"][:F].copy()
            fine_cop = fine_com[:, 0] - self.model.com_height / self.model.gravity * fine_com[:, 2]
            fine_swing, fine_step = a["fine_swing"][:F].copy(), a["fine_step"][:F].astype(int)
        else:  # as the Python loop's empty lists make them
            fine_com = fine_cop = fine_swing = np.array([])
            fine_step = np.array([])
        failure = None
        if s.failure_sample >= 0:
            text = status_text(s.failure_status) + FALLBACKS.get(
                s.failure_fallback, f"; fallback: C kind {s.failure_fallback}"
            )
            failure = (s.failure_sample * self.T, text)
        ref = self.mpc.reference
        return SimulationResult(
            params=self.params,
            push=push,
            tick_times=np.arange(K) * self.T,
            states=a["states"][: K + 1].copy(),
            jerks=a["jerks"][:K].copy(),
            solve_times=a["solve_time"][:K].copy(),
            statuses=["solved"] * K,
            planned_next=a["planned"][:K].copy(),
            footsteps=feet[:, :2].copy(),
            theta=feet[:, 2].copy(),
            touchdown_times=np.array(s.touchdown_time)[:n],
            fine_times=a["fine_time"][:F].copy(),
            fine_com=fine_com,
            fine_cop=fine_cop,
            fine_swing=fine_swing,
            fine_swing_step=fine_step,
            reference_positions=ref.positions[: ref.n_walk],
            reference_theta=ref.theta[: ref.n_walk],
            failure=failure,
            diverged=s.diverged_sample * self.T if s.diverged_sample >= 0 else None,
            timing=self.mpc.timing,
        )

    def judge(
        self, push: Push | None, unperturbed: SimulationResult | None, *, reuse: bool = True
    ) -> FallReport:
        """:func:`~walkopt.simulation.metrics.judge_fall` of the run pushed by ``push`` against
        ``unperturbed`` (None, or no push: no return check), computed in C and stopped at the first
        fall event. With ``reuse`` the run up to the push sample is computed once per push sample
        and resumed from a copy.

        Raises:
            ConfigError: ``push`` is not a :class:`Push` or its time is outside the walk.
        """
        p, T = self.params, self.T
        self._set_push(push)
        cfg = self._cfg
        cfg.judge = 1
        cfg.check_sample = -1
        if push is not None and unperturbed is not None:
            t_check = push.time + p.simulation.return_after_steps * self.mpc.timing.n_cycle * T
            k = min(int(round(t_check / T)), len(unperturbed.states) - 1)
            cfg.check_sample = k
            cfg.check_com[:] = list(unperturbed.states[k][0])
        st, ref = self._state, ctypes.byref(cfg)
        kp = cfg.push_sample
        if reuse and kp >= 0:
            if self._snapshot is None or self._snapshot[0] != kp:
                self._call("walkopt_loop_start", ref, st, None)
                self._call("walkopt_loop_run", ref, st, kp, None)
                self._snapshot = (kp, ctypes.create_string_buffer(st.raw, len(st)))
            ctypes.memmove(st, self._snapshot[1], len(st))
        else:
            self._call("walkopt_loop_start", ref, st, None)
        first = self._State.from_buffer(st).sample
        self._call("walkopt_loop_run", ref, st, self.ticks, None)
        s = self._State.from_buffer(st)
        self.judged_ticks = s.sample - first + (s.failure_sample >= 0)
        if s.event == 0:
            return FallReport(False, None, None, "walked to the end")
        reason, t, value = EVENTS[s.event], s.event_time, s.event_value
        if reason == "solver_failure":
            text = status_text(s.failure_status) + FALLBACKS.get(
                s.failure_fallback, f"; fallback: C kind {s.failure_fallback}"
            )
            detail = f"QP solver: {text}"
        elif reason == "com_diverged":
            detail = f"CoM > {p.simulation.fall_distance} m from the feet"
        elif reason == "cop_outside_sole":
            detail = f"true CoP {value * 1000:.1f} mm outside the support"
        else:
            detail = f"CoM {value:.3f} m off the unperturbed run"
        return FallReport(True, reason, t, detail)
