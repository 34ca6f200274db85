"""The head of every law's parameter vector: the law's code and the driver's range.

A law's own settings follow from ``LP_BODY`` on (each law module names them);
its state vector is its own entirely.
"""

from __future__ import annotations

#: law_params[LP_CODE]: which law (``seat_env.laws.dispatch``); [LP_U_MIN], [LP_U_MAX]:
#: the driver's voltage range of the model preset, V (eq. 7)
LP_CODE, LP_U_MIN, LP_U_MAX = 0, 1, 2
LP_BODY = 3

#: law codes
LAW_CLASSIC, LAW_ADD, LAW_SH_ADD, LAW_HYBRID, LAW_LQG, LAW_MPC = range(6)
