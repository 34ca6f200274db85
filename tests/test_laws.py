"""The stateful laws (seat_env.laws): each follows its law on chosen observations, the
batched rollout equals the recorded path, the agents equal the batched runs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seat_env.laws import damper_observer as DO, lqg, mpc
from seat_env.laws.arpredict import ar_predict, fit_ar
from seat_env.control import law_start, law_u
from seat_env.laws.layout import LAW, LP_U_MAX
from seat_env.laws.spec import make_law
from seat_env.sensors import OBS


def obs(a_seat=0.0, a_base=0.0, x=0.0, v=0.0, v_abs=0.0, u_prev=0.0):
    o = np.zeros(OBS.size)
    o[OBS.a_seat], o[OBS.a_base], o[OBS.x_rel], o[OBS.v_rel], o[OBS.v_abs], o[OBS.u_prev] = (a_seat, a_base, x, v,
                                                                                              v_abs, u_prev)
    return o


def u_of(spec, o):
    state = np.zeros(spec.law_state_size())
    law_start(spec.law(), o, state)
    return law_u(spec.law(), o, state)


def test_add_damps_while_damping_lowers_the_seat_acceleration(paper):
    on = make_law("add", paper, u_on=2.0)
    assert u_of(on, obs(a_seat=1.0, v=0.1)) == 2.0
    assert u_of(on, obs(a_seat=1.0, v=-0.1)) == paper.u_min
    assert u_of(on, obs(a_seat=-3.0, v=-0.2)) == 2.0
    prop = make_law("add", paper, gain=0.5)
    assert u_of(prop, obs(a_seat=-4.0, v=-0.1)) == pytest.approx(2.0)
    assert u_of(prop, obs(a_seat=30.0, v=1.0)) == paper.u_max                      # eq. (7)
    assert u_of(prop, obs(a_seat=30.0, v=-1.0)) == paper.u_min


def test_mixed_sh_add_switches_at_the_crossover(paper):
    law = make_law("sh-add", paper, u_on=3.0, f_cross=2.0)                        # alpha = 4 pi rad/s
    # |a| = 1 <= alpha |v_abs| = 2.5: the sky-hook branch (on: v_abs v_rel > 0, although a v_rel < 0)
    assert u_of(law, obs(a_seat=-1.0, v=0.1, v_abs=0.2)) == 3.0
    # |a| = 10 > 2.5: the ADD branch (off: a v_rel < 0)
    assert u_of(law, obs(a_seat=-10.0, v=0.1, v_abs=0.2)) == paper.u_min
    assert u_of(law, obs(a_seat=10.0, v=0.1, v_abs=-0.2)) == 3.0
    assert u_of(law, obs(a_seat=1.0, v=0.1, v_abs=-0.2)) == paper.u_min


def test_hybrid_and_groundhook(paper):
    hyb = make_law("hybrid", paper, gain=50.0, alpha=0.5)
    # sky-hook part only: v_abs v_rel >= 0, base velocity v_b = 0.1 with -v_b v_rel < 0
    assert u_of(hyb, obs(v=0.1, v_abs=0.2)) == pytest.approx(50.0 * 0.5 * 0.2)
    # groundhook part only: v_b = 0.15, -v_b v_rel >= 0, v_abs v_rel < 0
    assert u_of(hyb, obs(v=-0.1, v_abs=0.05)) == pytest.approx(50.0 * 0.5 * 0.15)
    gnd = make_law("groundhook", paper, gain=50.0)
    assert u_of(gnd, obs(v=-0.1, v_abs=0.05)) == pytest.approx(50.0 * 0.15)
    assert u_of(gnd, obs(v=0.1, v_abs=0.2)) == paper.u_min
    sky = make_law("hybrid", paper, gain=paper.g_sky, alpha=1.0)                   # alpha 1: eq. (6)
    from seat_env.control import skyhook_u
    for v, va in ((0.1, 0.02), (-0.05, 0.01), (0.03, -0.02)):
        assert u_of(sky, obs(v=v, v_abs=va)) == pytest.approx(skyhook_u(va, v, paper.g_sky, paper.u_min, paper.u_max))


def test_the_paper_laws_run_unchanged_in_a_mixed_batch(paper):
    """A paper law's row padded to the longest law's (as in a batch with the MPC)
    gives the same voltage as its own row, and the laws keep their slots."""
    from seat_env.simulate import Controller, law_rows

    cs = [Controller("constant", u=3.0), Controller("skyhook", g_sky=300.0),
          Controller("guard", x_guard=0.006, guard_on_skyhook=True, g_sky=300.0)]
    L, n_state = law_rows(cs + [make_law("mpc", paper)], [paper] * 4)
    assert n_state == mpc.NS_MPC and L.shape[1] == mpc.NP_MPC > LAW.size
    for k, c in enumerate(cs):
        assert np.array_equal(L[k, :LAW.size], c.law(paper)) and not L[k, LAW.size:].any()
        for o in (obs(x=0.008, v=0.1, v_abs=0.05), obs(x=-0.002, v=0.3, v_abs=-0.1)):
            assert law_u(L[k], o, np.zeros(n_state)) == law_u(c.law(paper), o, np.zeros(0))


def test_clipped_optimal_follows_dykes_rule(paper):
    """At rest before the first step (z = 0, i = 0): f_hat = c x (eq. 2), f_c = -K xi with
    the Wd states B_w a_seat and the base model's Kalman estimate L a_base."""
    spec = make_law("lqg", paper, q_x=1.0)
    d = lqg.design(paper, 72.5, 1.0)
    seen = set()
    for a, ab, x in ((a, ab, x) for a in (-3.0, 3.0) for ab in (-2.0, 2.0) for x in (-0.006, 0.0, 0.004)):
        o = obs(a_seat=a, a_base=ab, x=x)
        xi = np.concatenate([[x, 0.0], d["Bw"] * a, d["L"] * ab])
        f_c = -d["K"] @ xi
        f_hat = paper.c * x + paper.f0
        want = paper.u_max if (f_c - f_hat) * f_hat > 0 else paper.u_min
        assert u_of(spec, o) == want
        seen.add(want)
    assert seen == {paper.u_min, paper.u_max}


