"""The kernel against closed forms and the spec."""

import json

import numpy as np
import pytest

from seat_env.excitation import white_noise
from seat_env.params import PlantParams
from seat_env.plant import kernel as K
from seat_env.simulate import Controller, Setup, replay_arrays, rollout_criteria, substeps

from conftest import sine_response

FREQS = [0.5, 0.8, 1.0, 1.6, 2.5, 4.0, 6.3, 10.0]
FS = 1000.0


def linear_params(**kw) -> PlantParams:
    """Bouc-Wen and friction off (alpha = 0), stops out of reach, constant current."""
    base = dict(f_coulomb=0.0, c_friction=0.0, b0=0.0, b1=0.0, b2=0.0, x_stop=10.0, a1=40.0, a0=900.0)
    base.update(kw)
    return PlantParams(**base)


def sine_transmissibility(params, load, f, u=0.0, periods=12):
    n = int(round(periods / f * FS))
    t = np.arange(n) / FS
    a = 0.5 * np.sin(2 * np.pi * f * t)
    rec = replay_arrays(params, load, a, np.full(n, u), FS)
    keep = t > t[-1] / 2
    return sine_response(rec[keep, K.TRAJECTORY.a_seat], t[keep], f) / sine_response(a[keep], t[keep], f)


@pytest.mark.parametrize("u", [0.0, 2.0])
def test_one_dof_transmissibility(u):
    p = linear_params()
    load = 55.0
    m = p.m_frame + load
    k = p.k_spring + p.c
    i = p.k_mr * u
    d = p.a1 * i + p.a0
    for f in FREQS:
        w = 2 * np.pi * f
        exact = (k + 1j * w * d) / (k - m * w * w + 1j * w * d)
        got = sine_transmissibility(p, load, f, u)
        assert abs(got) == pytest.approx(abs(exact), rel=0.01), f"{f} Hz"
        assert abs(got - exact) < 0.01 * abs(exact)


def test_body_mode_transmissibility():
    p = linear_params(body_mass_ratio=0.6, body_f_hz=3.0, body_zeta=0.3)
    load = 80.0
    m_b = 0.6 * load
    m_s = p.m_frame + load - m_b
    wb = 2 * np.pi * 3.0
    kb, cb = m_b * wb * wb, 2 * 0.3 * m_b * wb
    k, d = p.k_spring + p.c, p.a0
    for f in FREQS:
        s = 2j * np.pi * f
        zb = kb + cb * s                          # body coupling impedance (force per displacement)
        body = zb / (m_b * s * s + zb)            # body / seat absolute motion
        exact = (k + d * s) / (m_s * s * s + k + d * s + zb * (1 - body))
        assert abs(sine_transmissibility(p, load, f)) == pytest.approx(abs(exact), rel=0.01), f"{f} Hz"


def test_mount_compliance_transmissibility():
    p = linear_params(k_mount=4e4, c_mount=80.0)
    load = 55.0
    m = p.m_frame + load
    for f in FREQS:
        s = 2j * np.pi * f
        zd = p.a0 * s + p.c                        # damper (Kelvin-Voigt, alpha = 0)
        zm = p.k_mount + p.c_mount * s             # bushing
        zs = zd * zm / (zd + zm)
        exact = (p.k_spring + zs) / (m * s * s + p.k_spring + zs)
        assert abs(sine_transmissibility(p, load, f)) == pytest.approx(abs(exact), rel=0.01), f"{f} Hz"


def test_control_delay_shifts_the_current():
    fs, tau = 1000.0, 0.0237
    p = PlantParams(delay_s=tau)
    n = 400
    u = np.zeros(n)
    u[100:] = 2.0
    rec = replay_arrays(p, 55.0, np.zeros(n), u, fs, internal_hz=8000)
    t = np.arange(n) / fs
    t_on = 0.1 + tau
    exact = np.where(t > t_on, p.k_mr * 2.0 * (1 - np.exp(-(t - t_on) / p.t_mr)), 0.0)
    np.testing.assert_allclose(rec[:, K.TRAJECTORY.i], exact, atol=2e-3)


