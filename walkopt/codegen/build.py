"""Compile a generated C MPC into a shared library for ctypes (cached by the configuration's hash).

A build happens in a private folder beside the cache entry (the compiler's temporary files too) and
is renamed into place when complete, so that processes building the same configuration at once
(the workers of a map) never see each other's half-written files, and a build killed with its
worker leaves no library that looks finished; the ``make`` of a build dies with the process that
started it (Linux).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from walkopt.codegen.generator import ROOT, generate
from walkopt.config import Params, cache_dir
from walkopt.exceptions import ConfigError
from walkopt.formulation.constraints import ConstraintSet

CFLAGS = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic"
PR_SET_PDEATHSIG = 1  # linux/prctl.h
STALE_BUILD_S = 600.0  # a private build folder this old was left by a killed build


def _die_with_parent() -> None:
    """In the ``make`` child: killed when the process that started it dies (Linux only)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def build(
    params: Params, extra_constraints: Sequence[ConstraintSet] = (), flags: str = CFLAGS
) -> Path:
    """Generate and compile the C MPC of ``params``; returns the shared library (cached)."""
    sources = b"".join(p.read_bytes() for p in sorted(ROOT.rglob("*.[ch]")))
    key = json.dumps([params.to_dict(), [c.name for c in extra_constraints], flags], sort_keys=True)
    digest = hashlib.sha256(key.encode() + sources).hexdigest()[:16]
    out = cache_dir("c-mpc") / digest
    lib = out / "libwalkopt_lmpc.so"
    if lib.exists() and not extra_constraints:  # user sets may differ under the same names
        return lib
    out.parent.mkdir(parents=True, exist_ok=True)
    for stale in out.parent.glob("*.building-*"):  # left by builds killed with their worker
        with contextlib.suppress(OSError):
            if time.time() - stale.stat().st_mtime > STALE_BUILD_S:
                shutil.rmtree(stale, ignore_errors=True)
    work = Path(tempfile.mkdtemp(prefix=f"{digest}.building-", dir=out.parent))
    try:
        generate(work, params, tuple(extra_constraints))
        r = subprocess.run(
            ["make", "-C", str(work), "lib", f"CFLAGS={flags}"],
            capture_output=True,
            text=True,
            env={**os.environ, "TMPDIR": str(work)},  # the compiler's temporary files
            preexec_fn=_die_with_parent,  # noqa: PLW1509 (make starts no thread)
        )
        if r.returncode != 0:
            raise ConfigError(
                "solver.backend", "c", f"a C build that succeeds ({r.stderr.strip()[-300:]})"
            )
        if extra_constraints:  # this call's sets replace whatever was built under their names
            shutil.rmtree(out, ignore_errors=True)
        try:
            os.rename(work, out)  # atomic; refused when out exists and is not empty
        except OSError:
            if not lib.exists():  # a folder left by a killed build of the former layout
                shutil.rmtree(out, ignore_errors=True)
                with contextlib.suppress(OSError):  # or another process's build just won
                    os.rename(work, out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return lib
