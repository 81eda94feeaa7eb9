"""C code generation of the linear MPC: a directory that builds with ``make`` (or CMake) using
only a C99 compiler and libm.

- ``walkopt_qp_data.c/.h``: CasADi's code generator applied to the *same* ``casadi.Function`` the
  Python MPC evaluates (:attr:`walkopt.formulation.Formulation.qp`), user constraint sets included;
  its Hessian output is left out because it is constant: J = L⁻ᵀ of its Cholesky factor L is
  computed here, once, and written as a table.
- ``walkopt_tables.h``: sizes, the gait's support schedule (which footsteps support each sample,
  lift-off and touchdown samples), the sole, J, the reference footsteps of the configuration
  (used by ``main.c``), and per gait phase the dual matrix G = A H⁻¹ Aᵀ of the solver (below).
- ``walkopt_lmpc.c/.h``, ``walkopt_loop.c/.h`` (a whole closed-loop run around the tick, for
  fast sweeps), ``wqp.c/.h``, ``main.c``, ``Makefile``, ``CMakeLists.txt``: copied from
  ``codegen/templates`` and ``codegen/solver``. Generated files are never edited by hand.
"""

from __future__ import annotations

import dataclasses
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
from walkopt.gait.schedule import LANDED_SLOTS, FeetState, Schedule, TickLayout, tick_function

# The C templates, solver core and harnesses: the top-level codegen/ folder, reached through the
# link walkopt/codegen/sources in a checkout and copied there in the wheel.
ROOT = Path(__file__).parent / "sources"
# Above this many nonzeros of G in all (a double and an int each), the per-phase tables are left
# out (the solver then forms the columns of G it needs at run time).
MAX_GRAM_NONZEROS = 1_000_000
TEMPLATES = ("walkopt_lmpc.h", "walkopt_lmpc.c", "walkopt_loop.h", "walkopt_loop.c", "main.c",
             "Makefile", "CMakeLists.txt")  # fmt: skip


