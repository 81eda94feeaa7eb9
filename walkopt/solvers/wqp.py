"""Python access to walkopt's own C QP solver (``codegen/solver/wqp.c``) through ctypes.

The shared library is compiled on first use with the system C compiler (``cc``, C99, ``-O2``)
into a cache folder keyed by the source's hash. The solver is the Goldfarb-Idnani dual active set
of ``wqp.h``; J = L⁻ᵀ of the (constant) Hessian H = L Lᵀ is computed once per distinct H.
"""

from __future__ import annotations

import ctypes
import hashlib
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from walkopt.config import cache_dir
from walkopt.exceptions import ConfigError
from walkopt.solvers.qp import QPResult
from walkopt.solvers.status import status_text

# codegen/solver, through the link walkopt/codegen/sources (a copy in the wheel).
SOURCE_DIR = Path(__file__).resolve().parents[1] / "codegen" / "sources" / "solver"


class _QP(ctypes.Structure):
    _fields_ = [
        ("n", ctypes.c_int),
        ("m", ctypes.c_int),
        ("J", ctypes.POINTER(ctypes.c_double)),
        ("g", ctypes.POINTER(ctypes.c_double)),
        ("A", ctypes.POINTER(ctypes.c_double)),
        ("lb", ctypes.POINTER(ctypes.c_double)),
        ("ub", ctypes.POINTER(ctypes.c_double)),
        ("G", ctypes.POINTER(ctypes.c_double)),
        ("A_row", ctypes.POINTER(ctypes.c_int)),
        ("A_col", ctypes.POINTER(ctypes.c_int)),
        ("A_val", ctypes.POINTER(ctypes.c_double)),
        ("J_end", ctypes.POINTER(ctypes.c_int)),
        ("G_row", ctypes.POINTER(ctypes.c_int)),
        ("G_col", ctypes.POINTER(ctypes.c_int)),
        ("G_val", ctypes.POINTER(ctypes.c_double)),
        ("row_scale", ctypes.POINTER(ctypes.c_double)),
    ]


class _Work(ctypes.Structure):
    _fields_ = [
        ("n", ctypes.c_int),
        ("m", ctypes.c_int),
        ("max_iter", ctypes.c_int),
        ("tol", ctypes.c_double),
        ("iterations", ctypes.c_int),
        ("n_active", ctypes.c_int),
    ]


def _compiler() -> str:
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise ConfigError("solver.name", "wqp", "a C compiler (cc) on the PATH")
    return compiler


def build_library(flags: tuple[str, ...] = ("-O2",)) -> Path:
    """Compile ``wqp.c`` into a shared library (cached by source hash and flags)."""
    source = SOURCE_DIR / "wqp.c"
    if not source.is_file():
        raise ConfigError("solver.name", "wqp", f"a source checkout with {source}")
    compiler = _compiler()
    digest = hashlib.sha256(
        source.read_bytes() + (SOURCE_DIR / "wqp.h").read_bytes() + " ".join(flags).encode()
    ).hexdigest()[:16]
    out = cache_dir("wqp") / digest / "libwqp.so"
    if not out.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(".tmp.so")
        subprocess.run([compiler, "-std=c99", *flags, "-shared", "-fPIC", str(source), "-o", str(tmp), "-lm"],
                       check=True, capture_output=True)  # fmt: skip
        tmp.replace(out)  # atomic: parallel workers may build at once
    return out


def _ptr(a: np.ndarray, kind=ctypes.c_double):
    return a.ctypes.data_as(ctypes.POINTER(kind))


