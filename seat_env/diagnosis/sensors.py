"""The measurement-chain stage of a diagnosis of measured runs: before the plant
search, the chain is fitted from the kinematic identity alone
(:mod:`.chain_fit`) and judged on the held-out runs, or taken from a
``--sensors`` file; the plant is then compared through it
(:func:`seat_env.diagnosis.gap.with_chain`).

Judgement (spec ``diagnosis.md``, "Measurement-chain components"): a channel's
fitted chain becomes a component of kind ``sensor`` when, on the held-out runs
(each through the chain of the fold that did not see it), the pooled identity
is broken as recorded and adding the channel's chain removes at least
:data:`~seat_env.diagnosis.chain_fit.EXCESS_SHARE` of what the identity
statistic holds beyond noise; channels are added in the order of what they
remove, while the held-out identity is still broken. The identity is the same
one the runs' sanity check reads (:mod:`seat_env.sanity`), so a run warned of
at reading leads to a fitted chain, judged here.

A fault common to all three channels is invisible to the identity (see
:mod:`.chain_fit`); nothing here claims it is absent.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence


from .. import kinematics as kin
from ..sensor_chain import CHANNELS, IDEAL, SensorChain
from . import chain_fit as cf

SOURCE_FITTED, SOURCE_FILE = "fitted", "file"


@dataclass
class SensorStage:
    """The chain the plant is compared through, per fit problem, and what was found."""

    chains: list                    # per problem of the study (folds, then the final fit)
    reported: SensorChain           # the chain of the final (or only) fit: the answer
    accepted: list                  # channels accepted, in order
    source: str
    selection: cf.Selection | None = None
    doc: dict = field(default_factory=dict)


def restrict(chain: SensorChain, channels: Sequence[str]) -> SensorChain:
    """``chain`` with every channel not in ``channels`` ideal."""
    return SensorChain(**{c: (chain.channel(c) if c in channels else IDEAL.channel(c)) for c in CHANNELS})


def _chain_run(rd) -> cf.ChainRun:
    return cf.prepare(rd.name, rd.a_seat, rd.a_base, rd.x_rel, rd.fs)


def _held_identity(held: list, chains: list, channels: Sequence[str]) -> kin.IdentityCheck:
    """Pooled identity of held-out runs, each through its fold's chain restricted to ``channels``."""
    return kin.pooled(r.check(restrict(ch, channels)) for r, ch in zip(held, chains))


def _judge(held: list, held_chains: list) -> tuple[list, list, kin.IdentityCheck]:
    """Channels accepted on the held-out runs, in order, the steps and the held-out identity
    as recorded (module docstring)."""
    faulty = sorted({c for ch in held_chains for c in ch.faulty()}, key=CHANNELS.index)
    accepted: list = []
    cur = first = _held_identity(held, held_chains, accepted)
    steps = [{"channels": [], "statistic": cur.statistic, "limit": cur.limit}]
    while cur.broken and len(accepted) < len(faulty):
        tried = [(c, _held_identity(held, held_chains, accepted + [c])) for c in faulty if c not in accepted]
        c, chk = min(tried, key=lambda p: p[1].statistic)
        keep = chk.statistic < cur.statistic - cf.EXCESS_SHARE * (cur.statistic - 1.0)
        steps.append({"channels": accepted + [c], "statistic": chk.statistic, "limit": chk.limit, "kept": keep})
        if not keep:
            break
        accepted.append(c)
        cur = chk
    return accepted, steps, first


def fit_stage(rds: list, hrds: list | None, folds: list, has_final: bool) -> SensorStage:
    """Fit the chain of every fold (and of all runs for leave-one-out) and judge it."""
    runs = {i: _chain_run(rd) for i, rd in enumerate(rds)}
    hruns = [_chain_run(rd) for rd in hrds] if hrds is not None else None
    sels = [cf.select([runs[i] for i in fi]) for fi, _ in folds]
    final = cf.select(list(runs.values())) if has_final else sels[0]
    held, held_chains = [], []
    for k, (_, hi) in enumerate(folds):
        items = hruns if hi is None else [runs[i] for i in hi]
        held += items
        held_chains += [sels[k].fit.chain] * len(items)
    accepted, steps, first = _judge(held, held_chains)
    fit_runs = list(runs.values()) if has_final else [runs[i] for i in folds[0][0]]
    reported_fit = cf.bootstrap(fit_runs, final.fit) if accepted else final.fit
    chains = [restrict(s.fit.chain, accepted) for s in sels] + ([restrict(final.fit.chain, accepted)]
                                                                 if has_final else [])
    stage = SensorStage(chains, restrict(final.fit.chain, accepted), accepted, SOURCE_FITTED, final)
    after = _held_identity(held, held_chains, accepted)
    stage.doc = _doc(final, reported_fit, accepted, steps, first, after)
    return stage


