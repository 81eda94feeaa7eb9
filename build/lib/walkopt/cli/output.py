"""What the commands print besides their results."""

import sys


def progress(msg: str) -> None:
    """One progress line on stderr (stdout keeps the results)."""
    print(msg, file=sys.stderr, flush=True)