def test_damper_observer_is_eq5_exactly(paper):
    spec = make_law("mpc", paper)
    Ls = np.zeros(spec.law_state_size())
    o = obs(u_prev=4.0)
    DO.observer_reset(spec.params, mpc.M_OBS, Ls, mpc.MS_OBS, o)
    for n in range(1, 6):
        DO.observer_update(spec.params, mpc.M_OBS, Ls, mpc.MS_OBS, o)
        want = paper.k_mr * 4.0 * (1.0 - math.exp(-n * 0.01 / paper.t_mr))
        assert Ls[mpc.MS_OBS + DO.OS_I] == pytest.approx(want, rel=1e-12)


def test_ar_prediction_iterates_the_model():
    out = np.zeros(4)
    ar_predict(np.array([0.9]), np.array([1.0]), out)
    assert np.allclose(out, 0.9 ** np.arange(1, 5))
    ar_predict(np.array([1.5, -0.7]), np.array([2.0, 1.0]), out)              # newest first
    ref, h = [], [2.0, 1.0]
    for _ in range(4):
        h.insert(0, 1.5 * h[0] - 0.7 * h[1])
        ref.append(h[0])
    assert np.allclose(out, ref)
    phi = fit_ar(16)
    assert phi.shape == (16,) and np.all(np.isfinite(phi))


def _plan_choice(spec, o):
    """The first voltage of the cheapest plan, by evaluating every plan in full (the planner's
    cost as Python, on the compiled plant step: a second path to what ``mpc_u`` inlines)."""
    Lp = spec.law()
    Ls = np.zeros(spec.law_state_size())
    law_start(Lp, o, Ls)
    u = law_u(Lp, o, Ls)
    from seat_env.plant import kernel as K

    Pt = K.p_tuple(Ls[mpc.MS_P:mpc.MS_P + K.PARAM.size])
    H = int(Lp[mpc.M_H])
    pred = Ls[mpc.MS_PRED:mpc.MS_PRED + H + 1].copy()
    y0 = (o[OBS.x_rel], o[OBS.v_rel], Ls[mpc.MS_OBS + DO.OS_Z], Ls[mpc.MS_OBS + DO.OS_I], 0.0, 0.0, 0.0, 0.0, 0.0)
    n_sub = int(Lp[mpc.M_NSUB])
    costs = {}
    for q in range(int(Lp[mpc.M_NLEV])):
        ua = Lp[mpc.M_LEV + q]
        for ub in [ua] + ([Lp[LP_U_MAX]] if ua < Lp[LP_U_MAX] else []):
            costs[(ua, ub)] = mpc.plan_cost.py_func(y0, Pt, pred, ua, ub, int(Lp[mpc.M_NFIRST]), H, n_sub,
                                                    Lp[mpc.M_TC] / n_sub, Lp[mpc.M_XB], Lp[mpc.M_WX], math.inf)
    return u, costs


def test_mpc_applies_the_first_voltage_of_its_cheapest_plan(paper):
    o = obs(a_seat=-2.0, a_base=1.5, x=0.007, v=0.15, v_abs=0.1)                  # moving out, near 8 mm
    tight = make_law("mpc", paper, x_bound=0.008)
    u, costs = _plan_choice(tight, o)
    best = min(costs, key=costs.get)
    assert u == best[0] and u > paper.u_min                                       # it damps to keep the bound
    loose = make_law("mpc", paper, x_bound=1.0)
    u_loose, costs_loose = _plan_choice(loose, o)
    assert u_loose == min(costs_loose, key=costs_loose.get)[0] == paper.u_min     # no bound in sight: comfort
    # the bound's penalty is what separates them
    assert costs[(paper.u_min, paper.u_min)] > costs_loose[(paper.u_min, paper.u_min)]


