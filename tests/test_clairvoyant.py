"""The clairvoyant limit: the differentiable copy's gradient, the limit below every causal
controller on the same excitation, and the shipped nominal cache."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import signal

from seat_env.benchmark import adjoint, clairvoyant
from seat_env.excitation import white_noise_batch
from seat_env.simulate import Setup, padded_wd_sos, replay_arrays


def test_the_gradient_through_the_copy_equals_finite_differences(paper):
    a = white_noise_batch([1.91], 5.0, 1000.0, [5])[0]
    N, spc = a.size, 10
    n_u = (N - 1 + spc - 1) // spc
    u = np.random.default_rng(0).uniform(0.0, 10.0, n_u)
    M = adjoint.model_params(paper, 90.0)
    Y, a_seat, Z = np.zeros((N, 4)), np.zeros(N), np.zeros((N, adjoint.NSTAGE))
    sos = padded_wd_sos(1000.0)
    w_x = np.random.default_rng(1).normal(size=N) * 100.0

    def cost(v):
        adjoint.forward(v, a, spc, 1e-3, M, Y, a_seat, Z)
        aw = signal.sosfilt(sos, a_seat)
        return np.sum(aw[1000:] ** 2) + np.sum(w_x * Y[:, 0])

    cost(u)
    aw = signal.sosfilt(sos, a_seat)
    g_aw = np.zeros(N)
    g_aw[1000:] = 2.0 * aw[1000:]
    g_seat = np.ascontiguousarray(signal.sosfilt(sos, g_aw[::-1])[::-1])
    grad = np.zeros(n_u)
    adjoint.backward(u, a, spc, 1e-3, M, Y, Z, g_seat, w_x, grad)
    assert np.abs(Y[:, 0]).max() > paper.x_stop                                   # the stops are in play
    for j in (20, 120, 250, 380, 480):
        e = 1e-5
        up, um = u.copy(), u.copy()
        up[j] += e
        um[j] -= e
        fd = (cost(up) - cost(um)) / (2 * e)
        assert grad[j] == pytest.approx(fd, rel=2e-3, abs=1e-6 * np.abs(grad).max())


def test_the_copy_follows_the_kernel_away_from_the_stops(paper):
    a = white_noise_batch([0.8], 4.0, 1000.0, [9])[0]
    u = np.random.default_rng(2).uniform(0.0, 10.0, (a.size - 1 + 9) // 10)
    M = adjoint.model_params(paper, 55.0)
    Y, a_seat = np.zeros((a.size, 4)), np.zeros(a.size)
    adjoint.forward(u, a, 10, 1e-3, M, Y, a_seat, np.zeros((a.size, adjoint.NSTAGE)))
    ref = replay_arrays(paper, 55.0, a, clairvoyant._samples(u, 10, a.size), 1000.0)
    assert np.abs(Y[:, 0]).max() < paper.x_stop
    assert np.abs(ref[:, 1] - Y[:, 0]).max() < 1e-12 and np.abs(ref[:, 0] - a_seat).max() < 1e-9


def test_the_limit_covers_the_rigid_plant_only(paper):
    from seat_env.errors import InputError

    with pytest.raises(InputError, match="control_delay"):
        adjoint.model_params(paper.replace(delay_s=0.03), 90.0)


def test_the_limit_lies_below_every_causal_controller_on_a_short_case(paper):
    from seat_env.benchmark.excitations import benchmark_excitations
    from seat_env.benchmark.families import causal_sweep
    from seat_env.benchmark.front import sweep_point

    env_kwargs = {"plant": paper, "episode_s": 10.0}
    exc, hz = benchmark_excitations(env_kwargs, [1.91], [31001])
    setup = Setup(fs=1000.0, control_hz=hz)
    causal = sweep_point(paper, 90.0, exc[1.91], causal_sweep(paper, hz), setup)
    rows = clairvoyant.limit_for_excitation(paper, 90.0, exc[1.91][0], setup, fractions=(1.0, 0.8, 0.6), maxiter=60)
    lim_s = np.array([r["s_tx_mm"] for r in rows])
    lim_t = np.array([r["tfe"] for r in rows])
    assert lim_s.min() <= min(c["s_tx_mm"] for c in causal)                      # it reaches every stroke used
    for c in causal:
        below = lim_t[lim_s <= c["s_tx_mm"]].min()
        assert below < c["tfe"] - 0.005, (c["family"], c["label"], c["tfe"], c["s_tx_mm"], rows)
    # the limit is what the kernel gives for the optimised voltages: the optimiser's copy agrees closely
    assert all(abs(r["tfe"] - r["model_tfe"]) < 0.003 for r in rows)


def test_the_nominal_limit_ships_and_is_found_by_its_key(paper):
    from seat_env.benchmark.excitations import benchmark_excitations
    from seat_env.benchmark.front import FRONT_DURATION_S, FRONT_LOADS, FRONT_RMS, FRONT_SEEDS

    _, hz = benchmark_excitations({"plant": paper, "episode_s": 3.0}, [1.0], [1])
    key = clairvoyant.limit_key(paper, FRONT_LOADS, FRONT_RMS, FRONT_SEEDS, FRONT_DURATION_S,
                                Setup(fs=1000.0, control_hz=hz))
    path = clairvoyant.SHIPPED_DIR / f"{key}.json"
    assert path.is_file() and path.stat().st_size < 60_000
    rec = json.loads(path.read_text())
    assert rec["key"] == key and rec["seeds"] == list(FRONT_SEEDS) and len(rec["points"]) == 6
    for p in rec["points"]:
        assert np.array(p["tfe"]).shape == (len(clairvoyant.FRACTIONS), len(FRONT_SEEDS))
    assert clairvoyant.load_limit(key) == rec
