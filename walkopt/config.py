"""Parameters as frozen dataclasses, loaded from TOML with ``section.key=value`` overrides.

Every field is validated when the dataclass is built; a bad value raises
:class:`~walkopt.exceptions.ConfigError` naming ``section.key``, the value and the allowed range.
What needs the gait or the sole geometry (a valid sole polygon, executable reference steps) is
checked by :func:`walkopt.gait.feasibility.check_walkable`, which every command and controller runs.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from walkopt.exceptions import ConfigError, UnknownNameError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SOLVERS = ("qpoases", "osqp", "daqp", "highs", "proxqp")
# The generated nonlinear C MPC's largest QP count per tick (WALKOPT_NMPC_MAX_ITER in walkopt_nmpc.h).
C_MAX_ITER = 1000


def _positive(section: str, name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ConfigError(f"{section}.{name}", value, "a finite number > 0")


def _nonnegative(section: str, name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ConfigError(f"{section}.{name}", value, "a finite number >= 0")


def _choice(section: str, name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ConfigError(f"{section}.{name}", value, "one of " + " | ".join(allowed))


def _interval(section: str, name: str, value: tuple[float, float]) -> None:
    ok = len(value) == 2 and all(math.isfinite(v) for v in value) and value[0] < value[1]
    if not ok:
        raise ConfigError(f"{section}.{name}", list(value), "[low, high] with low < high")


def _samples(section: str, name: str, value: float, period: float) -> int:
    """Return ``value / period`` as an integer, or raise if it is not one (to 1e-9)."""
    n = round(value / period)
    if abs(n * period - value) > 1e-9 * max(1.0, value):
        raise ConfigError(
            f"{section}.{name}", value, f"a multiple of gait.sampling_period = {period}"
        )
    return n


@dataclass(frozen=True)
class RobotParams:
    """The robot as the LIPM sees it.

    Attributes:
        com_height: h, constant CoM height above the ground [m].
        gravity: g [m/s²].
        mass: robot mass [kg] (ball-impact push model only).
        foot_length, foot_width: sole rectangle [m], used when ``sole`` is empty.
        sole: optional convex polygon in the foot frame, counter-clockwise vertices [m], shape (V, 2).
        safety_margin: distance the CoP is kept inside the true sole at the samples [m].
        max_swing_speed: (forward, lateral) Cartesian speed limit of the swing foot [m/s], (30).
    """

    com_height: float = 0.814
    gravity: float = 9.81
    mass: float = 58.0
    foot_length: float = 0.2172
    foot_width: float = 0.138
    sole: tuple[tuple[float, float], ...] = ()
    safety_margin: float = 0.03
    max_swing_speed: tuple[float, float] = (0.43, 0.14)

    def __post_init__(self) -> None:
        for n in ("com_height", "gravity", "mass", "foot_length", "foot_width"):
            _positive("robot", n, getattr(self, n))
        _nonnegative("robot", "safety_margin", self.safety_margin)
        if len(self.max_swing_speed) != 2:
            raise ConfigError("robot.max_swing_speed", self.max_swing_speed, "[forward, lateral]")
        for v in self.max_swing_speed:
            _positive("robot", "max_swing_speed", v)
        for vertex in self.sole:
            if not (
                isinstance(vertex, tuple)
                and len(vertex) == 2
                and all(isinstance(v, float) and math.isfinite(v) for v in vertex)
            ):
                raise ConfigError("robot.sole", list(self.sole), "a list of [x, y] vertices [m]")
        # The polygon itself (convexity, orientation, margin) is checked by geometry.Sole, in
        # walkopt.gait.feasibility.check_walkable: geometry is built on this module, not under it.


# Size bounds, so that a typo cannot start hours of work: 1000 steps is about 900 s of walking,
# some 9000 ticks (about 10 s of solving at 1 ms per tick).
MAX_STEPS = 1000


@dataclass(frozen=True)
class GaitParams:
    """Gait timing and the reference path.

    Attributes:
        sampling_period: T [s]; the MPC re-solves every T.
        horizon: N, number of samples in the prediction horizon.
        single_support, double_support: phase durations [s]; double support must equal T.
        initial_double_support: standing time before the first lift-off [s].
        final_double_support: time simulated after the stop step touches down [s].
        steps: number of walking steps (touchdowns) before the stop step.
        step_length: forward (or lateral for ``path = "side"``) length of a step [m].
        step_width: lateral distance between the two foot centres [m].
        path: ``straight`` | ``side`` | ``arc`` | ``sharp`` (straight, then a turn of
            ``turn_angle_deg`` spread over ``turn_steps`` steps, then straight).
        turn_radius: radius of the arc followed by the midline of the feet [m] (>0 turns left).
        turn_angle_deg, turn_steps: the sharp turn [deg] (>0 turns left) and its number of steps.
        step_timing: ``fixed`` (the paper: every touchdown at its nominal time) | ``adaptive``
            (after a detected push the MPC also chooses the next touchdown time).
        single_support_min, single_support_max: range of the single support whose touchdown is
            chosen by ``step_timing = adaptive`` [s], multiples of T around ``single_support``.
        min_reaction_time: with ``step_timing = adaptive`` no touchdown is moved to less than this
            after the tick that detects the push [s].
    """

    sampling_period: float = 0.1
    horizon: int = 15
    single_support: float = 0.7
    double_support: float = 0.1
    initial_double_support: float = 0.8
    final_double_support: float = 1.6
    steps: int = 10
    step_length: float = 0.10
    step_width: float = 0.20
    path: str = "straight"
    turn_radius: float = 1.0
    turn_angle_deg: float = 90.0
    turn_steps: int = 4
    step_timing: str = "fixed"
    single_support_min: float = 0.3
    single_support_max: float = 1.0
    min_reaction_time: float = 0.1

    def __post_init__(self) -> None:
        _positive("gait", "sampling_period", self.sampling_period)
        if not isinstance(self.horizon, int) or self.horizon < 1:
            raise ConfigError("gait.horizon", self.horizon, "an integer >= 1")
        if not isinstance(self.steps, int) or not 1 <= self.steps <= MAX_STEPS:
            raise ConfigError(
                "gait.steps",
                self.steps,
                f"an integer from 1 to {MAX_STEPS} (about 900 s of walking)",
            )
        for n in ("single_support", "double_support", "initial_double_support"):
            _positive("gait", n, getattr(self, n))
            _samples("gait", n, getattr(self, n), self.sampling_period)
        _nonnegative("gait", "final_double_support", self.final_double_support)
        _samples("gait", "final_double_support", self.final_double_support, self.sampling_period)
        if abs(self.double_support - self.sampling_period) > 1e-9:
            # With T = double support no sample falls strictly inside a double support, so only the
            # single-support constraints (26) are needed (paper, section IV).
            raise ConfigError(
                "gait.double_support",
                self.double_support,
                f"equal to gait.sampling_period = {self.sampling_period} (paper, section IV)",
            )
        _nonnegative("gait", "step_length", self.step_length)
        _positive("gait", "step_width", self.step_width)
        _choice("gait", "path", self.path, ("straight", "side", "arc", "sharp"))
        if not isinstance(self.turn_steps, int) or self.turn_steps < 1:
            raise ConfigError("gait.turn_steps", self.turn_steps, "an integer >= 1")
        if not (math.isfinite(self.turn_angle_deg) and abs(self.turn_angle_deg) <= 180):
            raise ConfigError("gait.turn_angle_deg", self.turn_angle_deg, "-180 to 180 degrees")
        if not (math.isfinite(self.turn_radius) and abs(self.turn_radius) > self.step_width / 2):
            raise ConfigError(
                "gait.turn_radius",
                self.turn_radius,
                f"|radius| > step_width / 2 = {self.step_width / 2}",
            )
        _choice("gait", "step_timing", self.step_timing, ("fixed", "adaptive"))
        for n in ("single_support_min", "single_support_max"):
            _positive("gait", n, getattr(self, n))
            _samples("gait", n, getattr(self, n), self.sampling_period)
        if not self.single_support_min <= self.single_support <= self.single_support_max:
            raise ConfigError(
                "gait.single_support_min/max",
                [self.single_support_min, self.single_support_max],
                f"an interval holding gait.single_support = {self.single_support}",
            )
        _nonnegative("gait", "min_reaction_time", self.min_reaction_time)

    def samples(self, name: str) -> int:
        """Duration of field ``name`` in samples of T."""
        return _samples("gait", name, getattr(self, name), self.sampling_period)


@dataclass(frozen=True)
class Weights:
    """Cost weights of (15): 1/2 w_j‖jerk‖² + α/2‖CoM vel‖² + β/2‖CoM − ref‖² + γ/2‖footsteps − ref‖²,
    and δ/2‖θ − θ_ref‖² of the nonlinear MPC (``orientation``, per rad²)."""

    jerk: float = 1.0
    velocity: float = 200.0
    com: float = 1000.0
    footstep: float = 1.0e6
    orientation: float = 1.0e4

    def __post_init__(self) -> None:
        _positive("weights", "jerk", self.jerk)
        for n in ("velocity", "com", "footstep", "orientation"):
            _nonnegative("weights", n, getattr(self, n))


@dataclass(frozen=True)
class FootstepParams:
    """How footsteps are chosen.

    Attributes:
        mode: ``adaptive`` (the paper), ``fixed`` (Wieber 2006: footsteps are not variables) or
            ``nonlinear`` (positions and orientations θ free, solved as an NLP).
        com_reference: ``reference`` (18, constant Hessian) or ``actual`` (17).
        relative_x: [min, max] forward position of a step in the previous foot's frame [m].
        relative_y: [min, max] lateral distance of a step from the previous foot [m].
        swing_speed: ``next`` ((30) on the next step only) or ``all`` (every step in the horizon).
        max_yaw_change: bound on |θ_j − θ_{j−1}|, the change of orientation from one step to the
            next (the relative yaw of the two feet) [rad]; nonlinear MPC only.
        relaxed_weight: γ used after a detected push, for ``relax_steps`` touchdowns (0: never;
            the paper's scheme). A push is detected when the measured CoM velocity differs from
            the last plan's prediction by more than ``push_detection`` [m/s].
    """

    mode: str = "adaptive"
    com_reference: str = "reference"
    relative_x: tuple[float, float] = (-0.30, 0.30)
    relative_y: tuple[float, float] = (0.15, 0.40)
    swing_speed: str = "next"
    max_yaw_change: float = 0.17
    relaxed_weight: float = 0.0
    relax_steps: int = 2
    push_detection: float = 0.005

    def __post_init__(self) -> None:
        _nonnegative("footsteps", "relaxed_weight", self.relaxed_weight)
        _positive("footsteps", "push_detection", self.push_detection)
        if not isinstance(self.relax_steps, int) or self.relax_steps < 1:
            raise ConfigError("footsteps.relax_steps", self.relax_steps, "an integer >= 1")
        _choice("footsteps", "mode", self.mode, ("adaptive", "fixed", "nonlinear"))
        _nonnegative("footsteps", "max_yaw_change", self.max_yaw_change)
        _choice("footsteps", "com_reference", self.com_reference, ("reference", "actual"))
        _choice("footsteps", "swing_speed", self.swing_speed, ("next", "all"))
        _interval("footsteps", "relative_x", self.relative_x)
        _interval("footsteps", "relative_y", self.relative_y)
        if self.relative_y[0] < 0:
            raise ConfigError(
                "footsteps.relative_y", list(self.relative_y), "[low, high] with low >= 0"
            )


@dataclass(frozen=True)
class PushParams:
    """One instantaneous push: a CoM velocity change at ``time``.

    Attributes:
        time: when the push happens [s] (any time, not only a sample).
        direction_deg: direction in the world frame [deg], 0 = +x (forward), 90 = +y (left).
        dv: magnitude of the velocity change [m/s]; ignored when ``mass_ratio`` > 0.
        mass_ratio: r, ball mass / robot mass of the paper's ball impact (FORMULATION.md §8).
    """

    time: float = 1.95
    direction_deg: float = 90.0
    dv: float = 0.0
    mass_ratio: float = 0.0

    def __post_init__(self) -> None:
        _nonnegative("push", "time", self.time)
        if not math.isfinite(self.direction_deg):
            raise ConfigError("push.direction_deg", self.direction_deg, "a finite angle in degrees")
        _nonnegative("push", "dv", self.dv)
        _nonnegative("push", "mass_ratio", self.mass_ratio)


@dataclass(frozen=True)
class SolverParams:
    """QP solver of the linear MPC: ``name``, a CasADi ``conic`` plugin, with ``backend = "casadi"``;
    or ``backend = "c"``: the generated C MPC (walkopt codegen) with walkopt's own solver."""

    name: str = "qpoases"
    backend: str = "casadi"

    def __post_init__(self) -> None:
        if self.name not in SOLVERS:
            raise UnknownNameError("solver", self.name, list(SOLVERS))
        _choice("solver", "backend", self.backend, ("casadi", "c"))


@dataclass(frozen=True)
class NonlinearParams:
    """Solvers of the nonlinear MPC (``footsteps.mode = "nonlinear"``).

    Attributes:
        solver: ``sqp`` (CasADi sqpmethod with qpOASES, warm-started from the previous tick) or
            ``ipopt`` (the reference: each tick's NLP solved to convergence).
        max_iter: iteration limit of either solver per tick.
        tolerance: primal and dual tolerance.
        c_mode: with ``solver.backend = "c"``, how the generated C SQP runs: ``converged`` (to
            ``tolerance``, line search, at most ``max_iter`` QPs) or ``rti`` (real-time
            iteration: one QP per tick from the shifted previous solution).
    """

    solver: str = "sqp"
    max_iter: int = 50
    tolerance: float = 1e-9
    c_mode: str = "converged"

    def __post_init__(self) -> None:
        _choice("nonlinear", "solver", self.solver, ("sqp", "ipopt"))
        _choice("nonlinear", "c_mode", self.c_mode, ("converged", "rti"))
        if not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ConfigError("nonlinear.max_iter", self.max_iter, "an integer >= 1")
        _positive("nonlinear", "tolerance", self.tolerance)


@dataclass(frozen=True)
class SimulationParams:
    """Closed-loop simulation and fall detection.

    Attributes:
        fine_step: grid on which the true CoP is checked [s] (must divide T).
        fall_distance: CoM farther than this from both feet is a fall [m].
        return_tolerance: CoM farther than this from the unperturbed run ... [m]
        return_after_steps: ... this many steps after the push is a fall (gait not recovered).
    """

    fine_step: float = 0.005
    fall_distance: float = 0.5
    return_tolerance: float = 0.1
    return_after_steps: int = 8

    def __post_init__(self) -> None:
        for n in ("fine_step", "fall_distance", "return_tolerance"):
            _positive("simulation", n, getattr(self, n))
        if not isinstance(self.return_after_steps, int) or self.return_after_steps < 1:
            raise ConfigError(
                "simulation.return_after_steps", self.return_after_steps, "an integer >= 1"
            )


@dataclass(frozen=True)
class Params:
    """All parameters of a run. ``Params()`` is the paper's setting (``walkopt/default.toml``)."""

    robot: RobotParams = field(default_factory=RobotParams)
    gait: GaitParams = field(default_factory=GaitParams)
    weights: Weights = field(default_factory=Weights)
    footsteps: FootstepParams = field(default_factory=FootstepParams)
    push: PushParams = field(default_factory=PushParams)
    solver: SolverParams = field(default_factory=SolverParams)
    nonlinear: NonlinearParams = field(default_factory=NonlinearParams)
    simulation: SimulationParams = field(default_factory=SimulationParams)

    def __post_init__(self) -> None:
        T = self.gait.sampling_period
        n = round(T / self.simulation.fine_step)
        if n < 1 or abs(n * self.simulation.fine_step - T) > 1e-9:
            raise ConfigError(
                "simulation.fine_step", self.simulation.fine_step, f"a divisor of T = {T}"
            )
        if self.gait.step_timing == "adaptive" and self.footsteps.mode == "nonlinear":
            raise ConfigError(
                "gait.step_timing",
                "adaptive",
                "fixed with footsteps.mode = nonlinear (timing adaptation is in the linear MPC)",
            )
        nl = self.nonlinear
        if nl.c_mode != "converged" and not (
            self.solver.backend == "c" and self.footsteps.mode == "nonlinear"
        ):
            raise ConfigError(
                "nonlinear.c_mode",
                nl.c_mode,
                "converged unless solver.backend = c and footsteps.mode = nonlinear",
            )
        if self.solver.backend == "c":  # the generated C MPC: any scheme, wqp
            if self.footsteps.mode == "fixed" and self.gait.step_timing != "fixed":
                raise ConfigError(
                    "gait.step_timing",
                    self.gait.step_timing,
                    "fixed with footsteps.mode = fixed and solver.backend = c",
                )
            if self.footsteps.mode == "nonlinear" and nl.solver != "sqp":
                raise ConfigError(
                    "nonlinear.solver",
                    nl.solver,
                    "sqp with solver.backend = c (the generated C is an SQP around wqp)",
                )
            if self.footsteps.mode == "nonlinear" and nl.max_iter > C_MAX_ITER:
                raise ConfigError(
                    "nonlinear.max_iter",
                    nl.max_iter,
                    f"1 ... {C_MAX_ITER} with solver.backend = c (WALKOPT_NMPC_MAX_ITER)",
                )
            if self.solver.name != SolverParams.name:
                raise ConfigError(
                    "solver.name",
                    self.solver.name,
                    f"{SolverParams.name} (the default) with solver.backend = c, which solves "
                    "with walkopt's wqp",
                )
        # Checks across sections that need the gait or the sole (the reference steps executable,
        # the sole a valid polygon) are in walkopt.gait.feasibility.check_walkable.

    def with_overrides(self, overrides: dict[str, Any]) -> Params:
        """Return a copy with ``{"section.key": value}`` applied (validated)."""
        data = self.to_dict()
        for key, value in overrides.items():
            section, _, name = key.partition(".")
            if section not in data or name not in data[section]:
                known = [f"{s}.{k}" for s in data for k in data[s]]
                raise UnknownNameError("parameter", key, known)
            data[section][name] = value
        return Params.from_dict(data)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict (lists for tuples), suitable for JSON or TOML."""

        def plain(v: Any) -> Any:
            return [plain(x) for x in v] if isinstance(v, tuple) else v

        return {
            f.name: {k: plain(v) for k, v in dataclasses.asdict(getattr(self, f.name)).items()}
            for f in fields(self)
        }

    @staticmethod
    def from_dict(data: dict[str, dict[str, Any]]) -> Params:
        """Build from a nested dict; unknown sections or keys are errors."""
        classes = {f.name: f.default_factory for f in fields(Params)}  # type: ignore[misc]
        kwargs = {}
        for section, values in data.items():
            if section not in classes:
                raise UnknownNameError("config section", section, list(classes))
            cls = classes[section]
            names = {f.name: f for f in fields(cls)}
            clean = {}
            for key, value in values.items():
                if key not in names:
                    known = [f"{section}.{k}" for k in names]
                    raise UnknownNameError("parameter", f"{section}.{key}", known)
                clean[key] = _coerce(f"{section}.{key}", value, getattr(cls(), key))
            kwargs[section] = cls(**clean)
        return Params(**kwargs)


def _coerce(name: str, value: Any, default: Any) -> Any:
    """Convert TOML values to the field's type (lists to tuples, ints to floats)."""
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(name, value, "a list")
        return tuple(
            tuple(_coerce(name, x, 0.0) for x in v)
            if isinstance(v, list)
            else _coerce(name, v, 0.0)
            for v in value
        )
    if isinstance(default, (bool, str)):
        if not isinstance(value, type(default)):
            raise ConfigError(name, value, f"a {type(default).__name__}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(name, value, "an integer")
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(name, value, "a number")
        return float(value)
    return value


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``section.key=value``; the value is read as TOML, bare words as strings."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or "." not in key or not raw.strip():
        raise ConfigError("--set", text, "section.key=value, e.g. gait.horizon=16")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key, value


def cache_dir(kind: str) -> Path:
    """Where walkopt keeps compiled code between runs (``kind``: a subfolder): ``WALKOPT_CACHE``,
    else ``$XDG_CACHE_HOME/walkopt``, else ``~/.cache/walkopt``; never the temporary folder."""
    base = (
        os.environ.get("WALKOPT_CACHE")
        or Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "walkopt"
    )
    return Path(base) / kind


def load_params(path: str | Path | None = None, overrides: list[str] | None = None) -> Params:
    """Load the defaults, then ``path`` (a TOML file, partial is fine), then ``--set`` overrides."""
    data = tomllib.loads((Path(__file__).parent / "default.toml").read_text())
    if path is not None:
        p = Path(path)
        if not p.is_file():
            raise ConfigError("--config", str(path), "an existing TOML file")
        try:
            user = tomllib.loads(p.read_text(encoding="utf-8"))
        except UnicodeDecodeError:
            raise ConfigError("--config", str(path), "a UTF-8 text file") from None
        except tomllib.TOMLDecodeError as e:
            raise ConfigError("--config", str(path), f"valid TOML ({e})") from None
        for section, values in user.items():
            if not isinstance(values, dict):
                raise ConfigError(section, values, "a [section] table")
            data.setdefault(section, {}).update(values)
    params = Params.from_dict(data)
    if overrides:
        params = params.with_overrides(dict(parse_override(o) for o in overrides))
    return params


__all__ = [
    "SOLVERS",
    "FootstepParams",
    "GaitParams",
    "NonlinearParams",
    "Params",
    "PushParams",
    "RobotParams",
    "SimulationParams",
    "SolverParams",
    "Weights",
    "cache_dir",
    "load_params",
    "parse_override",
]
