"""What every law shares: the layout of its parameter vector, the law codes and
the driver's range (eq. 7).

A law's parameter vector is :data:`LAW`: the paper's laws (constant, sky-hook,
stroke guard) use its named slots; every other law reads the code and the driver's
range from them and its own settings from the ``law_specific`` tail on
(``LP_BODY``; each law module names its slots there). A law's state vector is its
own entirely (:func:`seat_env.control.law_state_size` slots).
"""

from __future__ import annotations

from numba import njit

from ..layout import Layout

#: A law's parameter vector.
LAW = Layout(
    "law parameters",
    ("code", "which law (LAW_CODES)"),
    ("u_const", "the constant law's voltage, V"),
    ("g_sky", "sky-hook gain, V s/m (eq. 6)"),
    ("u_min", "lowest command, V (eq. 7)"),
    ("u_max", "highest command, V (eq. 7)"),
    ("x_guard", "stroke guard's threshold, m"),
    ("guard_on_skyhook", "1: the guard acts on top of sky-hook, 0: of u_min"),
    tail=("law_specific", "parameters of a law beyond these (gains, observer matrices); a batch pads its rows"),
)

#: Codes of the laws (slot ``code`` of :data:`LAW`): the paper's, then the stateful
#: laws of :mod:`seat_env.laws`.
LAW_CONSTANT, LAW_SKYHOOK, LAW_GUARD, LAW_ADD, LAW_SH_ADD, LAW_HYBRID, LAW_LQG, LAW_MPC = range(8)

#: The slots every law reads: its code and the driver's range; its own settings
#: start at ``LP_BODY`` (the ``law_specific`` tail).
LP_CODE, LP_U_MIN, LP_U_MAX = LAW.code, LAW.u_min, LAW.u_max
LP_BODY = LAW.law_specific


@njit(cache=True)
def saturate(u, u_min, u_max):
    """Eq. (7)."""
    if u < u_min:
        return u_min
    if u >= u_max:
        return u_max
    return u
