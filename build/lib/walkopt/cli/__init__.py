"""The ``walkopt`` command: :mod:`~walkopt.cli.main` (every subcommand but ``view``) and
:mod:`~walkopt.cli.view` (the whole-body playback). Errors are one line, exit status 2."""

from walkopt.cli.main import main

__all__ = ["main"]
