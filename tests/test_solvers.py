"""Every backend agrees with qpOASES to 1e-6 on 50 closed-loop QPs, unperturbed and pushed."""

import numpy as np
import pytest

from walkopt.config import SOLVERS, Params
from walkopt.gait.schedule import FeetState
from walkopt.model.dynamics import CoMState
from walkopt.mpc import WalkingMPC
from walkopt.scenarios import get_scenario, scenario_push
from walkopt.simulation.closed_loop import simulate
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
