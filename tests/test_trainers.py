"""PPO's trainers: the batched trainer is SB3's PPO bit for bit, the JAX trainer is it up
to rounding, each trainer learns on a small budget, and ``seat-env benchmark training``
reports them side by side."""

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from seat_env.agents.policy import PolicyAgent, read_metadata  # noqa: E402
from seat_env.agents.training import load_train_config, train  # noqa: E402
from seat_env.agents.training.sb3_trainer import make_vec_env  # noqa: E402
from seat_env.errors import InputError  # noqa: E402

from conftest import run_main  # noqa: E402

#: One load and intensity, 5 s episodes: a small problem that PPO improves on within seconds.
LEARN = ["env.load_kg=55.0", "env.rms_ms2=1.36", "env.episode_s=5.0", "eval.every_steps=1000000",
         "checkpoint_every=1000000", "n_envs=16", "hyper.n_steps=64", "hyper.batch_size=256", "hyper.n_epochs=4",
         "hyper.learning_rate=1e-3"]
LEARN_STEPS = 49_152


def _model(cls, cfg, seed, n_envs=4, init_action: float | None = -1.0, **hyper):
    """A small PPO model of ``cls`` on ``cfg``'s env; ``hyper`` over the small settings
    (``policy_kwargs`` merged into the config's); ``init_action``: the action head's bias."""
    import torch

    vec = make_vec_env(cfg, n_envs, seed)
    kwargs = dict(cfg["hyper"], n_steps=64, batch_size=48, n_epochs=2, sde_sample_freq=8)
    kwargs.update(hyper)
    policy_kwargs = dict(cfg["policy_kwargs"], **kwargs.pop("policy_kwargs", {}))
    model = cls("MlpPolicy", vec, seed=seed, device="cpu", verbose=0, policy_kwargs=policy_kwargs, **kwargs)
    if init_action is not None:
        with torch.no_grad():
            model.policy.action_net.bias.fill_(init_action)
    return model


def test_batched_ppo_trains_the_same_policy_as_sb3_bit_for_bit():
    """Same seed and hyper-parameters: the same rollouts (time-limit ends included, 2.5 s
    episodes, eight sub-envs ending at once: a value call on all eight rows rounds
    otherwise than SB3's one per row), the same minibatches, the same weights after five
    updates."""
    import torch
    from stable_baselines3 import PPO

    from seat_env.agents.training.batched_ppo import BatchedPPO

    torch.set_num_threads(1)
    cfg = load_train_config("ppo", overrides=["env.episode_s=2.5"])
    weights = {}
    for cls in (PPO, BatchedPPO):
        model = _model(cls, cfg, 3, n_envs=8)
        model.learn(64 * 8 * 5)
        weights[cls] = model.policy.state_dict()
    assert weights[PPO].keys() == weights[BatchedPPO].keys()
    for key, w in weights[PPO].items():
        assert torch.equal(w, weights[BatchedPPO][key]), key
    moved = _model(PPO, cfg, 3, n_envs=8).policy.state_dict()
    assert any(not torch.equal(moved[k], w) for k, w in weights[PPO].items())  # the updates did change it


def _same_training(jax_model, torch_model, rtol=1e-4, atol=1e-5) -> None:
    """Two models trained alike: weights, Adam's moments and step count, update count, every
    ``train/*`` record and NumPy's generator (SB3's minibatch draws) agree."""
    import torch

    for (key, w), v in zip(torch_model.policy.state_dict().items(), jax_model.policy.state_dict().values()):
        assert torch.allclose(w, v, rtol=rtol, atol=atol), key
    opt_t, opt_j = (m.policy.optimizer.state_dict()["state"] for m in (torch_model, jax_model))
    assert opt_t.keys() == opt_j.keys() and float(opt_j[0]["step"]) == float(opt_t[0]["step"])
    for i in opt_t:
        for k in ("exp_avg", "exp_avg_sq"):
            assert torch.allclose(opt_t[i][k], opt_j[i][k], rtol=1e-3, atol=1e-7), (i, k)
    assert jax_model._n_updates == torch_model._n_updates
    logs = {m: {k: v for k, v in m.logger.name_to_value.items() if k.startswith("train/")}
            for m in (jax_model, torch_model)}
    assert logs[jax_model].keys() == logs[torch_model].keys()
    for tag, value in logs[torch_model].items():
        assert logs[jax_model][tag] == pytest.approx(value, rel=1e-3, abs=1e-6), tag


