"""``walkopt bench``: speed of every solver path on one recorded closed-loop QP sequence.

- :mod:`~walkopt.analysis.bench.recording`: the sequence (every tick of the paper's scenarios).
- :mod:`~walkopt.analysis.bench.qp_backends`: CasADi's QP backends from Python, and the full tick.
- :mod:`~walkopt.analysis.bench.c_mpc`: the generated C MPC in a C loop, per horizon N.
- :mod:`~walkopt.analysis.bench.peers`: DAQP and quadprog on the same QPs.
- :mod:`~walkopt.analysis.bench.nonlinear`: the nonlinear MPC's SQP and ipopt in closed loop.

Machines drift, so only ratios measured in the same run are meaningful.
"""