def test_current_lag_eq5():
    p = PlantParams()
    n = 200
    u = np.full(n, 3.0)
    rec = replay_arrays(p, 55.0, np.zeros(n), u, 1000.0)
    t = np.arange(n) / 1000.0
    np.testing.assert_allclose(rec[:, K.TRAJECTORY.i], p.k_mr * 3.0 * (1 - np.exp(-t / p.t_mr)), atol=1e-6)


def test_bouc_wen_saturates_at_its_theoretical_level():
    # constant relative velocity: z -> delta / (beta + gamma)
    p = PlantParams()
    P = K.pack(p, 55.0)
    y = (0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    z = 0.0
    for _ in range(20000):
        dz = p.delta * 0.1 - p.beta * 0.1 * abs(z) - p.gamma * z * 0.1
        z += 1e-4 * dz
    assert z == pytest.approx(p.delta / (p.beta + p.gamma), rel=1e-3)
    (dy, _, _) = K.deriv(y[:2] + (z,) + y[3:], 0.0, 0.0, P)
    assert abs(dy[2]) < 1e-6


def test_forces_follow_the_spec_table():
    p = PlantParams(f_coulomb=30.0, v_friction=0.01, c_friction=100.0, x_stop=0.01, k_stop=1e5, c_stop=200.0)
    P = K.pack(p, 50.0)
    m = p.m_frame + 50.0
    x, v, z, i = 0.012, 0.05, 0.4, 0.5
    (dy, a_seat, f_mr) = K.deriv((x, v, z, i, 0.0, 0.0, 0.0, 0.0, 0.0), 0.7, 1.0, P)
    d = p.a1 * i + p.a0
    alpha = p.b2 * i * i + p.b1 * i + p.b0
    f_mr_exact = d * v + p.c * x + alpha * z + p.f0
    f = -p.k_spring * x - (p.k_stop * (x - p.x_stop) + p.c_stop * v) \
        - (p.f_coulomb * np.tanh(v / p.v_friction) + p.c_friction * v) - f_mr_exact
    assert f_mr == pytest.approx(f_mr_exact, rel=1e-12)
    assert a_seat == pytest.approx(f / m, rel=1e-7)
    assert dy[1] == pytest.approx(f / m - 0.7, rel=1e-7)
    assert dy[2] == pytest.approx(p.delta * v - p.beta * v * abs(z) - p.gamma * z * abs(v), rel=1e-12)
    assert dy[3] == pytest.approx((p.k_mr * 1.0 - i) / p.t_mr, rel=1e-12)


def test_fast_tanh_is_tanh():
    x = np.linspace(-30, 30, 200001)
    approx = np.array([K.tanh_fast(v) for v in x[::50]])
    np.testing.assert_allclose(approx, np.tanh(x[::50]), atol=4e-8)


def test_halving_the_step_changes_tfe_by_less_than_0_2_percent(paper):
    """At the default step (1 kHz, or the plant's own minimum rate) against half of
    it, for the nominal and every effect parameter at both ends of its range."""
    from seat_env.benchmark.accuracy import envelope_plants

    plants = envelope_plants(paper)
    a = [white_noise(r, 20.0, FS, seed=9).a_base for r in (1.02, 1.91)]
    n_default = [K.substeps_for(K.pack(p, 55.0), 1 / FS, substeps(FS)) for _, p in plants]
    for n in sorted(set(n_default)):
        group = [p for (_, p), k in zip(plants, n_default) if k == n]
        args = ([p for p in group for _ in a], [55.0] * 2 * len(group), a * len(group),
                [Controller("skyhook")] * 2 * len(group))
        coarse = rollout_criteria(*args, Setup(fs=FS))
        fine = rollout_criteria(*args, Setup(fs=FS, internal_hz=2 * n * FS))
        for c, f in zip(coarse, fine):
            assert abs(c.tfe / f.tfe - 1) < 0.002
            assert abs(c.s_tx_mm / f.s_tx_mm - 1) < 0.002
    assert set(n_default) == {1, 2, 4}


def test_batch_equals_single(paper):
    a = white_noise(1.36, 20.0, FS, seed=4).a_base
    u = np.full(a.size, 1.5)
    single = replay_arrays(paper, 70.0, a, u, FS)
    P = np.stack([K.pack(paper, 70.0)] * 3)
    S = K.new_state(P, 1 / FS)
    rec = np.zeros((3, a.size, K.TRAJECTORY.size))
    K.integrate_batch(S, P, np.stack([a] * 3), np.stack([u] * 3), 1 / FS, substeps(FS), rec)
    for r in rec:
        assert np.array_equal(r, single)


def test_stops_hold_the_stroke(paper):
    (c,) = rollout_criteria(paper, [90.0], [white_noise(2.5, 60.0, FS, seed=1).a_base],
                            [Controller("constant", u=0.0)], Setup(fs=FS))
    assert c.s_tx_mm < 2 * paper.x_stop * 1e3 + 15.0


def test_bench_accuracy_covers_every_effect_parameter_at_both_ends(tmp_path, capsys):
    from seat_env.cli import main
    from seat_env.plant.effects import EFFECTS

    out = tmp_path / "acc.json"
    assert main(["bench", "accuracy", "--duration", "3", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    labels = [r["plant"] for r in res["rows"]]
    for name, eff in EFFECTS.items():
        for p in eff.params:
            assert f"{name} {p.key}={p.low:g}" in labels and f"{name} {p.key}={p.high:g}" in labels
    rates = {r["plant"]: r["default_internal_hz"] for r in res["rows"]}
    assert rates["nominal"] == 1000.0 and rates["free_play free_play_m=0.006"] == 2000.0
    assert rates["free_play free_play_hold=1"] == 4000.0
    assert set(res["worst"]) == {"1 kHz, no plant rule", "default", "default, dt halved"}
    assert "worst" in capsys.readouterr().out


@pytest.mark.parametrize("effects", [{}, {"delay_s": 0.013, "driver_tau_s": 0.004},
                                     {"free_play_m": 0.002, "body_mass_ratio": 0.5}])
def test_a_replay_of_a_closed_loop_run_is_the_run_bit_for_bit(paper, effects):
    """Control steps integrate as one continuous run: replaying the commands of a
    sky-hook run at 100 Hz (held over 10 samples, as the env does) through the
    open-loop kernel gives the same trajectory, bit for bit."""
    from dataclasses import replace

    from seat_env.simulate import replay, simulate

    params = replace(paper, **effects)
    run = simulate(params, 70.0, white_noise(1.36, 6.0, FS, seed=8), Controller("skyhook"),
                   Setup(fs=FS, control_hz=100.0))
    again = replay(params, run)
    assert np.ptp(run.u) > 0.5  # the command did move
    for col in ("a_seat", "x_rel"):
        assert np.array_equal(getattr(again, col), getattr(run, col)), col
    for col in ("i", "f_damper", "v_abs"):
        assert np.array_equal(again.extra[col], run.extra[col]), col


def test_a_law_carries_its_state_in_the_loop_states_tail(paper):
    """The laws here have no state; a loop state with room for one (its tail, zeroed
    at the start) leaves their runs unchanged bit for bit, and a law's parameter
    vector is the declared LAW layout."""
    from seat_env import simulate as sim
    from seat_env.control import LAW, law_state_size
    from seat_env.filters import highpass_pole

    assert [Controller(k).law_state_size() for k in ("constant", "skyhook", "guard")] == [0, 0, 0]
    with pytest.raises(ValueError, match="unknown control law"):
        law_state_size("lqr")
    law = Controller("guard", guard_on_skyhook=True, x_guard=0.004).law(paper)
    assert law.shape == (LAW.size,) and law[LAW.guard_on_skyhook] == 1.0 and law[LAW.x_guard] == 0.004
    a = white_noise(1.6, 5.0, FS, seed=3).a_base
    P = K.pack(paper, 60.0)
    recs = []
    for tail in (0, 5):
        E = np.full(sim.LOOP_STATE.size + tail, 7.0)  # reset_observer zeroes all of it
        rec = np.zeros((a.size, sim.RECORD.size))
        sim.rollout(K.new_state(P, 1 / FS), E, P, a, 1 / FS, 1, 10, law, sim.padded_wd_sos(FS),
                    highpass_pole(0.05, 1 / FS), rec)
        recs.append(rec)
        assert np.all(E[sim.LOOP_STATE.law_state:] == 0.0)
    assert np.array_equal(recs[0], recs[1]) and np.ptp(recs[0][:, sim.RECORD.u]) > 0.5
