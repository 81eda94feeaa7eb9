"""The status codes of walkopt's C code, one table for the QP solver (``WQP_*`` in
``codegen/solver/wqp.h``) and the generated MPC (``WALKOPT_*`` in ``walkopt_lmpc.h``), which use the
same numbers."""

STATUS = {0: "solved", 1: "infeasible", 2: "iteration limit", 3: "bad input"}


def status_text(code: int) -> str:
    """The name of C status ``code`` (the number itself when unknown)."""
    return STATUS.get(code, str(code))