def write_casadi_c(out: Path, name: str, functions: list[ca.Function]) -> Path:
    """CasADi's C code of ``functions`` in ``out/name`` (and its header), with a pragma silencing
    ``-Wunused-parameter`` (its work arguments) so that the directory builds with ``-Werror``."""
    gen = ca.CodeGenerator(name, {"with_header": True, "casadi_int": "long long int"})
    for fn in functions:
        gen.add(fn)
    gen.generate(str(out) + "/")
    source = out / name
    source.write_text(
        "/* walkopt: CasADi's generated functions leave some work arguments unused. */\n"
        '#if defined(__GNUC__)\n#pragma GCC diagnostic ignored "-Wunused-parameter"\n#endif\n'
        + source.read_text()
    )
    return source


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
    mode = params.footsteps.mode
    if mode not in ("adaptive", "fixed"):
        raise ConfigError("footsteps.mode", mode, "adaptive or fixed (the linear C MPC's schemes)")
    if mode == "fixed" and params.gait.step_timing != "fixed":
        raise ConfigError(
            "gait.step_timing",
            params.gait.step_timing,
            "fixed with footsteps.mode = fixed in the generated C MPC",
        )
    f = Formulation(
        params, extra_constraints, footsteps_free=mode == "adaptive", orientations_free=False
    )
    # The relaxed variant (footsteps.relaxed_weight > 0): after a detected push, for
    # footsteps.relax_steps touchdowns, the QP of a lower footstep weight: another H and g, the
    # same A, so its own J and G tables beside the nominal ones (suffix _relaxed).
    # (The fixed scheme has no footstep weight to relax: as in the Python MPC, none.)
    variants = {"": f}
    if params.footsteps.relaxed_weight > 0 and f.footsteps_free:
        relaxed = dataclasses.replace(
            params,
            weights=dataclasses.replace(params.weights, footstep=params.footsteps.relaxed_weight),
        )
        variants["_relaxed"] = Formulation(
            relaxed, extra_constraints, footsteps_free=True, orientations_free=False
        )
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

    # The QP data without H: g, lba, uba; and apart (needed only when no phase table serves) A's
    # structural nonzeros, by rows: the sparse output of Aᵀ, whose column-compressed storage is
    # A's rows (CSR, the pattern written as a table).
    inputs = [ca.SX.sym(k, *s) for k, s in shapes.items()]
    A = f.qp(*inputs)[2]
    functions = []
    for sfx, fv in variants.items():
        g, lba, uba = (fv.qp(*inputs)[i] for i in (1, 3, 4))
        functions.append(ca.Function(
            f"walkopt_qp_data{sfx}",
            inputs,
            [ca.densify(g), ca.densify(lba), ca.densify(uba)],
            list(shapes),
            ["g", "lba", "uba"],
        ))  # fmt: skip
    matrix = ca.Function("walkopt_qp_matrix", inputs, [A.T], list(shapes), ["At"])
    pattern = A.T.sparsity()
    # The tick's parameters from its layout: the Function the Python schedule evaluates.
    tick = tick_function(f.sole, params.robot.safety_margin, N, m)
    functions += [matrix, tick]
    adaptive_timing = params.gait.step_timing == "adaptive"
    if adaptive_timing:  # choosing among touchdown candidates: the full cost (15), constants in
        for sfx, fv in variants.items():
            nlp = fv.nlp
            functions.append(
                ca.Function(f"walkopt_cost{sfx}", [nlp.w, nlp.p], [nlp.f], ["u", "p"], ["f"])
            )
    if adaptive_timing or len(variants) > 1:  # push detection: the CoM velocity predicted
        u = ca.SX.sym("u", f.n_variables)
        velocity = f.predict(u, *inputs)[2][0, :].T
        functions.append(ca.Function("walkopt_next_velocity", [u, *inputs], [velocity]))
    write_casadi_c(out, "walkopt_qp_data.c", functions)

    # Constant Hessian: factorise once.
    values = schedule.parameters(0, *schedule.initial_state())
    starts, offset = [], 0
    for s in shapes.values():
        starts.append(offset)
        offset += s[0] * s[1]
    key, key_index, phase_of, matrices = _phases(schedule, list(shapes), inputs, A)
    Js = {
        sfx: np.linalg.inv(np.linalg.cholesky(np.array(fv.qp(**values)["H"]))).T
        for sfx, fv in variants.items()
    }
    tables = [_factor_tables(sfx, J, matrices) for sfx, J in Js.items()]
    if sum(nnz for _, nnz in tables) > MAX_GRAM_NONZEROS:  # no phases: the general path only
        key, phase_of, matrices = [], [-1] * t.end_sample, []
        tables = [_factor_tables(sfx, J, matrices) for sfx, J in Js.items()]
    factor_tables = [line for lines, _ in tables for line in lines]
    a_row, a_col, a_val = _sparse_rows(matrices)
    support = np.full((t.end_sample + N + 1, 2), -1, dtype=int)
    for s in range(t.end_sample + N + 1):
        feet = t.support(s).footsteps
        support[s, : len(feet)] = feet
    nf = t.n_footsteps
    ref = np.column_stack([schedule.reference.positions, schedule.reference.theta])
    n_rows_cop = f.rows["cop"].stop
    if tick.size1_out("p") != offset:
        raise ConfigError("tick parameters", tick.size1_out("p"), f"{offset} QP parameters")
    layouts = _Layouts()
    layout_of = [layouts.add(schedule.layout(k)) for k in range(t.end_sample)]
    candidates = _candidates(schedule, params, layouts)
    defines = {
        "WALKOPT_N": N,
        "WALKOPT_M": m,
        "WALKOPT_MF": m if f.footsteps_free else 0,
        "WALKOPT_V": V,
        "WALKOPT_NV": f.n_variables,
        "WALKOPT_NR": int(A.shape[0]),
        "WALKOPT_NP": offset,
        "WALKOPT_N_INPUTS": len(shapes),
        "WALKOPT_TICKS": t.end_sample,
        "WALKOPT_N_SINGLE": t.n_single,
        "WALKOPT_N_FOOTSTEPS": nf,
        "WALKOPT_N_REFERENCE": len(ref),
        "WALKOPT_COP_ROWS": n_rows_cop,
        "WALKOPT_ROWS_PER_SAMPLE": f.sole.n_rows,
        "WALKOPT_A_NNZ": pattern.nnz(),
        "WALKOPT_CASADI_ARG": max(fn.sz_arg() for fn in functions),
        "WALKOPT_CASADI_RES": max(fn.sz_res() for fn in functions),
        "WALKOPT_CASADI_IW": max(fn.sz_iw() for fn in functions),
        "WALKOPT_CASADI_W": max(fn.sz_w() for fn in functions),
        "WALKOPT_SLOTS": LANDED_SLOTS + m,
        "WALKOPT_LANDED_SLOTS": LANDED_SLOTS,
        "WALKOPT_TICK_RES": tick.n_out(),
        "WALKOPT_TICK_IW": tick.sz_iw(),
        "WALKOPT_TICK_W": tick.sz_w(),
        "WALKOPT_N_LAYOUTS": len(layouts.flat),
        "WALKOPT_ADAPTIVE_TIMING": int(adaptive_timing),
        "WALKOPT_REACTION_SAMPLES": t.reaction_samples(params.gait.min_reaction_time),
        "WALKOPT_N_CANDIDATES": len(candidates["touchdown"]),
        "WALKOPT_N_KEY": len(key_index),
        "WALKOPT_N_PHASES": len(matrices),
        "WALKOPT_RELAXED": int(len(variants) > 1),
        "WALKOPT_RELAX_STEPS": params.footsteps.relax_steps,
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
        *factor_tables,
        "/* per gait phase: the parameter entries A depends on (indices into the parameter vector),",
        " * their values when the phase's A and G = A H^-1 A' were computed, and the phase of each",
        " * sample (-1: none) */",
        _array("walkopt_key_index", np.array(key_index or [0]), "int"),
        _array("walkopt_phase_key", np.array(key) if len(key) else np.zeros(1)),
        _array("walkopt_phase_of", np.array(phase_of), "int"),
        "/* per phase, A by sparse rows (identical rows stored once): row i's nonzeros are",
        " * entries walkopt_A_row[phase][2i] .. [2i+1]-1 of the col/val arrays */",
        _array("walkopt_A_row", np.array(a_row) if a_row else np.zeros((1, 1)), "int", rows=True),
        _array("walkopt_A_col", np.array(a_col or [0]), "int"),
        _array("walkopt_A_val", np.array(a_val or [0.0])),
        "/* the structural nonzeros of A by row (CSR), as walkopt_qp_matrix writes them */",
        _array("walkopt_A_struct_start", np.array(pattern.colind()), "int"),
        _array("walkopt_A_struct_col", np.array(pattern.row() or [0]), "int"),
        _array("walkopt_sole_normals", f.sole.normals),
        _array("walkopt_sole_offsets", f.sole.offsets),
        "/* the tick layouts (gait/schedule.py, Schedule.layout): the layout of each sample, and",
        " * per layout share, yaw_of, pair (N x SLOTS, column-major), the reference rows, sides",
        " * and swing times [s] of the future footsteps */",
        _array("walkopt_layout_of", np.array(layout_of), "int"),
        *(
            _array(f"walkopt_layout_{name}", np.array([x[name] for x in layouts.flat]), ctype, True)
            for name, ctype in (
                ("share", "double"),
                ("yaw_of", "double"),
                ("pair", "double"),
                ("reference_rows", "int"),
                ("step_side", "double"),
                ("swing_time", "double"),
            )
        ),
        "/* step timing adaptation: per nominal sample, the other touchdown samples of the next",
        " * footstep (entries walkopt_candidate_start[k] .. [k+1]-1), the tick's layout under",
        " * each (-1: none) and whether the horizon fits */",
        *(
            _array(f"walkopt_candidate_{name}", np.array(v or [0]), "int")
            for name, v in candidates.items()
        ),
        f"#define WALKOPT_PUSH_DETECTION {params.footsteps.push_detection!r}",
        "/* for callers' plants (main.c): the sole, the support of each sample (footsteps; the",
        " * second is -1 in single support), touchdown and lift-off samples */",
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


class _Layouts:
    """Distinct tick layouts, flattened column-major as the tick Function reads them."""

    def __init__(self) -> None:
        self.index: dict[bytes, int] = {}
        self.flat: list[dict[str, np.ndarray]] = []

    def add(self, x: TickLayout) -> int:
        flat = {
            "share": x.share.ravel(order="F"),
            "yaw_of": x.yaw_of.ravel(order="F"),
            "pair": x.pair.ravel(order="F"),
            "reference_rows": x.reference_rows,
            "step_side": x.step_side,
            "swing_time": x.swing_time,
        }
        key = b"".join(np.asarray(v, dtype=float).tobytes() for v in flat.values())
        if key not in self.index:
            self.index[key] = len(self.flat)
            self.flat.append(flat)
        return self.index[key]


def _candidates(schedule: Schedule, params: Params, layouts: _Layouts) -> dict[str, list[int]]:
    """For ``gait.step_timing = adaptive``: per sample k of the nominal walk, the touchdown
    samples s the footstep j = F_{c+1} may be moved to
    (:meth:`~walkopt.gait.timing.GaitTiming.touchdown_window`), and j = F_c too while a delay could
    still hold it in the air; the layout of the tick under each (-1: the horizon would need more
    than m footsteps) and whether it fits (``horizon_fits``). Entries ``start[k]`` …
    ``start[k + 1] - 1``. Empty with fixed timing."""
    t, g = schedule.timing, params.gait
    out: dict[str, list[int]] = {"start": [], "step": [], "touchdown": [], "layout": [], "fits": []}
    for k in range(t.end_sample):
        out["start"].append(len(out["touchdown"]))
        if g.step_timing != "adaptive":
            continue
        c = t.known(k)
        for j in (c, c + 1):
            if not 2 <= j < t.n_footsteps:
                continue
            for s in t.touchdown_window(j, k, g.single_support_min, g.single_support_max):
                timing = t.with_touchdown(j, s)
                fits = timing.horizon_fits(k, j - 1, schedule.N, schedule.m)
                try:
                    index = layouts.add(dataclasses.replace(schedule, timing=timing).layout(k))
                except ConfigError:  # a support beyond the m footstep slots
                    index, fits = -1, False
                for name, v in zip(out, (None, j, s, index, int(fits)), strict=True):
                    if v is not None:
                        out[name].append(v)
    out["start"].append(len(out["touchdown"]))
    return out


def _phases(
    schedule: Schedule, names: list[str], inputs: list, A: ca.SX
) -> tuple[list[float], list[int], list[int], list[np.ndarray]]:
    """The constraint matrix A depends on a few parameters only (support weights, yaws, sides):
    their indices in the parameter vector, and for each sample of the walk with the
    configuration's reference footsteps their values (the phase's key) and A, one per distinct
    key. The C code uses a phase's tables only when the tick's key equals it exactly (A is then
    the tick's matrix, as CasADi evaluates it)."""
    t = schedule.timing
    p = ca.vertcat(*(ca.vec(s) for s in inputs))
    key_index = sorted(set(ca.jacobian(ca.vec(A), p).sparsity().get_col()))
    matrix = ca.Function("A", inputs, [A])
    ref = schedule.reference
    keys: dict[bytes, int] = {}
    key, phase_of, matrices = [], [], []
    com, _ = schedule.initial_state()
    for k in range(t.end_sample):
        c = t.known(k)
        feet = FeetState(ref.positions[: c + 1].copy(), ref.theta[: c + 1].copy(), ref.positions[c])
        values = schedule.parameters(k, com, feet)
        vec = np.concatenate([np.asarray(values[n], dtype=float).ravel(order="F") for n in names])
        kv = vec[key_index]
        if kv.tobytes() not in keys:
            keys[kv.tobytes()] = len(matrices)
            matrices.append(np.array(matrix(*(values[n] for n in names))))
            key.extend(kv.tolist())
        phase_of.append(keys[kv.tobytes()])
    return key, key_index, phase_of, matrices


def _factor_tables(sfx: str, J: np.ndarray, matrices: list[np.ndarray]) -> tuple[list[str], int]:
    """C tables of one QP variant (suffix ``sfx``): J = L⁻ᵀ of its constant H = L Lᵀ (upper
    triangular) and the end of each of its rows' nonzeros; per phase, the dual matrix
    G = A H⁻¹ Aᵀ = (A J)(A J)ᵀ by sparse rows (identical rows stored once: row i's nonzeros are
    entries walkopt_G_row[phase][2i] .. [2i+1]-1 of the col/val arrays) and the weights
    1/sqrt(G_ii) of the rows' violations. Returns the tables and G's nonzeros in all."""
    grams = []
    for Ak in matrices:
        M = Ak @ J
        G = M @ M.T
        grams.append((G + G.T) / 2)
    g_row, g_col, g_val = _sparse_rows(grams)
    scales = [1 / np.sqrt(np.where(G.diagonal() > 0, G.diagonal(), 1.0)) for G in grams]
    return [
        f"/* variant '{sfx}': J = L^-T (H = L L', upper triangular), the end of each of its rows'",
        " * nonzeros; per phase G = A H^-1 A' by sparse rows (row i: entries G_row[phase][2i] ..",
        " * [2i+1]-1 of the col/val arrays) and the weights 1/sqrt(G_ii) of the rows' violations */",
        _array(f"walkopt_J{sfx}", J),
        _array(f"walkopt_J_end{sfx}", np.array([np.flatnonzero(row)[-1] + 1 for row in J]), "int"),
        _array(f"walkopt_G_row{sfx}", np.array(g_row) if g_row else np.zeros((1, 1)), "int", True),
        _array(f"walkopt_G_col{sfx}", np.array(g_col or [0]), "int"),
        _array(f"walkopt_G_val{sfx}", np.array(g_val or [0.0])),
        _array(
            f"walkopt_row_scale{sfx}", np.array(scales) if scales else np.zeros((1, 1)), rows=True
        ),
    ], sum(int((G != 0).sum()) for G in grams)


def _sparse_rows(matrices: list[np.ndarray]) -> tuple[list[list[int]], list[int], list[float]]:
    """The matrices by sparse rows, each distinct row stored once: per matrix (start, end) of each
    row's nonzeros in the shared column and value lists."""
    rows, cols, vals, stored = [], [], [], {}
    for M in matrices:
        pairs = []
        for row in M:
            nz = np.flatnonzero(row)
            k = (nz.tobytes(), row[nz].tobytes())
            if k not in stored:
                stored[k] = (len(cols), len(cols) + len(nz))
                cols.extend(nz.tolist())
                vals.extend(row[nz].tolist())
            pairs.extend(stored[k])
        rows.append(pairs)
    return rows, cols, vals
