"""Jitted simulators of the MR-damper models that ``fit-damper`` identifies
(the model classes around them: :mod:`.paper`, :mod:`.spencer`, :mod:`.baseline`).

Every simulator runs a measured record open loop: the damper displacement
``x`` [m], velocity ``v`` [m/s] and command voltage ``u`` [V] are given at the
samples ``k = 0..N-1`` of period ``h``; ``x`` and ``v`` are interpolated
linearly between samples, the command is held over each sample (zero-order
hold, as the plant kernel holds it). The states start at rest on the first
sample (``z = 0``, ``y = x[0]``) with the current / field filter in steady state
(``i = k_mr u[0]``, ``u_f = u[0]``), and are integrated by fixed-step RK4: each
sample is split into ``n_k`` equal sub-steps, ``n_k`` chosen per sample from
the local stiffness of the hysteresis ODE (``n_k * h * rate <= RATE_STEP``), so
the step is fixed within a sample and never too coarse for a stiff yield.

Models
------
``paper``: eqs. (2)-(5) of the paper, evaluated by
:func:`seat_env.plant.kernel.damper_force` (the plant's own jitted form; it is
not written again here). Eq. (5) is integrated exactly for the held command.

``spencer``: the phenomenological model of Spencer, Dyke, Sain & Carlson
(1997), "Phenomenological model for magnetorheological dampers", J. Eng.
Mech. 123(3), with these generalisations (each reduces to the original when
its extra parameter is zero or equal to its twin)::

    c0(uf) = c0a + c0b uf              c1(uf) = c1a + c1b uf + c1c uf^2
    alpha(uf) = aa + ab uf + ac uf^2   (1997: c1c = ac = 0)
    y'  = (alpha z + c0 v + k0 (x - y)) / (c0 + c1)
    z'  = lam [w - (1-r)/2 |w| z |z|^(n-1) - (1+r)/2 w |z|^n],  w = x'_c - y'
    uf' = eta_up (u - uf) if u > uf else eta_down (u - uf)      (1997: one eta)
    F   = c1 y' + k1 x + f0 + m a + e v|v|                        (1997: m = e = 0)

``z`` is normalised to saturate at 1 (1997's ``A = lam z_s``, ``beta + gamma =
lam / z_s^(n-1)`` with ``z_s`` its saturation; ``r = (beta - gamma) / (beta +
gamma)``, 1997: ``beta = gamma`` i.e. ``r = 0``). ``x'_c`` is the central
difference of the measured displacement (the hysteresis is rate independent,
so it is driven by the displacement path itself; the viscous terms see the
measured ``v``). ``a = dv/dt`` (central differences). The command reaches the
field filter ``delay`` samples late and ``x``, ``v`` are read ``skew`` samples
ahead of the force (a sensor time skew), both by linear interpolation.
"""

from __future__ import annotations

import math

from numba import njit, prange

from ..plant import kernel as K

#: Largest ``h * rate`` of one RK4 sub-step (RK4's real stability limit is 2.78).
RATE_STEP = 1.0
#: Most sub-steps of one sample.
MAX_SUB = 400

# ----------------------------------------------------------------------------- helpers


@njit(cache=True, inline="always")
def _at(sig, pos):
    """``sig`` at fractional sample index ``pos`` (linear, clamped to the ends)."""
    n = sig.shape[0]
    if pos <= 0.0:
        return sig[0]
    if pos >= n - 1:
        return sig[n - 1]
    k = int(pos)
    f = pos - k
    return sig[k] + f * (sig[k + 1] - sig[k])


@njit(cache=True)
def lag_current(u, h, t_up, t_down, k_mr, out):
    """Eq. (5), ``t i' + i = k_mr u`` with ``u`` held over each sample, integrated
    exactly; ``t = t_up`` while the current rises, ``t_down`` while it falls
    (eq. 5 itself: ``t_up == t_down == t_mr``). ``out[k]`` is ``i`` at sample k."""
    n = u.shape[0]
    i = k_mr * u[0]
    e_up = math.exp(-h / t_up)
    e_dn = math.exp(-h / t_down)
    for k in range(n):
        out[k] = i
        target = k_mr * u[k]
        e = e_up if target > i else e_dn
        i = target + (i - target) * e


# ----------------------------------------------------------------------------- paper, eqs. (2)-(5)


