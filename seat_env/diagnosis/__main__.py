"""``python -m seat_env.diagnosis``: ``seat-env diagnose`` on its own (an entry script of the CLI)."""

import sys

from ..cli.diagnose import main

sys.exit(main())