class WQPSolver:
    """``solve(H, g, A, lba, uba, warm)`` with the C solver; same result type as ``QPSolver``."""

    name = "wqp"

    def __init__(self, n: int, m: int) -> None:
        self.lib = ctypes.CDLL(str(build_library()))
        self.lib.wqp_solve.restype = ctypes.c_int
        self.lib.wqp_doubles.restype = ctypes.c_size_t
        self.lib.wqp_ints.restype = ctypes.c_size_t
        self.n, self.m = n, m
        self._work = _Work()
        if self.lib.wqp_init(ctypes.byref(self._work), n, m) != 0:
            raise ConfigError("wqp sizes", (n, m), "1 <= n <= 10000 and 0 <= m <= 10000")
        self._doubles = np.zeros(self.lib.wqp_doubles(n, m))
        self._ints = np.zeros(self.lib.wqp_ints(n, m), dtype=np.intc)
        self._h_key: bytes | None = None
        self.last_active: np.ndarray = np.zeros(0, dtype=np.intc)
        self.last_iterations = 0

    def solve(self, H, g, A, lba, uba, warm: np.ndarray | None = None) -> QPResult:
        start = time.perf_counter()
        H = np.ascontiguousarray(np.asarray(H, dtype=float))
        key = H.tobytes()
        if key != self._h_key:  # constant Hessian: factorised once
            self._J = np.ascontiguousarray(np.linalg.inv(np.linalg.cholesky(H)).T)
            self._h_key = key
        g = np.ascontiguousarray(np.asarray(g, dtype=float).ravel())
        A = np.ascontiguousarray(np.asarray(A, dtype=float))
        lb = np.ascontiguousarray(np.asarray(lba, dtype=float).ravel())
        ub = np.ascontiguousarray(np.asarray(uba, dtype=float).ravel())
        qp = _QP(self.n, self.m, _ptr(self._J), _ptr(g), _ptr(A), _ptr(lb), _ptr(ub), None)
        x = np.zeros(self.n)
        w = np.ascontiguousarray(warm if warm is not None else np.zeros(0), dtype=np.intc)
        status = self.lib.wqp_solve(
            ctypes.byref(qp), ctypes.byref(self._work), _ptr(self._doubles),
            _ptr(self._ints, ctypes.c_int), _ptr(w, ctypes.c_int), len(w), _ptr(x),
        )  # fmt: skip
        q = self._work.n_active
        self.last_active = self._ints[:q].copy()
        self.last_iterations = self._work.iterations
        return QPResult(x, status == 0, status_text(status), time.perf_counter() - start)


HARNESS = SOURCE_DIR.parent / "harness" / "wqp_harness.c"


def write_harness_input(path: Path, qps: list[dict], gram: bool = False) -> tuple[int, int]:
    """Write QPs (H, g, A, lba, uba) for ``codegen/harness/wqp_harness.c``, with ``gram`` also
    G = A H⁻¹ Aᵀ of each (as the MPC's per-phase tables give it); returns (n, m)."""
    n = int(np.asarray(qps[0]["g"]).size)
    m = int(np.asarray(qps[0]["lba"]).size)
    chunks = [np.array([n, m, len(qps), int(gram)], dtype=np.int32).tobytes()]
    for qp in qps:
        J = np.linalg.inv(np.linalg.cholesky(np.asarray(qp["H"], dtype=float))).T
        A = np.asarray(qp["A"], dtype=float)
        M = A @ J  # A L⁻ᵀ: G = M Mᵀ
        parts = [J, qp["g"], A, qp["lba"], qp["uba"]] + ([M @ M.T] if gram else [])
        for part in parts:
            chunks.append(np.ascontiguousarray(np.asarray(part, dtype=float)).ravel().tobytes())
    path.write_bytes(b"".join(chunks))
    return n, m


def read_harness_output(
    path: Path, count: int, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(statuses (K,), iterations (K,), solutions (K, n)) written by the harness."""
    record = np.dtype([("status", np.int32), ("iterations", np.int32), ("x", np.float64, (n,))])
    data = np.frombuffer(path.read_bytes(), dtype=record, count=count)
    return data["status"].copy(), data["iterations"].copy(), data["x"].copy()


def build_harness(out: Path, flags: tuple[str, ...] = ("-O2",)) -> Path:
    """Compile the harness with ``flags`` (e.g. sanitizers) into ``out``; returns the binary."""
    compiler = _compiler()
    cmd = [compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags,
           f"-I{SOURCE_DIR}", f"-I{HARNESS.parent}", str(HARNESS), str(SOURCE_DIR / "wqp.c"), "-o", str(out), "-lm"]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out
