"""The measurement chain fitted from the data alone, before and apart from the
plant search (spec ``diagnosis.md``, "Measurement-chain components").

The kinematic identity ``a_seat - a_base = x_rel''`` holds for any plant, so a
chain (:mod:`seat_env.sensor_chain`) is fitted to the recorded channels with
no plant model: the chain whose correction makes the identity hold, judged as
:mod:`seat_env.kinematics` judges it. Through a chain with responses ``H_s,
H_b, H_x`` the recorded signals obey ``H_b H_x a_seat = H_s H_x a_base + H_s
H_b x_rel''``; each side is computed in the time domain and compared, band by
band, through its cross-spectrum with the recorded base (an instrumental
variable: the sensors' noise on the seat and the stroke leaves the ratio
unbiased). The fit minimises the pooled identity statistic ``X = mean_j |z_j|^2
/ s_j^2`` (``z_j`` the log ratio of band ``j`` of every fit run), with each
band's SD ``s_j`` held at the current chain's: a weighted least-squares fit of
the log ratios to 0. While screening, the chain is taken in the frequency
domain (its response times the record's spectra); kept fits are refined with
the exact, time-domain correction.

Terms (:class:`Term`): per channel a ``gain``, a ``skew`` (s), a first-order
``highpass`` (Hz), a Butterworth ``lowpass`` of order 1-4 (Hz).

Identifiability. Only ratios of the channels' responses enter the identity: a
fault common to all three channels (a DAQ-wide gain or delay, one anti-alias
filter on every channel) is invisible, and a fault on one channel equals the
inverse fault on the other two (a_seat reading 8 % low = a_base and x_rel
both reading 8.7 % high). The search takes the explanation with the fewest
terms, so a fault is named on the one channel it differs on, and never puts a
gain or a skew on all three channels (a common factor). In the band the base
excites (0.5-10 Hz), a low-pass whose corner lies far above it is a delay
(its group delay) with a small curvature of the phase: a skew and a low-pass
of each order are both fitted (:func:`timing_alternatives`), and the words
say when the data cannot tell them apart.

Selection (:func:`select`): terms are added one at a time while the fit runs'
pooled identity is broken (:attr:`seat_env.kinematics.IdentityCheck.broken`):
every allowed term is screened alone on top of the current chain, the
:data:`POOL` most promising are refitted with everything else, and the best is
kept when it removes at least :data:`EXCESS_SHARE` of the statistic's excess
over 1. A genuine plant effect keeps the identity exact and gives no term.

Uncertainty (:func:`bootstrap`): a one-step bootstrap over the Welch segments
of each run (multinomial weights, stratified by run; each draw's Gauss-Newton
step from the optimum), percentile intervals at :data:`LEVEL`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .. import kinematics as kin
from ..sensor_chain import CHANNELS, IDEAL, SensorChain

#: Parameter ranges (and log scale) of each kind of term.
GAIN_RANGE = (0.5, 2.0)
SKEW_RANGE_S = (-0.05, 0.05)
HIGHPASS_RANGE_HZ = (0.01, 5.0)
LOWPASS_RANGE_HZ = (2.0, 200.0)
LOWPASS_ORDERS = (1, 2, 3, 4)
MAX_TERMS = 4
#: Most promising screened terms refitted jointly at each step.
POOL = 3
#: Share of the identity statistic's excess over 1 a kept term must remove.
EXCESS_SHARE = 0.5
#: Cost difference (sum of squared standardised band errors) within which two timing forms of
#: a channel are alike: the skew, the simplest, is then kept.
COST_TIE = 4.0
LEVEL = 0.90
N_BOOT = 200
BOOT_SEED = 20170378


# ------------------------------------------------------------------ terms and models

@dataclass(frozen=True)
class Term:
    channel: str
    kind: str            # gain | skew | highpass | lowpass
    order: int = 0       # lowpass order

    @property
    def label(self) -> str:
        return f"{self.channel}.{self.kind}{self.order or ''}"

    @property
    def key(self) -> str:
        return {"gain": "gain", "skew": "skew_s", "highpass": "highpass_hz", "lowpass": "lowpass_hz"}[self.kind]

    def bounds(self, fs: float) -> tuple[float, float, bool]:
        """(low, high, log scale) of the term's parameter."""
        if self.kind == "gain":
            return GAIN_RANGE[0], GAIN_RANGE[1], True
        if self.kind == "skew":
            return SKEW_RANGE_S[0], SKEW_RANGE_S[1], False
        if self.kind == "highpass":
            return HIGHPASS_RANGE_HZ[0], HIGHPASS_RANGE_HZ[1], True
        return LOWPASS_RANGE_HZ[0], min(LOWPASS_RANGE_HZ[1], 0.44 * fs), True

    def neutral(self, fs: float) -> float:
        return {"gain": 1.0, "skew": 0.0, "highpass": HIGHPASS_RANGE_HZ[0],
                "lowpass": self.bounds(fs)[1]}[self.kind]