def test_mpc_estimates_the_load_it_is_not_told(paper):
    from seat_env.excitation import white_noise_batch
    from seat_env.filters import highpass_pole
    from seat_env.plant import kernel as K
    from seat_env.simulate import LOOP_STATE, TALLY, padded_wd_sos, rollout_tally

    a = white_noise_batch([1.36], 20.0, 1000.0, [7])[0]
    for load in (55.0, 90.0):
        spec = make_law("mpc", paper, x_bound=0.01)
        P = K.pack(paper, load)
        S = K.new_state(P[None], 1e-3)[0]
        E = np.zeros(LOOP_STATE.size + spec.law_state_size())
        rollout_tally(S, E, P, a, 1e-3, 1, 10, spec.law(), padded_wd_sos(1000.0).reshape(18),
                      highpass_pole(0.05, 1e-3), 2000, np.zeros(TALLY.size))
        m_hat = E[LOOP_STATE.law_state + mpc.MS_P + K.PARAM.m_seat]
        assert m_hat == pytest.approx(paper.m_frame + load, rel=0.02)


def test_tallied_rollout_equals_the_recorded_path(paper):
    """One law dispatch, two outputs: the criteria tallied in the loop equal those of the
    recorded run (paper laws and stateful laws alike, mixed in one batch)."""
    from seat_env.excitation import white_noise_batch
    from seat_env.simulate import Controller, Setup, rollout_criteria, tally_criteria

    exc = white_noise_batch([1.91, 1.91], 8.0, 1000.0, [3, 4])
    setup = Setup(fs=1000.0, control_hz=100.0)
    cs = [Controller("constant", u=0.0), Controller("skyhook", g_sky=300.0), Controller("guard", x_guard=0.006),
          make_law("add", paper, u_on=1.0), make_law("lqg", paper, q_x=1.0), make_law("mpc", paper, x_bound=0.008)]
    laws = [c for c in cs for _ in range(2)]
    ref = rollout_criteria(paper, [90.0] * len(laws), [exc[j] for _ in cs for j in range(2)], laws, setup)
    out = tally_criteria(paper, [90.0] * len(laws), exc, [0, 1] * len(cs), laws, setup)
    assert np.allclose(out["tfe"], [r.tfe for r in ref], rtol=1e-12, atol=0)
    assert np.array_equal(out["s_tx_mm"], [r.s_tx_mm for r in ref])
    assert len(set(np.round(out["tfe"], 6))) == len(laws)          # every law and seed is its own run


@pytest.mark.parametrize("spec", ["add:u_on=1", "sh-add:f_cross=2,u_on=1", "groundhook:gain=200",
                                  "hybrid:gain=300,alpha=0.5", "lqg:q_x=1", "mpc:x_bound=0.008"])
def test_each_law_is_an_agent_equal_to_its_batched_run(paper, spec):
    from seat_env.agents.registry import load_agent
    from seat_env.agents.evaluate import run_episode
    from seat_env.agents.laws import parse_law_spec
    from seat_env.benchmark.excitations import benchmark_excitations
    from seat_env.benchmark.families import Entry
    from seat_env.benchmark.front import policy_seeds, sweep_point
    from seat_env.simulate import Setup

    env_kwargs = {"plant": paper, "episode_s": 6.0}
    exc, hz = benchmark_excitations(env_kwargs, [1.36], [5])
    t, s = policy_seeds(load_agent(spec, paper), env_kwargs, exc[1.36], 90.0, [5], run_episode)
    name, settings = parse_law_spec(spec)
    ref = sweep_point(paper, 90.0, exc[1.36], [Entry(name, "", settings, make_law(name, paper, **settings))],
                      Setup(fs=1000.0, control_hz=hz))[0]
    # the env hands the agent float32 observations; the batched run keeps float64
    assert t[0] == pytest.approx(ref["tfe_seeds"][0], abs=2e-3)
    assert s[0] == pytest.approx(ref["s_tx_mm_seeds"][0], abs=0.3)


def test_law_agents_refuse_bad_settings(paper):
    from seat_env.agents.registry import load_agent
    from seat_env.errors import InputError

    for spec, words in (("mpc:bound=3", "unknown setting 'bound'"), ("add:u_on=x", "must be a number"),
                        ("lqg:q_x", "expected key=value")):
        with pytest.raises(InputError, match=words):
            load_agent(spec, paper)
