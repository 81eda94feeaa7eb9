"""Every backend agrees with qpOASES to 1e-6 on 50 closed-loop QPs, unperturbed and pushed."""

import numpy as np
import pytest

from walkopt.config import SOLVERS, Params
from walkopt.controllers.linear import WalkingMPC
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.simulation.closed_loop import simulate
from walkopt.simulation.scenarios import get_scenario, scenario_push
from walkopt.solvers import QPSolver


def _closed_loop_qps(n_each=25):
    """QPs of ticks of the unperturbed walk and of the lateral push (after the push)."""
    params = Params()
    mpc = WalkingMPC(params)
    out = []
    for push in (None, scenario_push(get_scenario("lateral-push"), params)):
        r = simulate(params, push, mpc=mpc)
        start = 0 if push is None else int(push.time / 0.1) + 1
        ks = np.linspace(start, r.ticks - 1, n_each).astype(int)
        for k in ks:
            c = mpc.timing.known(k)
            landed = [j for j in range(c + 1)]
            swing = r.fine_swing[k * 20] if k * 20 < len(r.fine_swing) else r.footsteps[c - 1]
            feet = FeetState(r.footsteps[landed], r.theta[landed], swing)
            out.append(mpc.qp_data(k, CoMState(r.states[k][:, 0], r.states[k][:, 1]), feet))
    return mpc, out


@pytest.fixture(scope="module")
def qps():
    return _closed_loop_qps()


@pytest.mark.parametrize("name", [s for s in SOLVERS if s != "qpoases"])
def test_backends_agree(qps, name):
    mpc, data = qps
    assert len(data) == 50
    f = mpc.formulation
    ref = QPSolver("qpoases", f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
    other = QPSolver(name, f.qp.sparsity_out("H"), f.qp.sparsity_out("A"))
    worst = 0.0
    for qp in data:
        args = (qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"])
        a, b = ref.solve(*args), other.solve(*args)
        assert a.success and b.success, (a.status, b.status)
        worst = max(worst, float(np.max(np.abs(a.x - b.x))))
    assert worst < 1e-6, f"{name}: max difference {worst:.2e}"


def test_failure_is_a_status(qps):
    mpc, data = qps
    qp = dict(data[0])
    qp["lba"] = qp["uba"] + 1.0  # empty feasible set
    f = mpc.formulation
    r = QPSolver("qpoases", f.qp.sparsity_out("H"), f.qp.sparsity_out("A")).solve(
        qp["H"], qp["g"], qp["A"], qp["lba"], qp["uba"]
    )
    assert not r.success and r.status


def test_export_qps_roundtrip(tmp_path):
    """The exported QPs, re-solved independently, give the exported solutions and active sets."""
    import subprocess
    import sys

    from walkopt.analysis.qp_export import active_set

    out = subprocess.run(
        [sys.executable, "-m", "walkopt", "export-qps", "--scenario", "lateral-push",
         "--out", str(tmp_path / "q.npz")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    d = np.load(tmp_path / "q.npz")
    assert d["H"].shape == (111, 34, 34) and d["A"].shape == (111, 36, 34)
    import casadi as ca

    s = QPSolver("daqp", ca.Sparsity.dense(34, 34), ca.Sparsity.dense(36, 34))
    for k in range(0, 111, 10):
        r = s.solve(d["H"][k], d["g"][k], d["A"][k], d["lba"][k], d["uba"][k])
        np.testing.assert_allclose(r.x, d["x"][k], atol=1e-6)
        np.testing.assert_array_equal(
            active_set(d["A"][k] @ d["x"][k], d["lba"][k], d["uba"][k]), d["active"][k]
        )
    assert (d["active"] != 0).any()