def all_terms() -> list[Term]:
    out = []
    for c in CHANNELS:
        out += [Term(c, "gain"), Term(c, "skew"), Term(c, "highpass")]
        out += [Term(c, "lowpass", n) for n in LOWPASS_ORDERS]
    return out


def allowed(model: Sequence[Term], t: Term) -> bool:
    """``t`` may join ``model``: one term per channel and kind (one low-pass), and no
    gain or skew on all three channels (a common factor the identity cannot see)."""
    if any(m.channel == t.channel and m.kind == t.kind for m in model):
        return False
    if t.kind in ("gain", "skew"):
        others = {m.channel for m in model if m.kind == t.kind}
        if len(others | {t.channel}) >= 3:
            return False
    return True


def chain_of(model: Sequence[Term], values: Sequence[float], base: SensorChain = IDEAL) -> SensorChain:
    """``base`` with the model's terms set to ``values`` (physical units)."""
    per: dict[str, dict] = {c: {} for c in CHANNELS}
    for t, v in zip(model, values):
        per[t.channel][t.key] = float(v)
        if t.kind == "lowpass":
            per[t.channel]["lowpass_order"] = t.order
    return base.replace(**{c: base.channel(c).replace(**kw) for c, kw in per.items() if kw})


class Space:
    """Unit box of a model's parameters at rate ``fs``."""

    def __init__(self, model: Sequence[Term], fs: float):
        self.model = tuple(model)
        b = [t.bounds(fs) for t in self.model]
        self.lo = np.array([x[0] for x in b])
        self.hi = np.array([x[1] for x in b])
        self.log = np.array([x[2] for x in b])

    def phys(self, u: np.ndarray) -> np.ndarray:
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        lin = self.lo + u * (self.hi - self.lo)
        lg = self.lo * (self.hi / np.where(self.log, self.lo, 1.0)) ** u
        return np.where(self.log, lg, lin)

    def unit(self, v: Sequence[float]) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            lg = np.log(np.maximum(v, 1e-300) / self.lo) / np.log(self.hi / np.where(self.log, self.lo, 1.0))
        lin = (v - self.lo) / (self.hi - self.lo)
        return np.clip(np.where(self.log, lg, lin), 0.0, 1.0)


# ------------------------------------------------------------------ data

@dataclass
class ChainRun:
    """One run's recorded channels with their spectra (picklable)."""

    name: str
    fs: float
    a_seat: np.ndarray
    a_base: np.ndarray
    x_rel: np.ndarray
    xdd: np.ndarray
    ideal: kin.Spectra
    sd: np.ndarray                 # per band SD of z, held during a fit
    cache: dict = field(default_factory=dict, repr=False)
    #: the ideal spectra's unweighted cross-spectra (the frequency-domain screening's start)
    ideal_cross: dict = field(default_factory=dict, repr=False)

    def spectra(self, chain: SensorChain) -> kin.Spectra:
        """Exact spectra through ``chain`` (a few kept)."""
        if chain.is_ideal:
            return self.ideal
        if chain not in self.cache:
            if len(self.cache) >= 16:
                self.cache.pop(next(iter(self.cache)))
            self.cache[chain] = kin.spectra(self.a_seat, self.a_base, self.x_rel, self.fs, chain, self.xdd,
                                            ideal=self.ideal)
        return self.cache[chain]

    def check(self, chain: SensorChain) -> kin.IdentityCheck:
        """The identity check through ``chain`` (exact), with the noise of its bands."""
        return kin.compare(self.spectra(chain))

    def z(self, chain: SensorChain, exact: bool = True, weights: np.ndarray | None = None) -> np.ndarray:
        """Per band ``ln K`` through ``chain`` (``weights``: per-segment multiplicities)."""
        if exact or chain.is_ideal:
            c = _cross(self.spectra(chain), weights)
            return _band_log_ratio(self.ideal, *c)
        rs, rb, rx = responses(self.ideal.f, self.fs, chain)
        if weights is None:
            if "cross" not in self.ideal_cross:
                self.ideal_cross["cross"] = _cross(self.ideal)
            cs, cb, cx = self.ideal_cross["cross"]
        else:
            cs, cb, cx = _cross(self.ideal, weights)
        return _band_log_ratio(self.ideal, rs * cs, rb * cb, rx * cx)


