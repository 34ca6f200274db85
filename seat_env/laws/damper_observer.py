"""The damper's internal state, estimated from what the controller knows: the
current ``i`` from the voltage it applied (eq. 5, exact for a held voltage) and the
Bouc-Wen variable ``z`` (eq. 3) integrated on the measured relative velocity.

Used by the model-based laws (LQG, MPC) to estimate the damper force (eq. 2) and to
start their predictions; the estimate uses the model preset, not the plant.
Its parameters sit in the law's parameter vector at ``base`` (see :func:`pack`):
``[i decay per control step, k_mr, Euler step of eq. 3, kernel parameter vector...]``;
its state at ``sbase`` in the law's state: ``[z, i, v_rel at the last step]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..plant import kernel as K
from ..sensors import OBS

#: offsets inside the observer's parameter block and state block
OP_DECAY, OP_K_MR, OP_H_Z, OP_P = 0, 1, 2, 3
NOP = OP_P + K.PARAM.size
OS_Z, OS_I, OS_V_PREV = 0, 1, 2
NOS = 3
#: Euler sub-steps of eq. (3) per control step
Z_SUBSTEPS = 10


def pack(params, design_load_kg: float, control_dt: float) -> np.ndarray:
    """The observer's parameter block for the model preset ``params`` (the kernel's
    parameter vector at ``design_load_kg``; the observer itself does not use the mass)."""
    out = np.zeros(NOP)
    out[OP_DECAY] = math.exp(-control_dt / params.t_mr)
    out[OP_K_MR] = params.k_mr
    out[OP_H_Z] = control_dt / Z_SUBSTEPS
    out[OP_P:] = K.pack(params, design_load_kg)
    return out


@njit(cache=True, inline="always")
def kernel_params(Lp, base):
    """The kernel parameter vector inside the observer's block."""
    return Lp[base + OP_P:base + OP_P + K.PARAM.size]


@njit(cache=True, inline="always")
def observer_reset(Lp, base, Ls, sbase, obs):
    """Damper at rest: ``z = 0``, ``i = 0`` (the plant starts from zeros)."""
    Ls[sbase + OS_Z] = 0.0
    Ls[sbase + OS_I] = 0.0
    Ls[sbase + OS_V_PREV] = obs[OBS.v_rel]


@njit(cache=True, inline="always")
def observer_update(Lp, base, Ls, sbase, obs):
    """Advance ``z`` and ``i`` over the control step that just ended (its voltage is
    ``obs[u_prev]``, its relative velocity taken linear between the two samples)."""
    P = kernel_params(Lp, base)
    v0 = Ls[sbase + OS_V_PREV]
    v1 = obs[OBS.v_rel]
    z = Ls[sbase + OS_Z]
    h = Lp[base + OP_H_Z]
    for j in range(Z_SUBSTEPS):
        v = v0 + (v1 - v0) * (j + 0.5) / Z_SUBSTEPS
        _, dz = K.damper_force(0.0, v, z, 0.0, P)      # eq. (3): dz depends on v and z only
        z += h * dz
    decay = Lp[base + OP_DECAY]
    Ls[sbase + OS_I] = decay * Ls[sbase + OS_I] + (1.0 - decay) * Lp[base + OP_K_MR] * obs[OBS.u_prev]
    Ls[sbase + OS_Z] = z
    Ls[sbase + OS_V_PREV] = v1


@njit(cache=True, inline="always")
def damper_force_estimate(Lp, base, Ls, sbase, obs):
    """Eq. (2) at the measured ``x_rel``, ``v_rel`` and the estimated ``z``, ``i``."""
    f_mr, _ = K.damper_force(obs[OBS.x_rel], obs[OBS.v_rel], Ls[sbase + OS_Z], Ls[sbase + OS_I],
                             kernel_params(Lp, base))
    return f_mr
