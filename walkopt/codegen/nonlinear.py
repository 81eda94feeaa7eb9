"""C code generation of the nonlinear MPC (footstep orientations θ free): a directory that builds
with ``make`` (or CMake) using only a C99 compiler and libm.

The directory is the linear one of :func:`walkopt.codegen.generator.generate` (its tables, the
tick's parameter assembly ``walkopt_lmpc_parameters`` and the QP solver ``wqp``), plus:

- ``walkopt_nlp.c/.h``: CasADi's code generator applied to the *same* NLP the Python nonlinear
  MPC solves (:attr:`walkopt.formulation.Formulation.nlp`, θ appended, user constraint sets
  included): ``walkopt_nlp_bounds(p) -> (lbg, ubg)``, ``walkopt_nlp_linear(w, p) -> (f, ∇f, g,
  ∂g/∂w)`` and ``walkopt_nlp_values(w, p) -> (f, g)``;
- ``walkopt_nlp_tables.h``: sizes, J = L⁻ᵀ of the cost's constant Hessian H = LLᵀ (computed once,
  here), the sparsity of ∂g/∂w by rows, the default settings;
- ``walkopt_nmpc.c/.h`` (the SQP loop around ``wqp``, two modes: real-time iteration and converged
  SQP), ``main_nmpc.c``, and a ``Makefile`` and ``CMakeLists.txt`` that build both MPCs, from
  ``codegen/templates``. Generated files are never edited by hand.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import casadi as ca
import numpy as np

from walkopt.codegen.generator import ROOT, generate, write_casadi_c
from walkopt.config import Params, cache_dir
from walkopt.exceptions import ConfigError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.gait.feasibility import check_walkable

CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic"
# (template, name in the generated directory): the nonlinear build files replace the linear ones,
# whose targets they keep.
TEMPLATES = (
    ("walkopt_nmpc.h", "walkopt_nmpc.h"),
    ("walkopt_nmpc.c", "walkopt_nmpc.c"),
    ("main_nmpc.c", "main_nmpc.c"),
    ("Makefile.nmpc", "Makefile"),
    ("CMakeLists.nmpc.txt", "CMakeLists.txt"),
)


def _array(name: str, values: np.ndarray, ctype: str = "double") -> str:
    flat = np.asarray(values).ravel()
    fmt = (lambda v: f"{v:.17g}") if ctype == "double" else (lambda v: str(int(v)))
    chunks = [", ".join(fmt(v) for v in flat[i : i + 6]) for i in range(0, len(flat), 6)]
    return (
        f"static const {ctype} {name}[{flat.size}] = {{\n    " + ",\n    ".join(chunks) + "\n};\n"
    )


def generate_nonlinear(
    out: Path,
    params: Params | None = None,
    extra_constraints: Sequence[ConstraintSet] = (),
) -> Path:
    """Write the nonlinear C MPC of ``params`` (``footsteps.mode = "nonlinear"``) into ``out``.

    Args:
        out: directory to write (created).
        params: the configuration; ``footsteps.mode`` must be ``nonlinear``.
        extra_constraints: user constraint sets (may be nonlinear in w).

    Returns:
        ``out``.
    """
    params = check_walkable(params or Params())
    if params.footsteps.mode != "nonlinear":
        raise ConfigError(
            "footsteps.mode", params.footsteps.mode, "nonlinear (the nonlinear C MPC's scheme)"
        )
    f = Formulation(params, tuple(extra_constraints), footsteps_free=True, orientations_free=True)
    # The linear directory: tables, walkopt_lmpc_parameters (the same parameter vector: the
    # parameters do not depend on whether θ is free) and wqp. User sets are the NLP's only (they
    # may be nonlinear): the linear MPC of this directory has the default constraints.
    linear = {
        "footsteps.mode": "adaptive",
        "solver.backend": "casadi",
        "nonlinear.c_mode": "converged",
    }
    generate(out, params.with_overrides(linear))
    nlp = f.nlp
    w, p = nlp.w, nlp.p
    lo, up = nlp.bounds(p)
    jac = ca.jacobian(nlp.g, w)
    H = ca.hessian(nlp.f, w)[0]
    if ca.depends_on(H, ca.vertcat(w, p)):
        raise ConfigError(
            "footsteps.com_reference",
            params.footsteps.com_reference,
            "reference (a constant Hessian of the cost)",
        )
    H = np.array(ca.Function("H", [], [H])()["o0"])
    J = np.linalg.inv(np.linalg.cholesky(H)).T  # H = L Lᵀ, J = L⁻ᵀ (upper triangular)
    # The yaws' block of H is apart from the rest (the orientation cost is the only term in θ):
    # the SQP adds the constraints' curvature in the yaws' rows and columns, Σ y_i ∂²g_i/∂θ∂w
    # with the QP's row multipliers y, and refactorises by blocks: only J's last m columns change.
    nw, m = w.shape[0], f.m
    theta = w[nw - m :]
    theta_apart = not np.any(H[nw - m :, : nw - m])
    y = ca.SX.sym("y", nlp.g.shape[0])
    # ∂²(yᵀg)/∂θ∂w (m x n): the yaws' rows of the constraints' curvature
    curvature = ca.densify(ca.jacobian(ca.gradient(ca.dot(y, nlp.g), theta), w))
    functions = [
        ca.Function("walkopt_nlp_bounds", [p], [ca.densify(lo), ca.densify(up)], ["p"],
                    ["lbg", "ubg"]),
        ca.Function("walkopt_nlp_linear", [w, p],
                    [nlp.f, ca.densify(ca.gradient(nlp.f, w)), ca.densify(nlp.g), jac.T],
                    ["w", "p"], ["f", "grad_f", "g", "jac_g_t"]),
        ca.Function("walkopt_nlp_values", [w, p], [nlp.f, ca.densify(nlp.g)], ["w", "p"],
                    ["f", "g"]),
        ca.Function("walkopt_nlp_theta_curvature", [w, p, y], [curvature], ["w", "p", "y"],
                    ["h"]),
    ]  # fmt: skip
    write_casadi_c(out, "walkopt_nlp.c", functions)
    pattern = jac.T.sparsity()  # column-compressed storage of ∂g/∂wᵀ: the rows of ∂g/∂w
    n_cop = f.rows["cop"].stop
    if f.rows["cop"].start != 0:
        raise ConfigError("constraint sets", list(f.rows), "the CoP rows first")
    nl = params.nonlinear
    defines = {
        "WALKOPT_NL_NW": w.shape[0],
        "WALKOPT_NL_NG": nlp.g.shape[0],
        "WALKOPT_NL_JAC_NNZ": pattern.nnz(),
        "WALKOPT_NL_COP_ROWS": n_cop,
        "WALKOPT_NL_THETA_CURVATURE": int(theta_apart),
        "WALKOPT_NL_MAX_ITER": nl.max_iter,
        "WALKOPT_NL_CASADI_ARG": max(fn.sz_arg() for fn in functions),
        "WALKOPT_NL_CASADI_RES": max(fn.sz_res() for fn in functions),
        "WALKOPT_NL_CASADI_IW": max(fn.sz_iw() for fn in functions),
        "WALKOPT_NL_CASADI_W": max(fn.sz_w() for fn in functions),
    }
    lines = [
        "/* Generated by walkopt codegen --mode nonlinear: sizes and constant factors of the NLP.",
        " * Do not edit. */",
        "#ifndef WALKOPT_NLP_TABLES_H",
        "#define WALKOPT_NLP_TABLES_H",
        *(f"#define {k} {v}" for k, v in defines.items()),
        f"#define WALKOPT_NL_TOL {nl.tolerance!r}",
        "/* J = L^-T of the cost's constant Hessian H = L L' (upper triangular), and the end of",
        " * each of its rows' nonzeros */",
        _array("walkopt_nl_J", J),
        _array("walkopt_nl_J_end", np.array([np.flatnonzero(r)[-1] + 1 for r in J]), "int"),
        "/* the yaws' block of H (the last M rows and columns), the cost's part */",
        _array("walkopt_nl_H_theta", H[nw - m :, nw - m :]),
        "/* the structural nonzeros of dg/dw by row (CSR), as walkopt_nlp_linear writes them */",
        _array("walkopt_nl_jac_start", np.array(pattern.colind()), "int"),
        _array("walkopt_nl_jac_col", np.array(pattern.row() or [0]), "int"),
        "#endif",
    ]
    (out / "walkopt_nlp_tables.h").write_text("\n".join(lines) + "\n")
    for template, name in TEMPLATES:
        shutil.copy(ROOT / "templates" / template, out / name)
    return out


def build_nonlinear(
    params: Params, extra_constraints: Sequence[ConstraintSet] = (), flags: str = CFLAGS
) -> Path:
    """Generate and compile the nonlinear C MPC of ``params``; returns the shared library
    (``libwalkopt_nmpc.so``, cached by the configuration's hash)."""
    sources = b"".join(p.read_bytes() for p in sorted(ROOT.rglob("*")) if p.is_file())
    # The push, the simulation and the C mode (a run-time setting) do not enter the generated code.
    data = params.to_dict()
    data.pop("push")
    data.pop("simulation")
    data["nonlinear"].pop("c_mode")
    key = json.dumps([data, [c.name for c in extra_constraints], flags], sort_keys=True)
    digest = hashlib.sha256(key.encode() + sources).hexdigest()[:16]
    out = cache_dir("c-nmpc") / digest
    lib = out / "libwalkopt_nmpc.so"
    if not lib.exists() or extra_constraints:  # user sets may differ under the same names
        generate_nonlinear(out, params, tuple(extra_constraints))
        r = subprocess.run(
            ["make", "-C", str(out), "lib", f"CFLAGS={flags}"], capture_output=True, text=True
        )
        if r.returncode != 0:
            raise ConfigError(
                "solver.backend", "c", f"a C build that succeeds ({r.stderr.strip()[-300:]})"
            )
    return lib