@njit(cache=True)
def paper_states(x, v, u, P, h, z_out, i_out):
    """Integrate eqs. (3) and (5) through a record; ``z_out``, ``i_out`` receive
    ``z`` and ``i`` at the samples. ``P`` is a kernel parameter vector (only the
    damper entries are read). Eq. (3) comes from ``kernel.damper_force``."""
    n = x.shape[0]
    z = 0.0
    kmr = P[K.PARAM.k_mr]
    i = kmr * u[0]
    lam = abs(P[K.PARAM.beta]) + abs(P[K.PARAM.gamma])    # bounds |d z'/d z| / |v|
    for k in range(n):
        z_out[k] = z
        i_out[k] = i
        if k == n - 1:
            break
        vmax = max(abs(v[k]), abs(v[k + 1]))
        ns = min(int(lam * vmax * h / RATE_STEP) + 1, MAX_SUB)
        hs = h / ns
        dv = (v[k + 1] - v[k]) / ns
        target = kmr * u[k]
        ei = math.exp(-hs * P[K.PARAM.inv_t_mr])
        for j in range(ns):
            va = v[k] + dv * j
            vm = va + 0.5 * dv
            vb = va + dv
            # i is held over the sub-step (its exact update follows); x does not enter z'
            _, k1 = K.damper_force(0.0, va, z, i, P)
            _, k2 = K.damper_force(0.0, vm, z + 0.5 * hs * k1, i, P)
            _, k3 = K.damper_force(0.0, vm, z + 0.5 * hs * k2, i, P)
            _, k4 = K.damper_force(0.0, vb, z + hs * k3, i, P)
            z += hs / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
            i = target + (i - target) * ei


@njit(cache=True)
def paper_force(x, v, z, i, P, out):
    """Eq. (2) with (4) at every sample, from the states of :func:`paper_states`."""
    for k in range(x.shape[0]):
        f, _ = K.damper_force(x[k], v[k], z[k], i[k], P)
        out[k] = f


# ----------------------------------------------------------------------------- Spencer et al. 1997

#: Nonlinear parameters of the Spencer model, in the order of the vector ``q``.
SPENCER_NL = ("c0a", "c0b", "k0", "c1a", "c1b", "c1c", "aa", "ab", "ac", "lam", "r", "n",
              "eta_up", "eta_down", "delay", "skew")
#: Its linear output terms: ``F += k1 x + f0 + m a + e v|v|``.
SPENCER_LIN = ("k1", "f0", "m", "e")
SPENCER_UNITS = dict(c0a="N s/m", c0b="N s/(m V)", k0="N/m", c1a="N s/m", c1b="N s/(m V)",
                     c1c="N s/(m V^2)", aa="N", ab="N/V", ac="N/V^2", lam="1/m", r="-", n="-",
                     eta_up="1/s", eta_down="1/s", delay="samples", skew="samples",
                     k1="N/m", f0="N", m="kg", e="N s^2/m^2")
(Q_C0A, Q_C0B, Q_K0, Q_C1A, Q_C1B, Q_C1C, Q_AA, Q_AB, Q_AC, Q_LAM, Q_R, Q_N,
 Q_ETA_UP, Q_ETA_DN, Q_DELAY, Q_SKEW) = range(16)
NQ = 16
#: Columns of the simulator's output: the nonlinear force and the linear regressors.
NOUT = 5


@njit(cache=True, inline="always")
def _sp_rhs(x, v, vc, y, z, uf, ucmd, q):
    c0 = q[Q_C0A] + q[Q_C0B] * uf
    c1 = q[Q_C1A] + (q[Q_C1B] + q[Q_C1C] * uf) * uf
    al = q[Q_AA] + (q[Q_AB] + q[Q_AC] * uf) * uf
    yd = (al * z + c0 * v + q[Q_K0] * (x - y)) / (c0 + c1)
    w = vc - yd
    az = abs(z)
    nn = q[Q_N]
    if nn == 1.0:
        azn = az
        zazn1 = z
    elif nn == 2.0:
        azn = az * az
        zazn1 = z * az
    elif az > 0.0:
        azn = az ** nn
        zazn1 = z * azn / az
    else:
        azn = 0.0
        zazn1 = 0.0
    r = q[Q_R]
    zd = q[Q_LAM] * (w - 0.5 * (1.0 - r) * abs(w) * zazn1 - 0.5 * (1.0 + r) * w * azn)
    eta = q[Q_ETA_UP] if ucmd > uf else q[Q_ETA_DN]
    return yd, zd, eta * (ucmd - uf), c1 * yd


