"""``seat-env``: the command line. Thin: parse, call the library, print.

Bad input ends with one line on stderr (``seat-env: error: ...``) and exit code 2;
nothing is written then.

=====================  ========================================================
module                 job
=====================  ========================================================
``main``               the parser of every command; :func:`main`
``runner``             the error convention (one line, exit 2; Ctrl-C 130)
``options``            argument types and the option groups commands share
``simulate``           ``seat-env simulate``: a run of the model, closed loop
``replay``             ``seat-env replay``: a measured run through the model
``benchmark``          ``seat-env benchmark paper|controllers|robustness|speed|accuracy``
``bench``              ``seat-env bench``: the deprecated spelling of the last two
``evaluate``           ``seat-env evaluate``: an agent's TFE, s_tx and reward
``calibrate``          ``seat-env calibrate``: a preset against the paper
``train``              ``seat-env train``: an RL policy
``diagnose``           ``seat-env diagnose``: the gap to measured runs
``fit_damper``         ``seat-env fit-damper``: the damper model from force data
``sweep``              ``seat-env sweep``: trials on Ray Tune
``export_policy``      ``seat-env export-policy``: ONNX for a stand
``demo``               ``seat-env demo`` (``make demo``)
=====================  ========================================================

Each command module has ``add_parser(subparsers)`` and ``run(args)``; the
library loads when a command runs, not when the parser is built.
"""

from .main import build_parser, main
from .runner import one_line, run_command

__all__ = ["build_parser", "main", "one_line", "run_command"]
