"""One tick's QP as a single ``casadi.Function``, assembled from cost terms and constraint sets.

    minimise   1/2 uᵀ H u + gᵀ u
    subject to lba <= A u <= uba

with u = (X⃛, X^f, Y⃛, Y^f) (16), or u = (X⃛, Y⃛) in the fixed-footstep scheme (Wieber 2006),
which is this same formulation with the footsteps replaced by their references. H, g, A and the
bounds are CasADi expressions of the tick's parameters (:class:`ParameterSymbols`); the Function
``qp`` maps those parameters to them. The Python solvers evaluate it; the C code generator and the
nonlinear MPC start from the same objects (one source of truth).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca

from walkopt.config import Params
from walkopt.constraints import ConstraintSet, CoPConstraint, RelativePlacement, SwingSpeed
from walkopt.costs import (
    CoMReferenceCost,
    CoMVelocityCost,
    CostTerm,
    FootstepReferenceCost,
    JerkCost,
)
from walkopt.exceptions import NonlinearConstraintError
from walkopt.formulation.horizon import Horizon, ParameterSymbols
from walkopt.gait.timing import GaitTiming
from walkopt.geometry.sole import Sole
from walkopt.model.predictions import prediction_matrices


def default_costs(params: Params) -> list[CostTerm]:
    """The four terms of (15) with the configured weights."""
    w = params.weights
    return [
        JerkCost(w.jerk),
        CoMVelocityCost(w.velocity),
        CoMReferenceCost(w.com, params.footsteps.com_reference),
        FootstepReferenceCost(w.footstep),
    ]


def default_constraints(params: Params, sole: Sole) -> list[ConstraintSet]:
    """CoP in the sole (26)-(28), relative placement and swing speed (30)."""
    f = params.footsteps
    return [
        CoPConstraint(sole),
        RelativePlacement(f.relative_x, f.relative_y),
        SwingSpeed(params.robot.max_swing_speed, f.swing_speed),
    ]


@dataclass
class Formulation:
    """The symbolic problem of one tick.

    Attributes:
        params: parameters it was built from.
        sole: the sole polygon.
        N, m: horizon samples and future footsteps (m is the most any tick of the walk needs).
        footsteps_free: adaptive (True) or fixed (False) footsteps.
        horizon: the named symbolic quantities.
        qp: Function(parameters...) -> (H, g, A, lba, uba).
        predict: Function(u, parameters...) -> (jerk, com, com_velocity, com_acceleration, cop,
            footsteps), each (N, 2) or (m, 2).
        rows: constraint-set name -> slice of its rows in A.
        n_variables: length of u.
        constant_hessian: whether H is the same at every tick.
    """

    params: Params
    extra_constraints: Sequence[ConstraintSet] = ()
    footsteps_free: bool | None = None
    sole: Sole = field(init=False)
    N: int = field(init=False)
    m: int = field(init=False)
    horizon: Horizon = field(init=False)
    qp: ca.Function = field(init=False)
    predict: ca.Function = field(init=False)
    rows: dict[str, slice] = field(init=False)
    n_variables: int = field(init=False)
    constant_hessian: bool = field(init=False)

    def __post_init__(self) -> None:
        p = self.params
        if self.footsteps_free is None:
            self.footsteps_free = p.footsteps.mode == "adaptive"
        self.sole = Sole.from_robot(p.robot)
        self.N = p.gait.horizon
        self.m = GaitTiming.from_params(p.gait).n_free_footsteps(self.N)
        pred = prediction_matrices(
            p.gait.sampling_period, self.N, p.robot.com_height, p.robot.gravity
        )
        h = Horizon.build(
            pred, p.gait.sampling_period, self.m, len(self.sole.offsets), self.footsteps_free
        )
        self.horizon = h
        u = h.decision
        self.n_variables = u.shape[0]

        cost = sum((t.expression(h) for t in default_costs(p)), ca.SX(0))
        expressions, lowers, uppers, self.rows, start = [], [], [], {}, 0
        sets = [*default_constraints(p, self.sole), *self.extra_constraints]
        for cs in sets:
            c = cs.constraint(h)
            _check_linear(cs.name, c.expression, c.lower, c.upper, u)
            if c.expression.shape[0] == 0 or not ca.depends_on(c.expression, u):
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

        e = ca.vertcat(*expressions)
        zero = ca.DM.zeros(u.shape)
        e0 = ca.substitute(e, u, zero)
        H = ca.hessian(cost, u)[0]
        g = ca.substitute(ca.gradient(cost, u), u, zero)
        A = ca.jacobian(e, u)
        pdict = h.p.as_dict()
        names = list(pdict)
        # (18) gives a constant H (24) that can be factorised once; (17) does not (20).
        self.constant_hessian = not ca.depends_on(H, ca.vertcat(*map(ca.vec, pdict.values())))
        self.qp = ca.Function(
            "walkopt_qp",
            list(pdict.values()),
            [H, g, A, ca.vertcat(*lowers) - e0, ca.vertcat(*uppers) - e0],
            names,
            ["H", "g", "A", "lba", "uba"],
        )
        self.predict = ca.Function(
            "walkopt_predict",
            [u, *pdict.values()],
            [h.jerk, h.com, h.com_velocity, h.com_acceleration, h.cop, h.footsteps],
            ["u", *names],
            ["jerk", "com", "com_velocity", "com_acceleration", "cop", "footsteps"],
        )

    @property
    def parameter_names(self) -> list[str]:
        """Inputs of :attr:`qp`, in order."""
        return list(ParameterSymbols.shapes(self.N, self.m, len(self.sole.offsets)))


def _check_linear(name: str, e: ca.SX, lo: ca.SX, up: ca.SX, u: ca.SX) -> None:
    """Refuse, by name, a set that is not affine in u or whose bounds depend on u."""
    if e.shape != lo.shape or e.shape != up.shape:
        raise NonlinearConstraintError(
            f"constraint set {name!r}: expression {e.shape} and bounds {lo.shape}, {up.shape} "
            "differ in shape"
        )
    if e.shape[0] and not ca.is_linear(e, u):
        raise NonlinearConstraintError(
            f"constraint set {name!r} is not linear in the decision variables (jerks, footsteps); "
            "the linear MPC accepts only affine constraints"
        )
    if ca.depends_on(ca.vertcat(lo, up), u):
        raise NonlinearConstraintError(
            f"constraint set {name!r}: bounds must not depend on the decision variables"
        )
