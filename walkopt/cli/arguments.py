"""Argument types of the ``walkopt`` command: each value is checked when the command line is parsed,
before any computation, so that a bad one costs nothing and is one line (exit status 2).

Numbers must be finite and in range; output paths must be writable and of the right kind (a file
where a file is written, a folder where a folder is), checked by walking up to the first existing
ancestor. Checks that need the parameters (a push time inside the walk) are made by the library
functions themselves, also before they compute.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

DIRECTIONS = {"lateral": 90.0, "diagonal": 135.0}


def _fail(value: str, allowed: str) -> argparse.ArgumentTypeError:
    return argparse.ArgumentTypeError(f"{value!r} is invalid: expected {allowed}")


def finite_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise _fail(text, "a number") from None
    if not math.isfinite(value):
        raise _fail(text, "a finite number")
    return value


def bounded_float(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """A number in [low, high]."""

    def parse(text: str) -> float:
        value = finite_float(text)
        if not low <= value <= high:
            raise _fail(text, f"a number from {low:g} to {high:g}{unit}")
        return value

    return parse


def int_in(low: int, high: int) -> Callable[[str], int]:
    """An integer in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise _fail(text, f"an integer from {low} to {high}") from None
        if not low <= value <= high:
            raise _fail(text, f"an integer from {low} to {high}")
        return value

    return parse


def direction(text: str) -> float:
    """``lateral`` (90°), ``diagonal`` (135°) or a finite angle in degrees."""
    if text in DIRECTIONS:
        return DIRECTIONS[text]
    try:
        value = float(text)
    except ValueError:
        raise _fail(text, "lateral | diagonal | an angle in degrees") from None
    if not math.isfinite(value):
        raise _fail(text, "lateral | diagonal | a finite angle in degrees")
    return value


def float_list(text: str) -> list[float]:
    """Comma-separated finite numbers, at least one."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise _fail(text, "comma-separated numbers")
    return [finite_float(t) for t in items]


def int_list(low: int, high: int) -> Callable[[str], list[int]]:
    """Comma-separated integers in [low, high], at least one."""
    one = int_in(low, high)

    def parse(text: str) -> list[int]:
        items = [t.strip() for t in text.split(",") if t.strip()]
        if not items:
            raise _fail(text, f"comma-separated integers from {low} to {high}")
        return [one(t) for t in items]

    return parse


def name_list(allowed: tuple[str, ...]) -> Callable[[str], list[str]]:
    """Comma-separated names from ``allowed``, at least one, no repeats."""

    def parse(text: str) -> list[str]:
        names = [t.strip() for t in text.split(",") if t.strip()]
        if not names or any(n not in allowed for n in names) or len(set(names)) < len(names):
            raise _fail(text, f"distinct comma-separated names of {' | '.join(allowed)}")
        return names

    return parse


def _writable_ancestor(path: Path) -> None:
    """The first existing ancestor of ``path`` is a folder we may write into."""
    parent = path.parent.absolute()
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise _fail(str(path), f"a path under a folder ({parent} is a file)")
    _probe(parent, str(path))


def _probe(folder: Path, text: str) -> None:
    """Create and delete a file in ``folder``: the only test of writability that root cannot pass
    by privilege (os.access says yes to root on a read-only file system)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        raise _fail(text, f"a writable location ({folder} is not writable)") from None


def output_file(suffix: str | None = None) -> Callable[[str], Path]:
    """A file to write (an existing file is replaced), with ``suffix`` if given."""

    def parse(text: str) -> Path:
        path = Path(text)
        if not text or path.is_dir():
            raise _fail(text, "a file path (it names a folder)")
        if suffix is not None and path.suffix != suffix:
            raise _fail(text, f"a file name ending in {suffix}")
        if path.exists() and not os.access(path, os.W_OK):
            raise _fail(text, "a writable file")
        _writable_ancestor(path)
        return path

    return parse


def output_dir(text: str) -> Path:
    """A folder to write into (created if missing)."""
    path = Path(text)
    if not text or (path.exists() and not path.is_dir()):
        raise _fail(text, "a folder path (it names a file)")
    if path.exists():
        _probe(path, text)
    else:
        _writable_ancestor(path)
    return path
