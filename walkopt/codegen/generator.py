"""C code generation of the linear MPC: a directory that builds with ``make`` (or CMake) using
only a C99 compiler and libm.

- ``walkopt_qp_data.c/.h``: CasADi's code generator applied to the *same* ``casadi.Function`` the
  Python MPC evaluates (:attr:`walkopt.formulation.Formulation.qp`), user constraint sets included;
  its Hessian output is left out because it is constant: its Cholesky factor L and J = L⁻ᵀ are
  computed here, once, and written as tables.
- ``walkopt_tables.h``: sizes, the gait's support schedule (which footsteps support each sample,
  lift-off and touchdown samples), the sole, L and J, and the reference footsteps of the
  configuration (used by ``main.c``).
- ``walkopt_lmpc.c/.h``, ``wqp.c/.h``, ``main.c``, ``Makefile``, ``CMakeLists.txt``: copied from
  ``codegen/templates`` and ``codegen/solver``. Generated files are never edited by hand.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import casadi as ca
import numpy as np

from walkopt.config import Params
from walkopt.exceptions import ConfigError
from walkopt.formulation import Formulation
from walkopt.formulation.constraints import ConstraintSet
from walkopt.formulation.horizon import ParameterSymbols
from walkopt.gait.feasibility import check_walkable
from walkopt.gait.schedule import Schedule

# The C templates, solver core and harnesses: the top-level codegen/ folder, reached through the
# link walkopt/codegen/sources in a checkout and copied there in the wheel.
ROOT = Path(__file__).parent / "sources"
TEMPLATES = ("walkopt_lmpc.h", "walkopt_lmpc.c", "main.c", "Makefile", "CMakeLists.txt")


def _array(name: str, values: np.ndarray, ctype: str = "double", rows: bool = False) -> str:
    """A C array: flat (row-major), or with ``rows`` a 2-D array with a brace per row."""
    values = np.asarray(values)

    def fmt(v: float) -> str:
        return f"{v:.17g}" if ctype == "double" else str(int(v))

    if rows:
        body = ",\n    ".join("{" + ", ".join(fmt(v) for v in row) + "}" for row in values)
        shape = f"[{values.shape[0]}][{values.shape[1]}]"
    else:
        flat = values.ravel()
        chunks = [", ".join(fmt(v) for v in flat[i : i + 6]) for i in range(0, len(flat), 6)]
        body = ",\n    ".join(chunks)
        shape = f"[{flat.size}]"
    return f"static const {ctype} {name}{shape} = {{\n    {body}\n}};\n"


def generate(
    out: Path,
    params: Params | None = None,
    extra_constraints: tuple[ConstraintSet, ...] = (),
) -> Path:
    """Write the C MPC of ``params`` (linear, footsteps adaptive) into ``out``; returns ``out``."""
    params = check_walkable(params or Params())
    if params.footsteps.mode != "adaptive":
        raise ConfigError("footsteps.mode", params.footsteps.mode, "adaptive (the C MPC's scheme)")
    f = Formulation(params, extra_constraints, footsteps_free=True, orientations_free=False)
    schedule = Schedule.from_params(params, f.sole, f.N, f.m)
    if not f.constant_hessian:
        raise ConfigError(
            "footsteps.com_reference",
            params.footsteps.com_reference,
            "reference (constant Hessian)",
        )
    out.mkdir(parents=True, exist_ok=True)
    t, N, m, V = schedule.timing, f.N, f.m, len(f.sole.offsets)
    shapes = ParameterSymbols.shapes(N, m, V)

    # The QP data without H: g, and A transposed (so that the dense column-major output is A
    # row-major, as wqp reads it), lba, uba.
    inputs = [ca.SX.sym(k, *s) for k, s in shapes.items()]
    g, A, lba, uba = (f.qp(*inputs)[i] for i in (1, 2, 3, 4))
    data = ca.Function(
        "walkopt_qp_data",
        inputs,
        [ca.densify(g), ca.densify(A.T), ca.densify(lba), ca.densify(uba)],
        list(shapes),
        ["g", "At", "lba", "uba"],
    )
    gen = ca.CodeGenerator(
        "walkopt_qp_data.c", {"with_header": True, "casadi_int": "long long int"}
    )
    gen.add(data)
    gen.generate(str(out) + "/")
    source = out / "walkopt_qp_data.c"
    source.write_text(
        "/* walkopt: CasADi's generated functions leave some work arguments unused. */\n"
        '#if defined(__GNUC__)\n#pragma GCC diagnostic ignored "-Wunused-parameter"\n#endif\n'
        + source.read_text()
    )

    # Constant Hessian: factorise once.
    values = schedule.parameters(0, *schedule.initial_state())
    H = np.array(f.qp(**values)["H"])
    L = np.linalg.cholesky(H)
    J = np.linalg.inv(L).T
    starts, offset = [], 0
    for s in shapes.values():
        starts.append(offset)
        offset += s[0] * s[1]
    support = np.full((t.end_sample + N + 1, 2), -1, dtype=int)
    for s in range(t.end_sample + N + 1):
        feet = t.support(s).footsteps
        support[s, : len(feet)] = feet
    nf = t.n_footsteps
    ref = np.column_stack([schedule.reference.positions, schedule.reference.theta])
    n_rows_cop = f.rows["cop"].stop
    defines = {
        "WALKOPT_N": N,
        "WALKOPT_M": m,
        "WALKOPT_V": V,
        "WALKOPT_NV": f.n_variables,
        "WALKOPT_NR": int(A.shape[0]),
        "WALKOPT_NP": offset,
        "WALKOPT_TICKS": t.end_sample,
        "WALKOPT_N_SINGLE": t.n_single,
        "WALKOPT_N_FOOTSTEPS": nf,
        "WALKOPT_N_REFERENCE": len(ref),
        "WALKOPT_COP_ROWS": n_rows_cop,
        "WALKOPT_ROWS_PER_SAMPLE": f.sole.n_rows,
        "WALKOPT_CASADI_ARG": data.sz_arg(),
        "WALKOPT_CASADI_RES": data.sz_res(),
        "WALKOPT_CASADI_IW": data.sz_iw(),
        "WALKOPT_CASADI_W": data.sz_w(),
    }
    floats = {
        "WALKOPT_T": t.T,
        "WALKOPT_MARGIN": params.robot.safety_margin,
        "WALKOPT_COM_HEIGHT": params.robot.com_height,
        "WALKOPT_GRAVITY": params.robot.gravity,
    }
    lines = [
        "/* Generated by walkopt codegen: sizes, schedule and constant factors. Do not edit. */",
        "#ifndef WALKOPT_TABLES_H",
        "#define WALKOPT_TABLES_H",
        *(f"#define {k} {v}" for k, v in defines.items()),
        *(f"#define {k} {v!r}" for k, v in floats.items()),
        *(f"#define WALKOPT_P_{k.upper()} {s}" for k, s in zip(shapes, starts, strict=True)),
        _array("walkopt_param_start", np.array(starts), "int"),
        _array("walkopt_L", L),
        _array("walkopt_Jinit", J),
        _array("walkopt_sole_normals", f.sole.normals),
        _array("walkopt_sole_offsets", f.sole.offsets),
        "/* footsteps supporting sample s (the second is -1 in single support) */",
        _array("walkopt_support", support, "int", rows=True),
        _array("walkopt_known", np.array([t.known(k) for k in range(t.end_sample)]), "int"),
        _array("walkopt_touchdown", np.array([max(t.touchdown(j), -1) for j in range(nf)]), "int"),
        _array(
            "walkopt_liftoff", np.array([t.liftoff(j) if j >= 2 else -1 for j in range(nf)]), "int"
        ),
        "/* the reference footsteps of the configuration (x, y, yaw), padding included */",
        _array("walkopt_reference", ref, rows=True),
        "#endif",
    ]
    (out / "walkopt_tables.h").write_text("\n".join(lines) + "\n")
    for name in TEMPLATES:
        shutil.copy(ROOT / "templates" / name, out / name)
    for name in ("wqp.c", "wqp.h"):
        shutil.copy(ROOT / "solver" / name, out / name)
    return out
