"""Compile a generated C MPC into a shared library for ctypes (cached by the configuration's hash)."""

from __future__ import annotations

import hashlib
import json
import subprocess
from collections.abc import Sequence
from pathlib import Path

from walkopt.codegen.generator import ROOT, generate
from walkopt.config import Params, cache_dir
from walkopt.exceptions import ConfigError
from walkopt.formulation.constraints import ConstraintSet

CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic"


def build(
    params: Params, extra_constraints: Sequence[ConstraintSet] = (), flags: str = CFLAGS
) -> Path:
    """Generate and compile the C MPC of ``params``; returns the shared library (cached)."""
    sources = b"".join(p.read_bytes() for p in sorted(ROOT.rglob("*.[ch]")))
    key = json.dumps([params.to_dict(), [c.name for c in extra_constraints], flags], sort_keys=True)
    digest = hashlib.sha256(key.encode() + sources).hexdigest()[:16]
    out = cache_dir("c-mpc") / digest
    lib = out / "libwalkopt_lmpc.so"
    if not lib.exists() or extra_constraints:  # user sets may differ under the same names
        generate(out, params, tuple(extra_constraints))
        r = subprocess.run(
            ["make", "-C", str(out), "lib", f"CFLAGS={flags}"], capture_output=True, text=True
        )
        if r.returncode != 0:
            raise ConfigError(
                "solver.backend", "c", f"a C build that succeeds ({r.stderr.strip()[-300:]})"
            )
    return lib
