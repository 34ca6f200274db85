"""``python -m seat_env.cli``: the ``seat-env`` command."""

import sys

from .main import main

sys.exit(main())
