"""Classical agents: from observations only, and the same law in the env and the jitted rollout."""

import numpy as np
import pytest

from seat_env.agents import ConstantVoltageAgent, SkyHookAgent, StrokeGuardAgent, load_agent
from seat_env.agents.evaluate import excitation_seed_for, run_episode
from seat_env.env import SeatSuspensionEnv
from seat_env.excitation import white_noise
from seat_env.plant.effects import apply_effects
from seat_env.simulate import Setup, rollout_criteria


def test_skyhook_law_eq6_eq7(paper):
    ag = SkyHookAgent(100.0, 0.0, 3.0)
    obs = np.zeros(6, np.float32)
    obs[4], obs[3] = 0.02, 0.01          # v_abs, v_rel same sign: 100 * 0.02
    assert ag.act(obs)[0] == pytest.approx(2.0)
    obs[3] = -0.01                       # opposite sign: u_min
    assert ag.act(obs)[0] == 0.0
    obs[4], obs[3] = -0.5, -0.2          # saturates at u_max
    assert ag.act(obs)[0] == 3.0


def test_guard_law():
    ag = StrokeGuardAgent(0.01, 0.0, 3.0)
    obs = np.zeros(6, np.float32)
    obs[2], obs[3] = 0.012, 0.1
    assert ag.act(obs)[0] == 3.0
    obs[3] = -0.1
    assert ag.act(obs)[0] == 0.0


def test_agent_settings_come_from_the_model_not_the_plant(paper):
    plant = apply_effects(paper.replace(g_sky=1.0, u_max=9.0), {"control_delay": {"delay_s": 0.05}})
    env = SeatSuspensionEnv(plant=plant)
    ag = load_agent("skyhook", paper)
    assert ag.g_sky == paper.g_sky and ag.u_max == paper.u_max
    assert env.params.u_max == 9.0


@pytest.mark.parametrize("make", [lambda p: SkyHookAgent.from_params(p), lambda p: ConstantVoltageAgent(1.2, p),
                                  lambda p: StrokeGuardAgent.from_params(p, 0.009, on_skyhook=True)])
def test_env_episode_equals_jitted_rollout(paper, make):
    agent = make(paper)
    env = SeatSuspensionEnv(episode_s=20.0, record=True)
    seed = 5
    res = run_episode(env, agent, seed, {"load_kg": 70.0, "rms_ms2": 1.4, "excitation_seed": excitation_seed_for(seed)})
    a = white_noise(1.4, env.n_samples / env.sample_hz, env.sample_hz, seed=excitation_seed_for(seed)).a_base
    (c,) = rollout_criteria(paper, [70.0], [a], [agent.controller], Setup(fs=1000.0, control_hz=100.0))
    assert res["tfe"] == pytest.approx(c.tfe, rel=1e-9)
    assert res["s_tx_mm"] == pytest.approx(c.s_tx_mm, rel=1e-9)


def test_the_agents_folder_examples_run(capsys):
    """agents/ holds only examples of seat_env.agents; the classical one runs as shipped."""
    import runpy

    from conftest import ROOT

    assert not (ROOT / "agents" / "__init__.py").exists()
    runpy.run_path(str(ROOT / "agents" / "evaluate_classical.py"), run_name="example").get("main")(3.0)
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 9 and all("TFE" in ln and "s_tx" in ln for ln in lines)
