"""One tick's problem, assembled from cost terms and constraint sets, as CasADi Functions.

Linear MPC (positions free or fixed, orientations from the planner)::

    minimise   1/2 uᵀ H u + gᵀ u
    subject to lba <= A u <= uba

with u = (X⃛, X^f, Y⃛, Y^f) (16), or u = (X⃛, Y⃛) in the fixed-footstep scheme (Wieber 2006),
which is this same formulation with the footsteps replaced by their references. ``qp`` maps the
tick's parameters (:class:`ParameterSymbols`) to H, g, A and the bounds.

Nonlinear MPC: the same cost terms and constraint sets with the footstep orientations θ appended to
the decision vector, w = (u, θ). The CoP rows (26) then rotate with θ and the problem is an NLP
``min f(w; p) s.t. lbg(p) <= g(w; p) <= ubg(p)``; ``nlp`` holds its expressions. With θ fixed
to the planner's values it is the linear problem (tested to 1e-6). The C code generator starts
from the same objects: one source of truth.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from walkopt.config import Params
from walkopt.exceptions import ConstraintSetError, NonlinearConstraintError
from walkopt.formulation.constraints import (
    ConstraintSet,
    CoPConstraint,
    OrientationChange,
    RelativePlacement,
    SwingSpeed,
)
from walkopt.formulation.costs import (
    CoMReferenceCost,
    CoMVelocityCost,
    CostTerm,
    FootstepReferenceCost,
    JerkCost,
    OrientationReferenceCost,
)
from walkopt.formulation.horizon import Horizon, ParameterSymbols
from walkopt.gait.timing import GaitTiming
from walkopt.geometry.sole import Sole
from walkopt.model.predictions import prediction_matrices


def default_costs(params: Params) -> list[CostTerm]:
    """The four terms of (15) with the configured weights, and δ/2‖θ − θ_ref‖²."""
    w = params.weights
    return [
        JerkCost(w.jerk),
        CoMVelocityCost(w.velocity),
        CoMReferenceCost(w.com, params.footsteps.com_reference),
        FootstepReferenceCost(w.footstep),
        OrientationReferenceCost(w.orientation),
    ]


def default_constraints(params: Params, sole: Sole) -> list[ConstraintSet]:
    """CoP in the sole (26)-(28), relative placement, swing speed (30), orientation change."""
    f = params.footsteps
    return [
        CoPConstraint(sole),
        RelativePlacement(f.relative_x, f.relative_y),
        SwingSpeed(params.robot.max_swing_speed, f.swing_speed),
        OrientationChange(f.max_yaw_change),
    ]


@dataclass(frozen=True)
class NLP:
    """The nonlinear problem's expressions: decision w, parameter vector p (the
    :class:`ParameterSymbols` stacked column-major in order), objective f, rows g, and
    ``bounds``: Function(p) -> (lbg, ubg)."""

    w: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    bounds: ca.Function


@dataclass
class Formulation:
    """The symbolic problem of one tick.

    Attributes:
        params: parameters it was built from.
        extra_constraints: user constraint sets added to the default ones.
        footsteps_free: footstep positions are variables (default: mode adaptive or nonlinear).
        orientations_free: footstep yaws are variables (default: mode nonlinear).
        sole: the sole polygon.
        N, m: horizon samples and future footsteps (m is the most any tick of the walk needs).
        horizon: the named symbolic quantities.
        qp: Function(parameters...) -> (H, g, A, lba, uba); None when orientations are free.
        nlp: the NLP (always built; for the linear problem it is the same QP as an NLP).
        predict: Function(decision, parameters...) -> (jerk, com, com_velocity,
            com_acceleration, cop, footsteps, theta).
        rows: constraint-set name -> slice of its rows.
        blocks: (length, kind) of the decision vector's parts, kind in jerk | footstep | theta.
        n_variables: length of the decision vector.
        constant_hessian: whether H is the same at every tick (linear problem only).
    """

    params: Params
    extra_constraints: Sequence[ConstraintSet] = ()
    footsteps_free: bool | None = field(default=None, kw_only=True)
    orientations_free: bool | None = field(default=None, kw_only=True)
    sole: Sole = field(init=False)
    N: int = field(init=False)
    m: int = field(init=False)
    horizon: Horizon = field(init=False)
    nlp: NLP = field(init=False)
    predict: ca.Function = field(init=False)
    rows: dict[str, slice] = field(init=False)
    blocks: list[tuple[int, str]] = field(init=False)
    n_variables: int = field(init=False)
    _linear: tuple | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        p = self.params
        mode = p.footsteps.mode
        if self.footsteps_free is None:
            self.footsteps_free = mode in ("adaptive", "nonlinear")
        if self.orientations_free is None:
            self.orientations_free = mode == "nonlinear"
        if self.orientations_free and not self.footsteps_free:
            raise NonlinearConstraintError("free orientations need free footstep positions")
        self.sole = Sole.from_robot(p.robot)
        self.N = p.gait.horizon
        self.m = GaitTiming.from_params(p.gait).n_free_footsteps(self.N)
        pred = prediction_matrices(
            p.gait.sampling_period, self.N, p.robot.com_height, p.robot.gravity
        )
        h = Horizon.build(
            pred,
            p.gait.sampling_period,
            self.m,
            len(self.sole.offsets),
            footsteps_free=self.footsteps_free,
            orientations_free=self.orientations_free,
        )
        self.horizon = h
        w = h.decision
        self.n_variables = w.shape[0]
        N, m = self.N, self.m
        self.blocks = (
            [(N, "jerk"), (m, "footstep")] * 2 if self.footsteps_free else [(N, "jerk")] * 2
        )
        if self.orientations_free:
            self.blocks.append((m, "theta"))

        cost = sum((t.expression(h) for t in default_costs(p)), ca.SX(0))
        expressions, lowers, uppers, self.rows, start = [], [], [], {}, 0
        linear = not self.orientations_free
        for cs in self.extra_constraints:
            if not isinstance(cs, ConstraintSet):
                raise ConstraintSetError(
                    f"extra_constraints: {cs!r} is not a ConstraintSet (use constraint_set(name, f))"
                )
        for cs in [*default_constraints(p, self.sole), *self.extra_constraints]:
            try:
                c = cs.constraint(h)
            except (TypeError, ValueError, NotImplementedError, RuntimeError) as e:
                first = (str(e).strip().splitlines() or [type(e).__name__])[0]
                raise ConstraintSetError(
                    f"constraint set {cs.name!r}: its rows must be CasADi expressions of the "
                    f"horizon and numeric bounds ({first[:120]})"
                ) from None
            _check_rows(cs.name, c.expression, c.lower, c.upper, w, linear)
            if c.expression.shape[0] == 0 or not ca.depends_on(c.expression, w):
                if cs in self.extra_constraints:
                    warnings.warn(
                        f"constraint set {cs.name!r} does not depend on the decision variables "
                        "here (footsteps are fixed?) and is left out",
                        stacklevel=2,
                    )
                continue
            if cs.name in self.rows:
                raise NonlinearConstraintError(f"two constraint sets are named {cs.name!r}")
            n = c.expression.shape[0]
            self.rows[cs.name] = slice(start, start + n)
            start += n
            expressions.append(c.expression)
            lowers.append(c.lower)
            uppers.append(c.upper)

        e, lo, up = ca.vertcat(*expressions), ca.vertcat(*lowers), ca.vertcat(*uppers)
        pdict = h.p.as_dict()
        names = list(pdict)
        pvec = ca.vertcat(*map(ca.vec, pdict.values()))
        self.nlp = NLP(w, pvec, cost, e, ca.Function("walkopt_nlp_bounds", [pvec], [lo, up]))
        # The QP is built on first use (its Hessian and Jacobian take seconds at long horizons,
        # and the viability LP needs neither).
        self._linear = (cost, w, e, lo, up, pdict, names, pvec) if linear else None
        self.predict = ca.Function(
            "walkopt_predict",
            [w, *pdict.values()],
            [
                h.jerk,
                h.com,
                h.com_velocity,
                h.com_acceleration,
                h.cop,
                h.footsteps,
                h.footstep_theta,
            ],
            ["u", *names],
            [
                "jerk",
                "com",
                "com_velocity",
                "com_acceleration",
                "cop",
                "footsteps",
                "theta",
            ],
        )

    @functools.cached_property
    def _qp_and_hessian(self) -> tuple[ca.Function | None, bool]:
        if self._linear is None:
            return None, False
        cost, w, e, lo, up, pdict, names, pvec = self._linear
        zero = ca.DM.zeros(w.shape)
        e0 = ca.substitute(e, w, zero)
        H = ca.hessian(cost, w)[0]
        qp = ca.Function(
            "walkopt_qp",
            list(pdict.values()),
            [
                H,
                ca.substitute(ca.gradient(cost, w), w, zero),
                ca.jacobian(e, w),
                lo - e0,
                up - e0,
            ],
            names,
            ["H", "g", "A", "lba", "uba"],
        )
        # (18) gives a constant H (24) that can be factorised once; (17) does not (20).
        return qp, not ca.depends_on(H, pvec)

    @property
    def qp(self) -> ca.Function | None:
        """Function(parameters...) -> (H, g, A, lba, uba); None when orientations are free."""
        return self._qp_and_hessian[0]

    @property
    def constant_hessian(self) -> bool:
        """Whether H is the same at every tick (linear problem only)."""
        return self._qp_and_hessian[1]

    @property
    def parameter_names(self) -> list[str]:
        """Inputs of :attr:`qp`, in order."""
        return list(ParameterSymbols.shapes(self.N, self.m, len(self.sole.offsets)))

    def pack(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """The parameter vector ``nlp.p`` from named values (column-major, in order)."""
        shapes = ParameterSymbols.shapes(self.N, self.m, len(self.sole.offsets))
        return np.concatenate(
            [
                np.asarray(values[k], dtype=float).reshape(s).ravel(order="F")
                for k, s in shapes.items()
            ]
        )


def _check_rows(name: str, e: ca.SX, lo: ca.SX, up: ca.SX, w: ca.SX, linear: bool) -> None:
    """Refuse, by name, a set whose bounds depend on w, or (linear MPC) that is not affine in w."""
    if e.shape != lo.shape or e.shape != up.shape:
        raise NonlinearConstraintError(
            f"constraint set {name!r}: expression {e.shape} and bounds {lo.shape}, {up.shape} "
            "differ in shape"
        )
    if linear and e.shape[0] and not ca.is_linear(e, w):
        raise NonlinearConstraintError(
            f"constraint set {name!r} is not linear in the decision variables (jerks, footsteps); "
            "the linear MPC accepts only affine constraints (footsteps.mode = nonlinear accepts it)"
        )
    if ca.depends_on(ca.vertcat(lo, up), w):
        raise NonlinearConstraintError(
            f"constraint set {name!r}: bounds must not depend on the decision variables"
        )
