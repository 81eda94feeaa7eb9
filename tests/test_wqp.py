"""wqp, our C QP solver, on its own: the closed-loop QPs against qpOASES, statuses, the harness
built with the strict flags and the sanitizers."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

from walkopt.config import Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.scenarios import get_scenario, scenario_push
from walkopt.solvers import QPSolver
from walkopt.solvers.wqp import WQPSolver, build_harness, read_harness_output, write_harness_input


@pytest.fixture(scope="module")
def qps():
    mpc, out = WalkingMPC(Params()), []
    for name in ("walk", "lateral-push"):
        simulate(Params(), scenario_push(get_scenario(name), Params()), mpc=mpc, qp_log=out)
    return [{k: np.array(v) for k, v in q.items()} for q in out], mpc


def test_agrees_with_qpoases(qps):
    data, mpc = qps
    f = mpc.formulation
    ref = QPSolver("qpoases", f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
    ours = WQPSolver(f.n_variables, data[0]["A"].shape[0])
    worst = 0.0
    for q in data:
        args = (q["H"], q["g"], q["A"], q["lba"], q["uba"])
        a, b = ref.solve(*args), ours.solve(*args)
        assert b.success, b.status
        worst = max(worst, float(np.abs(a.x - b.x).max()))
    assert worst < 1e-9


def test_statuses(qps):
    data, mpc = qps
    q = data[30]
    ours = WQPSolver(mpc.formulation.n_variables, q["A"].shape[0])
    bad = dict(q, lba=q["uba"] + 1)  # lb > ub
    assert ours.solve(bad["H"], bad["g"], bad["A"], bad["lba"], bad["uba"]).status == "bad input"
    g = q["g"].copy()
    g[0] = np.nan
    assert ours.solve(q["H"], g, q["A"], q["lba"], q["uba"]).status == "bad input"
    A = np.vstack([q["A"], q["A"][:1]])  # the same row twice with disjoint ranges: no solution
    lo = np.append(q["lba"].ravel(), q["uba"].ravel()[0] + 1.0)
    up = np.append(q["uba"].ravel(), q["uba"].ravel()[0] + 2.0)
    lo[0], up[0] = -np.inf, q["uba"].ravel()[0]
    two = WQPSolver(A.shape[1], A.shape[0])
    assert two.solve(q["H"], q["g"], A, lo, up).status == "infeasible"
    iterations = []
    for d in data:
        ours.solve(d["H"], d["g"], d["A"], d["lba"], d["uba"])
        iterations.append(ours.last_iterations)
    pushed = data[int(np.argmax(iterations))]
    ours._work.max_iter = 2  # the bound on additions + drops
    r = ours.solve(pushed["H"], pushed["g"], pushed["A"], pushed["lba"], pushed["uba"])
    assert r.status == "iteration limit" and not r.success


def test_equality_rows(qps):
    """lb == ub rows: the same solution as qpOASES; a contradictory pair is infeasible, a
    repeated one redundant."""
    data, mpc = qps
    f = mpc.formulation
    ref = QPSolver("qpoases", f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
    for k in (5, 30, 60):
        q = data[k]
        lb, ub = q["lba"].ravel().copy(), q["uba"].ravel().copy()
        x0 = ref.solve(q["H"], q["g"], q["A"], lb, ub).x
        ax = q["A"] @ x0
        for row in (0, 5, len(lb) - 1):  # pin rows at a value inside their range
            lo, hi = max(lb[row], ax[row] - 0.01), min(ub[row], ax[row] + 0.01)
            lb[row] = ub[row] = (lo + hi) / 2 if np.isfinite(lo + hi) else ax[row] + 0.001
        args = (q["H"], q["g"], q["A"], lb, ub)
        ours = WQPSolver(f.n_variables, len(lb))
        a, b = ref.solve(*args), ours.solve(*args)
        assert b.success, b.status
        assert np.abs(a.x - b.x).max() < 1e-9
        assert np.abs(q["A"][[0, 5, len(lb) - 1]] @ b.x - lb[[0, 5, len(lb) - 1]]).max() < 1e-9
    q = data[30]
    A = np.vstack([q["A"], q["A"][:1]])
    v = float(q["A"][0] @ ref.solve(q["H"], q["g"], q["A"], q["lba"], q["uba"]).x)
    two = WQPSolver(A.shape[1], A.shape[0])
    for second, status in ((v, "solved"), (v + 1.0, "infeasible")):
        lo = np.append(q["lba"].ravel(), second)
        up = np.append(q["uba"].ravel(), second)
        lo[0] = up[0] = v
        assert two.solve(q["H"], q["g"], A, lo, up).status == status


@pytest.mark.parametrize(
    "flags", [("-O2",), ("-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")]
)
@pytest.mark.parametrize("gram", [False, True])
def test_harness_strict_and_sanitized(qps, tmp_path, flags, gram):
    data, mpc = qps
    exe = build_harness(tmp_path / "harness", flags)
    n, m = write_harness_input(tmp_path / "in.bin", data, gram)
    r = subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin"), "1", "2", "30"],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "runtime error" not in r.stderr and "Sanitizer" not in r.stderr
    status, iterations, x = read_harness_output(tmp_path / "out.bin", len(data), n)
    assert np.all(status == 0) and iterations.max() < 60
    ref = QPSolver(
        "qpoases", mpc.formulation.qp.sparsity_out("H"), mpc.formulation.qp.sparsity_out("A")
    )
    for k in range(0, len(data), 17):
        q = data[k]
        np.testing.assert_allclose(
            x[k], ref.solve(q["H"], q["g"], q["A"], q["lba"], q["uba"]).x, atol=1e-9
        )
    assert Path(exe).exists()
