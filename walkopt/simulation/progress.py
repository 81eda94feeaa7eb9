"""One progress bar for long work: bisections, maps and sweeps, the playback's IK and video, the
benchmark. A line on stderr with an ETA (tqdm), silent when stderr is not a terminal."""

from __future__ import annotations

import sys

from tqdm import tqdm


def progress_bar(
    total: int, desc: str, *, initial: int = 0, unit: str = "run", show: bool | None = None
) -> tqdm:
    """A bar of ``total`` items; ``show=None``: only when stderr is a terminal (tqdm's
    ``disable=None``), ``False``: never, ``True``: always."""
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, file=sys.stderr,
                disable=None if show is None else not show, dynamic_ncols=True)  # fmt: skip