@njit(cache=True)
def spencer_sim(x, v, vc, a, u, q, h, out):
    """Run the Spencer model through a record. ``vc``: central difference of ``x``;
    ``a``: ``dv/dt``. ``out`` (N x NOUT) receives per sample the nonlinear force
    ``c1 y'`` and the regressors ``x, 1, a, v|v|`` of the linear terms (all read
    ``skew`` samples ahead). Returns False if the states blew up."""
    n = x.shape[0]
    sk = q[Q_SKEW]
    dl = q[Q_DELAY]
    y = _at(x, sk)
    z = 0.0
    uf = _at(u, -dl)
    lam = q[Q_LAM]
    gain = max(q[Q_N], 1.0) * max(1.0, abs(q[Q_R]))
    eta = max(q[Q_ETA_UP], q[Q_ETA_DN])
    for k in range(n):
        xs = _at(x, k + sk)
        vs = _at(v, k + sk)
        vcs = _at(vc, k + sk)
        uk = _at(u, k - dl)
        yd, _, _, f = _sp_rhs(xs, vs, vcs, y, z, uf, uk, q)
        out[k, 0] = f
        out[k, 1] = xs
        out[k, 2] = 1.0
        out[k, 3] = _at(a, k + sk)
        out[k, 4] = vs * abs(vs)
        if not (abs(z) < 1e6 and abs(y) < 1e6):
            return False
        if k == n - 1:
            break
        x1 = _at(x, k + 1 + sk)
        v1 = _at(v, k + 1 + sk)
        vc1 = _at(vc, k + 1 + sk)
        c0 = q[Q_C0A] + q[Q_C0B] * uf
        c1 = q[Q_C1A] + (q[Q_C1B] + q[Q_C1C] * uf) * uf
        al = q[Q_AA] + (q[Q_AB] + q[Q_AC] * uf) * uf
        wmax = max(abs(vcs), abs(vc1), abs(vcs - yd))
        rate = lam * gain * wmax + lam * abs(al) / (c0 + c1) + eta
        ns = min(int(rate * h / RATE_STEP) + 1, MAX_SUB)
        hs = h / ns
        dx = (x1 - xs) / ns
        dv = (v1 - vs) / ns
        dc = (vc1 - vcs) / ns
        for j in range(ns):
            xa = xs + dx * j
            va = vs + dv * j
            ca = vcs + dc * j
            xm = xa + 0.5 * dx
            vm = va + 0.5 * dv
            cm = ca + 0.5 * dc
            a1, b1, c1_, _ = _sp_rhs(xa, va, ca, y, z, uf, uk, q)
            a2, b2, c2, _ = _sp_rhs(xm, vm, cm, y + 0.5 * hs * a1, z + 0.5 * hs * b1, uf + 0.5 * hs * c1_, uk, q)
            a3, b3, c3, _ = _sp_rhs(xm, vm, cm, y + 0.5 * hs * a2, z + 0.5 * hs * b2, uf + 0.5 * hs * c2, uk, q)
            a4, b4, c4, _ = _sp_rhs(xa + dx, va + dv, ca + dc, y + hs * a3, z + hs * b3, uf + hs * c3, uk, q)
            y += hs / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
            z += hs / 6.0 * (b1 + 2.0 * (b2 + b3) + b4)
            uf += hs / 6.0 * (c1_ + 2.0 * (c2 + c3) + c4)
    return True


@njit(cache=True, parallel=True)
def spencer_batch(x, v, vc, a, u, Q, h, out, ok):
    """:func:`spencer_sim` for every row of ``Q`` (B x NQ) in parallel threads;
    ``out`` is B x N x NOUT, ``ok[b]`` tells whether run ``b`` stayed finite."""
    for b in prange(Q.shape[0]):
        ok[b] = spencer_sim(x, v, vc, a, u, Q[b], h, out[b])


def spencer_1997_start() -> dict[str, float]:
    """Spencer et al. (1997), Table 1 (their prototype, the damper of the Dyke
    tests), in SI with ``z`` normalised: the first start of the identification."""
    A, beta, gamma, n = 301.0, 363.0e4, 363.0e4, 2.0         # cm^-2 -> m^-2
    z_s = (A / (beta + gamma)) ** (1.0 / n)                  # saturation of z, m
    return dict(c0a=2100.0, c0b=350.0, k0=4690.0, c1a=28300.0, c1b=295.0, c1c=0.0,
                aa=14000.0 * z_s, ab=69500.0 * z_s, ac=0.0, lam=A / z_s, r=0.0, n=n,
                eta_up=190.0, eta_down=190.0, delay=0.0, skew=0.0)
