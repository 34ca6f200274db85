"""``python -m seat_env``: the ``seat-env`` command."""

import sys

from .cli import main

sys.exit(main())