def _trained_pair(cfg, steps: int, n_envs: int = 4, **hyper):
    """A JaxPPO and a BatchedPPO of the same seed and settings after ``steps`` steps each,
    with the global generator's next draw after each."""
    import torch

    from seat_env.agents.training.batched_ppo import BatchedPPO
    from seat_env.agents.training.jax_ppo import JaxPPO

    torch.set_num_threads(1)
    models, draws = [], []
    for cls in (JaxPPO, BatchedPPO):
        model = _model(cls, cfg, 3, n_envs=n_envs, init_action=None, **hyper)
        model.learn(steps)
        models.append(model)
        draws.append(np.random.random())
    assert draws[0] == draws[1], "SB3's minibatch draws left NumPy's generator elsewhere"
    return models


def test_jax_ppo_trains_the_batched_policy_up_to_rounding():
    """The same rollouts and minibatches (a last one shorter than the others included), an
    entropy term: after five updates the weights and Adam's moments and step count, which
    the torch optimiser holds for ``save`` and ``--resume``, are the batched trainer's within
    float rounding, and every logged ``train/*`` record agrees."""
    pytest.importorskip("jax")
    cfg = load_train_config("ppo", overrides=["env.episode_s=2.5"])
    jax_model, torch_model = _trained_pair(cfg, 64 * 4 * 5, ent_coef=0.01)
    _same_training(jax_model, torch_model)
    assert float(jax_model.policy.optimizer.state_dict()["state"][0]["step"]) == 5 * 2 * 6
    assert jax_model._n_updates == 10 and jax_model.logger.name_to_value["train/entropy_loss"] != 0.0


@pytest.mark.slow  # make test-slow: the branches ppo.yaml does not take, beside the default suite's equality test
def test_jax_update_stops_at_the_kl_limit_as_sb3_does():
    """A minibatch whose approximate KL is over 1.5 ``target_kl`` is counted and stops
    the update without its step, and the later epochs draw no permutation: the same
    weights, steps, epochs, logs and generator as the batched trainer's, fewer steps than
    all."""
    pytest.importorskip("jax")
    cfg = load_train_config("ppo", overrides=["env.episode_s=2.5"])
    # far above float32's noise in the KL of a policy against itself (~1e-8)
    jax_model, torch_model = _trained_pair(cfg, 64 * 4 * 3, target_kl=1e-4)
    _same_training(jax_model, torch_model)
    steps = float(jax_model.policy.optimizer.state_dict()["state"][0]["step"])
    assert steps < 3 * 2 * 6 and jax_model._n_updates < 3 * 2, steps  # it did stop: 3 updates x 2 epochs x 6


@pytest.mark.slow
@pytest.mark.parametrize("case", ["gaussian-relu-vf-clip", "gsde-one-env"])
def test_jax_ppo_matches_the_batched_trainer_on_other_settings(case):
    """The branches ppo.yaml does not take: a state-independent Gaussian with ReLU layers,
    a clipped value loss, no advantage normalisation and a schedule of the learning rate
    over a rollout whose last minibatch is one sample; gSDE on one sub-env (SB3 samples from
    its single exploration matrix) with a minibatch larger than the rollout."""
    pytest.importorskip("jax")
    from torch import nn

    cfg = load_train_config("ppo", overrides=["env.episode_s=2.5"])
    if case == "gaussian-relu-vf-clip":
        pair = _trained_pair(cfg, 32 * 2 * 2, n_envs=2, n_steps=32, batch_size=21, use_sde=False, clip_range_vf=0.2,
                             normalize_advantage=False, learning_rate=lambda rest: 1e-3 * rest,
                             policy_kwargs={"activation_fn": nn.ReLU})
    else:
        pair = _trained_pair(cfg, 32 * 1 * 2, n_envs=1, n_steps=32, batch_size=100)
    _same_training(*pair)