def _cross(sp: kin.Spectra, weights: np.ndarray | None = None) -> tuple:
    """Per-bin cross-spectra with the base of the three weighted terms, summed over segments."""
    Bc = np.conj(sp.B)
    if weights is not None:
        Bc = Bc * np.asarray(weights, dtype=float)[:, None]
    return ((Bc * sp.T_s).sum(0) * sp.w_seat, (Bc * sp.T_b).sum(0) * sp.w_base, (Bc * sp.T_x).sum(0))


def _band_log_ratio(sp: kin.Spectra, cs: np.ndarray, cb: np.ndarray, cx: np.ndarray) -> np.ndarray:
    """Per band ``ln K = ln (sum cs / (sum cb + sum cx))`` over its bins (NaN: no bin)."""
    idx, spans = sp.band_spans
    z = np.full(len(sp.bands), np.nan + 0j)
    if not spans:
        return z
    gs, gb, gx = cs[idx], cb[idx], cx[idx]
    # each sum over a contiguous 1-D slice: the same (pairwise) summation as ``cs[b].sum()``
    sums = np.array([(gs[a:e].sum(), gb[a:e].sum(), gx[a:e].sum()) for a, e in spans.values()])
    k = sums[:, 0] / (sums[:, 1] + sums[:, 2])
    # |k| by hypot: what ``abs`` of a complex scalar computes
    z[list(spans)] = np.log(np.maximum(np.hypot(k.real, k.imag), 1e-300)) + 1j * np.angle(k)
    return z


def prepare(name: str, a_seat, a_base, x_rel, fs: float) -> ChainRun:
    a_seat, a_base, x_rel = (np.ascontiguousarray(v, dtype=float) for v in (a_seat, a_base, x_rel))
    xdd = kin.second_derivative(x_rel, fs)
    ideal = kin.spectra(a_seat, a_base, x_rel, fs, IDEAL, xdd)
    run = ChainRun(name, float(fs), a_seat, a_base, x_rel, xdd, ideal, np.zeros(0))
    run.sd = kin.compare(ideal).sd
    return run


def responses(f: np.ndarray, fs: float, chain: SensorChain) -> tuple:
    """The factors the three terms of the identity take through ``chain``."""
    s, b, x = (c.response(f, fs) for c in (chain.a_seat, chain.a_base, chain.x_rel))
    return b * x, s * x, s * b


def identity(runs: Sequence[ChainRun], chain: SensorChain) -> kin.IdentityCheck:
    """Pooled identity check of the runs through ``chain`` (exact)."""
    return kin.pooled(r.check(chain) for r in runs)


def _z_residual(runs: Sequence[ChainRun], chain: SensorChain, exact: bool, weights=None) -> np.ndarray:
    parts = []
    for k, r in enumerate(runs):
        z = r.z(chain, exact, None if weights is None else weights[k])
        ok = np.isfinite(z) & np.isfinite(r.sd) & (r.sd > 0)
        zz = np.where(ok, z, 0.0) / np.where(ok, r.sd, 1.0)
        parts += [zz.real, zz.imag]
    out = np.concatenate(parts)
    return np.where(np.isfinite(out), out, 1e3)


# ------------------------------------------------------------------ fitting a model

