"""One jitted entry point for every law: ``law_step`` picks the law by its code.

This is the stateful-law slot of the closed loop: ``u = law_step(law_params,
law_state, obs)`` once per control step, ``law_reset`` once at t = 0 (the state
from the first observation). The paper's laws (:mod:`seat_env.control`) run here
too, their parameter vector embedded from ``LP_BODY`` on, so that a batch can mix
every family.
"""

from __future__ import annotations

from numba import njit

from ..control import law_u
from . import comfort, lqg, mpc
from .layout import LAW_ADD, LAW_CLASSIC, LAW_HYBRID, LAW_LQG, LAW_MPC, LAW_SH_ADD, LP_BODY, LP_CODE


@njit(cache=True)
def law_reset(Lp, Ls, obs):
    """The law's state at the start of a run (plant at rest, first observation ``obs``)."""
    code = int(Lp[LP_CODE])
    Ls[:] = 0.0
    if code == LAW_LQG:
        lqg.lqg_reset(Lp, Ls, obs)
    elif code == LAW_MPC:
        mpc.mpc_reset(Lp, Ls, obs)


@njit(cache=True)
def law_step(Lp, Ls, obs):
    """The commanded voltage for observation ``obs``; updates ``Ls``."""
    code = int(Lp[LP_CODE])
    if code == LAW_CLASSIC:
        return law_u(Lp[LP_BODY:], obs)
    if code == LAW_ADD:
        return comfort.add_u(Lp, Ls, obs)
    if code == LAW_SH_ADD:
        return comfort.sh_add_u(Lp, Ls, obs)
    if code == LAW_HYBRID:
        return comfort.hybrid_u(Lp, Ls, obs)
    if code == LAW_LQG:
        return lqg.lqg_u(Lp, Ls, obs)
    if code == LAW_MPC:
        return mpc.mpc_u(Lp, Ls, obs)
    return Lp[1]