def test_jax_trainer_refuses_a_policy_it_does_not_compute_and_a_missing_jax(monkeypatch):
    pytest.importorskip("jax")
    import sys

    from stable_baselines3 import PPO
    from torch import nn

    from seat_env.agents.training.jax_ppo import policy_layout
    from seat_env.agents.training.jax_trainer import check_jax

    cfg = load_train_config("ppo")
    vec = make_vec_env(cfg, 2, 0)
    for kwargs, needle in (({"activation_fn": nn.ELU}, "activation ELU is not computed"),
                           ({"use_expln": True}, "gSDE is computed with full_std")):
        model = PPO("MlpPolicy", vec, use_sde=True, n_steps=64, batch_size=64, device="cpu",
                    policy_kwargs={"net_arch": [8], **kwargs})
        with pytest.raises(InputError, match=needle):
            policy_layout(model.policy)
    assert policy_layout(PPO("MlpPolicy", vec, n_steps=64, batch_size=64, device="cpu").policy).sde is False
    monkeypatch.setitem(sys.modules, "jax", None)
    with pytest.raises(InputError, match=r"trainer jax needs JAX: pip install .*seat-env\[jax\]"):
        check_jax()


def _constant_line_margin(agent, duration_s=20.0, seed=32001):
    """The agent's TFE and stroke at 55 kg, 1.36 m/s^2 and its margin below the
    constant-voltage line (0..10 V) at its own stroke, on one excitation."""
    from seat_env.benchmark.controllers import run_controller_benchmark
    from seat_env.benchmark.policy_score import score

    front = run_controller_benchmark(policy=None, seeds=[seed], duration_s=duration_s, loads=[55.0],
                                     rms_values=[1.36], progress=False, limit="off", families=("constant",))
    p = score(agent, front, fronts=("classical",))["points"][0]["policy"]
    zero = next(c for c in front["points"][0]["controllers"] if c["family"] == "constant" and c["setting"]["u"] == 0.0)
    line = p["margins"]["classical"]["front_tfe"]   # the constant-voltage line: the only family in the front
    return p["tfe"], p["s_tx_mm"], line - p["tfe"], zero


@pytest.mark.parametrize("trainer", ["batched", "sb3", "jax"])
def test_each_trainer_learns_to_beat_constant_0v_at_the_same_stroke(tmp_path, trainer):
    """From the passive seat (0 V) the policy must come out below the constant-voltage
    line at its own stroke: lower TFE than the constant voltage that uses that stroke,
    with no more stroke than 0 V. The untrained policy is 0 V itself (margin 0): fails."""
    if trainer == "jax":
        pytest.importorskip("jax")
    rec = train("ppo", overrides=[f"trainer={trainer}", *LEARN], total_timesteps=LEARN_STEPS, seed=2,
                logdir=str(tmp_path / trainer), progress=False)
    agent = PolicyAgent.load(rec["final_model"])
    tfe, s_tx, margin, zero = _constant_line_margin(agent)
    assert s_tx <= zero["s_tx_mm"] + 0.1, (s_tx, zero)
    assert margin > 0.005, (tfe, s_tx, margin, zero)
    assert read_metadata(rec["final_model"])["trainer"] == trainer