@dataclass
class ChainFit:
    """A model of terms fitted on runs."""

    model: tuple
    values: np.ndarray             # physical, per term
    cost: float                    # sum |z_j / s_j|^2 over the runs' bands
    chain: SensorChain
    interval: dict = field(default_factory=dict)     # term label -> (low, high) at LEVEL
    sd: dict = field(default_factory=dict)           # term label -> bootstrap SD

    def value(self, t: Term) -> float:
        return float(self.values[self.model.index(t)])


def _fs(runs: Sequence[ChainRun]) -> float:
    return min(r.fs for r in runs)


def cost_of(runs: Sequence[ChainRun], chain: SensorChain, exact: bool = True) -> float:
    r = _z_residual(runs, chain, exact)
    return float(r @ r)


def fit_terms(model: Sequence[Term], runs: Sequence[ChainRun], starts: Sequence[Sequence[float]],
              free: Sequence[bool] | None = None, max_nfev: int = 60, exact: bool = True) -> ChainFit:
    """Fit the parameters of ``model`` (those marked ``free``) on ``runs`` from each start
    (physical values per term); the best optimum."""
    from scipy.optimize import least_squares

    model = tuple(model)
    if not model:
        return ChainFit((), np.zeros(0), cost_of(runs, IDEAL), IDEAL)
    space = Space(model, _fs(runs))
    free = np.ones(len(model), bool) if free is None else np.asarray(free, bool)
    best: ChainFit | None = None
    for st in starts:
        u0 = np.clip(space.unit(st), 1e-6, 1.0 - 1e-6)

        def values(uf, u0=u0):
            u = u0.copy()
            u[free] = uf
            return space.phys(u)

        def fun(uf):
            return _z_residual(runs, chain_of(model, values(uf)), exact)

        sol = least_squares(fun, u0[free], bounds=(0.0, 1.0), method="trf", diff_step=1e-4, x_scale=0.1,
                            max_nfev=max_nfev)
        v = values(sol.x)
        c = float(2.0 * sol.cost)
        if best is None or c < best.cost:
            best = ChainFit(model, v, c, chain_of(model, v))
    return best


def refine(fit: ChainFit, runs: Sequence[ChainRun], max_nfev: int = 15) -> ChainFit:
    """The exact fit, started from an approximate one."""
    return fit_terms(fit.model, runs, [list(fit.values)], max_nfev=max_nfev)


def _starts_for(t: Term, fs: float) -> list[float]:
    return {"gain": [1.0], "skew": [0.0, 0.01, -0.01], "highpass": [0.05, 0.5, 2.0],
            "lowpass": [8.0, 30.0, min(120.0, 0.4 * fs)]}[t.kind]


def _screen(runs: Sequence[ChainRun], current: ChainFit, terms: Sequence[Term]) -> list[ChainFit]:
    """Each term added to the current chain, only its parameter fitted (in the frequency domain)."""
    out = []
    fs = _fs(runs)
    for t in terms:
        starts = [list(current.values) + [v] for v in _starts_for(t, fs)]
        free = [False] * len(current.model) + [True]
        out.append(fit_terms(current.model + (t,), runs, starts, free=free, max_nfev=25, exact=False))
    return out


@dataclass
class Selection:
    """The forward selection on the fit runs: the kept chain and its steps."""

    fit: ChainFit
    steps: list                    # per step: [(label, identity statistic, kept)]
    before: kin.IdentityCheck
    after: kin.IdentityCheck
    alternatives: dict = field(default_factory=dict)   # channel -> {label: {cost_above, value}}


def select(runs: Sequence[ChainRun], terms: Sequence[Term] | None = None) -> Selection:
    """Terms added one at a time while the pooled identity is broken (module docstring)."""
    terms = all_terms() if terms is None else list(terms)
    current = fit_terms((), runs, [])
    before = identity(runs, IDEAL)
    chk, steps = before, []
    while len(current.model) < MAX_TERMS and chk.broken:
        cand = [t for t in terms if allowed(current.model, t)]
        if not cand:
            break
        screened = sorted(_screen(runs, current, cand), key=lambda f: f.cost)[:POOL]
        tried = []
        for sc in screened:
            j = refine(fit_terms(sc.model, runs, [list(sc.values)], max_nfev=40, exact=False), runs)
            tried.append((j, identity(runs, j.chain)))
        best, best_chk = min(tried, key=lambda p: (p[1].statistic, p[0].cost))
        keep = best_chk.statistic < chk.statistic - EXCESS_SHARE * (chk.statistic - 1.0)
        steps.append([(f.model[-1].label, float(c.statistic), bool(keep and f is best)) for f, c in tried])
        if not keep:
            break
        for r in runs:                       # the SDs of the corrected identity
            r.sd = r.check(best.chain).sd
        current = refine(best, runs)
        chk = identity(runs, current.chain)
    current = _prefer_skew(runs, current)
    sel = Selection(current, steps, before, identity(runs, current.chain))
    sel.alternatives = timing_alternatives(runs, current)
    return sel


