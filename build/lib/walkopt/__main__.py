"""``python -m walkopt ...``: the same as the ``walkopt`` command."""

import sys

from walkopt.cli import main

sys.exit(main())