def test_env_threads_sets_the_kernels_threads_and_refuses_what_numba_has_not(tmp_path):
    import numba

    from seat_env.agents.training.sb3_trainer import set_env_threads

    most = numba.config.NUMBA_NUM_THREADS
    set_env_threads(0)
    assert numba.get_num_threads() == most
    train("ppo", overrides=["n_envs=2", "hyper.n_steps=64", "hyper.batch_size=64", "hyper.n_epochs=1",
                            "eval.every_steps=1000000", "checkpoint_every=1000000", "env.episode_s=3"],
          total_timesteps=128, seed=1, logdir=str(tmp_path / "one"), progress=False)
    assert numba.get_num_threads() == 1  # the config's default
    for bad in (most + 1, -1, "two", True):
        with pytest.raises(InputError, match="env_threads"):
            set_env_threads(bad)


def test_an_untrained_policy_does_not_pass_the_learning_bar(tmp_path):
    rec = train("ppo", overrides=["trainer=batched", *LEARN, "hyper.learning_rate=0.0"], total_timesteps=2048, seed=2,
                logdir=str(tmp_path / "lr0"), progress=False)
    _, _, margin, _ = _constant_line_margin(PolicyAgent.load(rec["final_model"]))
    assert margin <= 0.005


def test_trainer_key_is_checked_before_anything_is_made(tmp_path):
    with pytest.raises(InputError, match="trainer 'fast' is unknown"):
        train("ppo", overrides=["trainer=fast"], logdir=str(tmp_path / "x"))
    with pytest.raises(InputError, match="trainer 'batched' does not train sac"):
        train("sac", overrides=["trainer=batched"], logdir=str(tmp_path / "y"))
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_benchmark_training_reports_the_trainers_side_by_side(tmp_path, monkeypatch):
    """SB3's loops and the JAX trainer (which runs the batched loops), from fresh starts,
    scored against one front (here a short one: the command's own is 120 s at the six
    points on seeds 32001-32002). The bare env's
    reference rate is measured in 0.1 s windows instead of 1 s: a 2048-step training
    runs far below it, so the fraction's bounds do not hang on its precision."""
    from seat_env.benchmark import training
    from seat_env.benchmark.controllers import run_controller_benchmark
    from seat_env.benchmark.families import CLASSICAL
    from seat_env.benchmark.training import format_training, run_training_benchmark

    bare_env_rate = training.bare_env_rate
    monkeypatch.setattr(training, "bare_env_rate", lambda n, kw: bare_env_rate(n, kw, window_s=0.1, rounds=3))

    front = run_controller_benchmark(policy=None, seeds=[32001], duration_s=6.0, loads=[55.0, 90.0],
                                     rms_values=[1.02, 1.36, 1.91], progress=False, limit="off", families=CLASSICAL)
    pytest.importorskip("jax")
    rec = run_training_benchmark(("sb3", "jax"), max_steps=2048, eval_every=1024, seed=1, front=front,
                                 stop_at_front=False,
                                 progress=False, extra=["n_envs=8", "hyper.n_steps=128", "hyper.batch_size=256",
                                                        "hyper.n_epochs=2", "eval.every_steps=1000000"])
    assert [r["trainer"] for r in rec["rows"]] == ["sb3", "jax"]
    for r in rec["rows"]:
        assert r["timesteps"] == 2048 and r["steps_per_s"] > 0 and 0 < r["fraction_of_bare_env"] < 1
        assert r["collect_wall_s"] > 0 and r["update_wall_s"] > 0 and r["scoring_s"] > 0
        assert [s["timesteps"] for s in r["scores"]] == [1024, 2048]
        assert all(len(s["margins"]) == 6 for s in r["scores"])
        assert r["time_to_front_s"] is None or r["steps_to_front"] in (1024, 2048)
    table = format_training(rec)
    assert "sb3" in table and "jax" in table and "to front" in table
    jsonschema = pytest.importorskip("jsonschema")
    from seat_env import schemas

    jsonschema.Draft202012Validator(schemas.load("benchmark-training")).validate(json.loads(json.dumps(rec)))