def given_stage(chain: SensorChain, path, rds: list, hrds: list | None, folds: list, has_final: bool) -> SensorStage:
    """The chain of a ``--sensors`` file, for every problem (no fit)."""
    for rd in list(rds) + list(hrds or []):
        chain.check_rate(rd.fs, str(path))
    held = [_chain_run(rd) for rd in hrds] if hrds is not None else [
        _chain_run(rds[i]) for _, hi in folds for i in hi]
    before = kin.pooled(r.check(IDEAL) for r in held)
    after = kin.pooled(r.check(chain) for r in held)
    stage = SensorStage([chain] * (len(folds) + int(has_final)), chain, [], SOURCE_FILE)
    stage.doc = {"source": SOURCE_FILE, "file": str(path), "chain": chain.to_mapping(),
                 "identity": {"holdout_as_recorded": _check_doc(before), "holdout_through_chain": _check_doc(after)}}
    return stage


def _check_doc(c: kin.IdentityCheck) -> dict:
    from .words import r

    return {"statistic": r(c.statistic, 3), "limit": r(c.limit, 3), "broken": c.broken, "gap_db": r(c.gap_db),
            "floor_db": r(c.floor_db), "bands": c.n_bands}


def _doc(final: cf.Selection, fit: cf.ChainFit, accepted: list, held_steps: list, first: kin.IdentityCheck,
         after: kin.IdentityCheck) -> dict:
    from .words import r, round_tree

    terms = [{"channel": t.channel, "term": t.kind, "key": t.key, "value": float(v),
              "order": t.order or None, "interval": list(fit.interval.get(t.label, (None, None))),
              "sd": fit.sd.get(t.label), "accepted": t.channel in accepted}
             for t, v in zip(fit.model, fit.values)]
    steps = [[{"term": lab, "identity_statistic": r(x, 3), "kept": kept} for lab, x, kept in step]
             for step in final.steps]
    return round_tree({
        "source": SOURCE_FITTED,
        "identity": {"fit_runs_as_recorded": _check_doc(final.before), "fit_runs_through_chain": _check_doc(final.after),
                     "holdout_as_recorded": _check_doc(first),
                     "holdout_through_chain": _check_doc(after)},
        "terms": terms, "fit_steps": steps,
        "holdout_steps": [{k: (r(v, 3) if isinstance(v, float) else v) for k, v in s.items()} for s in held_steps],
        "timing_alternatives": final.alternatives,
        "rule": ("chain fitted on the fit runs from the kinematic identity alone (no plant model): terms added while "
                 "the pooled identity statistic is above its noise limit, each kept when it removes at least half "
                 "of the statistic's excess over 1; a channel becomes a sensor component when it does the same on "
                 "the held-out runs; intervals: one-step bootstrap over Welch segments, 90 %"),
    })


def component_docs(stage: SensorStage) -> list[dict]:
    """The accepted channels as components of kind ``sensor`` (``holdout_gap_db`` is the
    caller's: it needs the plant)."""
    from .words import sensor_advice, sig

    if stage.source != SOURCE_FITTED or stage.selection is None:
        return []
    fit = stage.selection.fit
    out = []
    for c in stage.accepted:
        idx = [k for k, t in enumerate(fit.model) if t.channel == c]
        params = {fit.model[k].key: sig(fit.values[k], 5) for k in idx}
        for k in idx:
            if fit.model[k].kind == "lowpass":
                params["lowpass_order"] = fit.model[k].order
        sd = {fit.model[k].key: sig(fit.sd.get(fit.model[k].label), 4) for k in idx}
        iv = {fit.model[k].key: [sig(x, 5) for x in fit.interval.get(fit.model[k].label, (None, None))] for k in idx}
        alts = stage.selection.alternatives.get(c, {})
        out.append({"kind": "sensor", "name": c, "form": "chain", "params": params, "params_sd": sd,
                    "params_interval": iv, "interval_level": cf.LEVEL,
                    "advice": sensor_advice(c, stage.reported.channel(c), alts)})
    return out
