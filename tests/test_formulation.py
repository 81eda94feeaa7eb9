"""The QP Function against the paper's closed forms (24)/(20), and the fixed scheme."""

import casadi as ca
import numpy as np
import pytest

from walkopt.config import load_params
from walkopt.controllers.linear import WalkingMPC
from walkopt.exceptions import NonlinearConstraintError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import constraint_set
from walkopt.model.predictions import prediction_matrices


def _tick(params, k=20):
    mpc = WalkingMPC(params)
    com, feet = mpc.initial_state()
    ref, t = mpc.reference, mpc.timing
    c = t.known(k)
    feet = type(feet)(ref.positions[: c + 1], ref.theta[: c + 1], ref.positions[c - 1])
    values = mpc.schedule.parameters(k, com, feet)
    return mpc, values, {n: np.array(v) for n, v in mpc.formulation.qp(**values).items()}


def test_hessian_is_24_with_reference_footsteps(params):
    mpc, values, qp = _tick(params)
    w, N, m = params.weights, params.gait.horizon, mpc.formulation.m
    P = prediction_matrices(0.1, N, params.robot.com_height)
    Qp = np.eye(N) + w.velocity * P.Pvu.T @ P.Pvu + w.com * P.Ppu.T @ P.Ppu
    block = np.block([[Qp, np.zeros((N, m))], [np.zeros((m, N)), w.footstep * np.eye(m)]])
    expected = np.block([[block, np.zeros_like(block)], [np.zeros_like(block), block]])
    np.testing.assert_allclose(qp["H"], expected, rtol=1e-12, atol=1e-9)
    assert mpc.formulation.constant_hessian
    assert mpc.formulation.n_variables == 2 * (N + m) == 34


def test_hessian_is_20_with_actual_footsteps():
    params = load_params(overrides=["footsteps.com_reference=actual"])
    mpc, values, qp = _tick(params)
    w, N, m = params.weights, params.gait.horizon, mpc.formulation.m
    P = prediction_matrices(0.1, N, params.robot.com_height)
    U = values["support_weights"]
    Qp = np.block(
        [
            [
                np.eye(N) + w.velocity * P.Pvu.T @ P.Pvu + w.com * P.Ppu.T @ P.Ppu,
                -w.com * P.Ppu.T @ U,
            ],
            [-w.com * U.T @ P.Ppu, w.com * U.T @ U + w.footstep * np.eye(m)],
        ]
    )
    Z = np.zeros_like(Qp)
    np.testing.assert_allclose(qp["H"], np.block([[Qp, Z], [Z, Qp]]), rtol=1e-12, atol=1e-9)
    assert not mpc.formulation.constant_hessian


def test_gradient_is_25(params):
    mpc, v, qp = _tick(params)
    w, N = params.weights, params.gait.horizon
    P = prediction_matrices(0.1, N, params.robot.com_height)
    xref = v["support_offset"][:, 0] + v["support_weights"] @ v["footstep_ref"][:, 0]
    x = v["x_hat"]
    gx = w.velocity * P.Pvu.T @ P.Pvs @ x + w.com * P.Ppu.T @ (P.Pps @ x - xref)
    gf = -w.footstep * v["footstep_ref"][:, 0]
    np.testing.assert_allclose(
        qp["g"].ravel()[: N + 2], np.concatenate([gx, gf]), rtol=1e-10, atol=1e-8
    )


def test_fixed_scheme_has_no_footstep_variables():
    params = load_params(overrides=["footsteps.mode=fixed"])
    f = Formulation(params)
    assert f.n_variables == 2 * params.gait.horizon
    assert set(f.rows) == {"cop"}  # placement and swing rows are constants there, left out


def test_cop_rows_are_double_diagonal(params):
    """(29): row (i, r) touches jerks 0..i and only the footstep supporting sample i."""
    mpc, v, qp = _tick(params)
    A, N, m = qp["A"], params.gait.horizon, mpc.formulation.m
    cop = A[mpc.formulation.rows["cop"]]
    for i in range(N):
        for r in range(2):
            row = cop[2 * i + r]
            fx, fy = row[N : N + m], row[2 * N + m :]
            used = np.nonzero(v["support_weights"][i])[0]
            assert set(np.nonzero(np.abs(fx) + np.abs(fy))[0]) <= set(used)
            assert np.all(row[i + 1 : N] == 0) and np.all(row[N + m + i + 1 : 2 * N + m] == 0)


def test_nonlinear_user_constraint_is_refused_by_name(params):
    bad = constraint_set("com_in_disc", lambda h: (h.com[:, 0] ** 2 + h.com[:, 1] ** 2, 0, 0.04))
    with pytest.raises(NonlinearConstraintError, match="'com_in_disc' is not linear"):
        Formulation(params, (bad,))


def test_user_constraint_bounds_may_not_use_variables(params):
    bad = constraint_set("moving_bound", lambda h: (h.com[:, 0], -ca.inf, h.jerk[:, 0]))
    with pytest.raises(NonlinearConstraintError, match="moving_bound"):
        Formulation(params, (bad,))