def _prefer_skew(runs: Sequence[ChainRun], fit: ChainFit) -> ChainFit:
    """A kept low-pass that a skew fits as well (within :data:`COST_TIE`) becomes the skew."""
    for i, t in enumerate(fit.model):
        if t.kind != "lowpass":
            continue
        a = Term(t.channel, "skew")
        if not allowed(fit.model[:i] + fit.model[i + 1:], a):
            continue
        model = fit.model[:i] + (a,) + fit.model[i + 1:]
        starts = [list(fit.values[:i]) + [v] + list(fit.values[i + 1:]) for v in _starts_for(a, _fs(runs))]
        alt = refine(fit_terms(model, runs, starts, max_nfev=30, exact=False), runs)
        if alt.cost <= fit.cost + COST_TIE:
            fit = alt
    return fit


def timing_alternatives(runs: Sequence[ChainRun], fit: ChainFit) -> dict:
    """For each channel holding a skew or a low-pass: the other timing forms in its place
    (a skew, a low-pass of each order), refitted, with their cost above the kept one's
    (within a few units: the data cannot tell them apart)."""
    out: dict = {}
    for i, t in enumerate(fit.model):
        if t.kind not in ("skew", "lowpass"):
            continue
        res = {}
        for a in [Term(t.channel, "skew")] + [Term(t.channel, "lowpass", n) for n in LOWPASS_ORDERS]:
            if a == t:
                continue
            model = fit.model[:i] + (a,) + fit.model[i + 1:]
            starts = [list(fit.values[:i]) + [v] + list(fit.values[i + 1:]) for v in _starts_for(a, _fs(runs))]
            alt = refine(fit_terms(model, runs, starts, max_nfev=30, exact=False), runs, max_nfev=8)
            res[a.label] = {"cost_above": float(alt.cost - fit.cost), "value": float(alt.value(a))}
        out[t.channel] = res
    return out


# ------------------------------------------------------------------ uncertainty

def bootstrap(runs: Sequence[ChainRun], fit: ChainFit, level: float = LEVEL, n_boot: int = N_BOOT) -> ChainFit:
    """Percentile intervals (and SDs) of the fitted terms by a one-step bootstrap over the
    Welch segments of each run (stratified by run)."""
    if not fit.model:
        return fit
    space = Space(fit.model, _fs(runs))
    u_hat = space.unit(fit.values)
    p = len(fit.model)
    steps = []
    for j in range(p):
        h = 1e-4 if u_hat[j] < 1 - 1e-4 else -1e-4
        u = u_hat.copy()
        u[j] += h
        steps.append((h, chain_of(fit.model, space.phys(u))))
    rng = np.random.default_rng(BOOT_SEED)
    draws = []
    for _ in range(n_boot):
        w = [rng.multinomial(r.ideal.n_segments, np.full(r.ideal.n_segments, 1.0 / r.ideal.n_segments))
             for r in runs]
        r0 = _z_residual(runs, fit.chain, True, w)
        J = np.column_stack([(_z_residual(runs, ch, True, w) - r0) / h for h, ch in steps])
        try:
            du = -np.linalg.lstsq(J, r0, rcond=None)[0]
        except np.linalg.LinAlgError:
            continue
        draws.append(space.phys(u_hat + du))
    draws = np.array(draws)
    a = (1.0 - level) / 2.0
    for j, t in enumerate(fit.model):
        col = draws[:, j]
        fit.interval[t.label] = (float(np.quantile(col, a)), float(np.quantile(col, 1.0 - a)))
        fit.sd[t.label] = float(np.std(col, ddof=1))
    return fit