def test_benchmark_training_cli_refuses_what_it_does_not_take(capsys):
    bad = run_main(capsys, "benchmark", "training", "--seeds", "31001")
    assert bad.returncode == 2 and "validation seeds" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    bad = run_main(capsys, "benchmark", "training", "--trainers", "sb3,nope")
    assert bad.returncode == 2 and "unknown trainer 'nope'" in bad.stderr


def _tb_tags(run_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for e in run_dir.rglob("events.out.tfevents.*"):
        acc = EventAccumulator(str(e))
        acc.Reload()
        tags |= set(acc.Tags()["scalars"])
    return tags


def test_batched_and_jax_runs_log_the_same_tags_and_export_like_sb3_runs(tmp_path):
    """The same TensorBoard scalars as SB3's PPO, and a policy zip that loads through
    seat_env.json + tensors and exports to ONNX within 1e-5 V."""
    pytest.importorskip("onnxscript")
    pytest.importorskip("onnxruntime")
    from seat_env.agents.export import episode_inputs, export_policy, sb3_volts
    from seat_env.deploy import OnnxPolicy

    short = ["n_envs=4", "hyper.n_steps=128", "hyper.batch_size=128", "hyper.n_epochs=2", "eval.every_steps=1024",
             "eval.duration_s=3", "eval.loads=[55.0]", "eval.rms=[1.36]", "env.episode_s=3", "checkpoint_every=1024"]
    pytest.importorskip("jax")
    runs = {t: tmp_path / t for t in ("sb3", "batched", "jax")}
    for t, run in runs.items():
        train("ppo", overrides=[f"trainer={t}", *short], total_timesteps=2048, seed=6, logdir=str(run),
              progress=False)
        assert list((run / "checkpoints").glob("step-*.zip"))
    tags = {t: _tb_tags(run) for t, run in runs.items()}
    assert tags["sb3"] == tags["batched"] == tags["jax"] and "train/approx_kl" in tags["batched"], tags
    assert any(t.startswith("physical/tfe_") for t in tags["batched"])
    for t in ("batched", "jax"):
        zpath = runs[t] / "final.zip"
        info = export_policy(zpath, tmp_path / f"onnx-{t}")
        agent = PolicyAgent.load(zpath)
        x = episode_inputs(agent, 2000, seed=11)
        assert np.max(np.abs(OnnxPolicy(tmp_path / f"onnx-{t}").act_batch(x)[:, 0] - sb3_volts(agent, x)[:, 0])) < 1e-5
        assert info["check"]["max_abs_error_v"] < 1e-5


def test_scoring_during_training_does_not_change_the_training(tmp_path):
    """The benchmark's scores load a policy (a network is built from torch's generator)
    in the training process; the run must go on as if unscored. The front is the classical
    one the benchmark scores against (FrontClock scores the classical margins only)."""
    from seat_env.benchmark.controllers import run_controller_benchmark
    from seat_env.benchmark.families import CLASSICAL
    from seat_env.benchmark.training import FrontClock

    front = run_controller_benchmark(policy=None, seeds=[32001], duration_s=4.0, loads=[55.0], rms_values=[1.36],
                                     progress=False, limit="off", families=CLASSICAL)
    over = ["trainer=batched", "n_envs=4", "hyper.n_steps=128", "hyper.batch_size=128", "hyper.n_epochs=1",
            "eval.every_steps=1000000", "checkpoint_every=1000000", "env.episode_s=3"]
    finals = []
    for every in (512, 100_000):
        cfg = load_train_config("ppo", overrides=over)
        clock = FrontClock(front, cfg, 2, every, stop_at_front=False)
        rec = train("ppo", overrides=over, total_timesteps=1536, seed=2, logdir=str(tmp_path / f"e{every}"),
                    progress=False, callbacks=[clock])
        finals.append(PolicyAgent.load(rec["final_model"]).model.policy.state_dict())
        assert len(clock.scores) == (3 if every == 512 else 0)
    assert all(np.array_equal(finals[0][k].numpy(), finals[1][k].numpy()) for k in finals[0])
