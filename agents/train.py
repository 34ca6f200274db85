"""Training RL damper policies with Stable-Baselines3 on the native vector env.

    seat-env train --algo ppo|sac|td3 [--config configs/train/<algo>.yaml]
                   [--total-timesteps N] [--n-envs N] [--seed S] [--logdir DIR] [--name NAME]
                   [--set key=value ...]
    seat-env train --resume RUN_DIR [--total-timesteps N]
    python -m agents.train ...        (the same)

Writes ``<logdir>/<name>/``: TensorBoard event files (SB3's scalars plus
``physical/*``: TFE, s_tx and stop contacts per load and intensity from a
periodic deterministic evaluation), ``checkpoints/*.zip``, ``final.zip`` and
``train.json`` (config, timings, final evaluation), ``run.json`` (the resolved
config, for ``--resume``) and, after Ctrl-C or SIGTERM, ``interrupted.zip``. CPU only; reproducible under
``--seed`` (one torch thread, seeded envs).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from seat_env.atomic import check_target, write_json
from seat_env.config import load_config, merge, parse_overrides
from seat_env.randomize import flatten_spec
from seat_env.errors import InputError

ALGOS = ("ppo", "sac", "td3")
ROOT_RUNS = Path("runs")
#: Top-level keys of a training config (a config file may add its own).
TOP_KEYS = ("algo", "total_timesteps", "n_envs", "seed", "torch_threads", "policy", "policy_kwargs",
            "policy_init_action", "rescale_actions", "obs_scale", "frame_stack", "env", "hyper", "eval",
            "checkpoint_every", "checkpoint_every_s", "action_noise_std")
EVAL_KEYS = ("every_steps", "loads", "rms", "duration_s", "seed")
#: The file a run folder keeps its resolved config in, for --resume.
RUN_FILE = "run.json"
#: Exit codes of an interrupted run (128 + signal number, as a shell reports them).
SIGNAL_EXIT = {"SIGINT": 130, "SIGTERM": 143}


def _valid_keys(section: str | None, algo: str, base: dict) -> set[str] | None:
    """Keys allowed in ``section`` of the config (None: free-form below this level)."""
    if section is None:
        return set(TOP_KEYS) | set(base)
    have = set(base.get(section, {}) or {}) if isinstance(base.get(section), dict) else set()
    if section == "eval":
        return set(EVAL_KEYS) | have
    if section == "env":
        import inspect

        from seat_env.env import SeatSuspensionEnv

        return set(inspect.signature(SeatSuspensionEnv.__init__).parameters) - {"self"} | have
    if section in ("hyper", "policy_kwargs"):
        import inspect

        from stable_baselines3 import PPO, SAC, TD3

        cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
        if section == "policy_kwargs":
            cls = cls.policy_aliases["MlpPolicy"]
        skip = {"self", "policy", "env", "observation_space", "action_space", "lr_schedule", "seed", "device",
                "verbose", "tensorboard_log", "policy_kwargs", "_init_setup_model"}
        return set(inspect.signature(cls.__init__).parameters) - skip | have
    return None


def check_override_keys(overrides: dict, algo: str, base: dict, prefix: str = "", section: str | None = None) -> None:
    """Refuse a ``--set`` key the config does not have, naming the nearest valid keys."""
    import difflib

    valid = _valid_keys(section, algo, base) if not prefix or section is not None else None
    for key, value in overrides.items():
        name = f"{prefix}{key}"
        if valid is not None and key not in valid:
            near = difflib.get_close_matches(str(key), sorted(valid), n=3, cutoff=0.5)
            hint = f"nearest: {', '.join(near)}" if near else f"valid: {', '.join(sorted(valid))}"
            raise InputError(f"--set {name}: unknown key {key!r}{' in ' + prefix[:-1] if prefix else ''} ({hint})")
        if isinstance(value, dict) and not prefix and key in ("env", "hyper", "eval", "policy_kwargs"):
            check_override_keys(value, algo, base, prefix=f"{name}.", section=key)


def load_train_config(algo: str, config: str | None = None, overrides: Sequence[str] | None = None) -> dict:
    if algo not in ALGOS:
        raise InputError(f"unknown algorithm {algo!r} (use {', '.join(ALGOS)})")
    cfg = load_config("train", config or algo)
    if not isinstance(cfg, dict):
        raise InputError(f"{config or algo}: a training config must be a mapping")
    over = parse_overrides(list(overrides or []))
    check_override_keys(over, algo, cfg)
    cfg = merge(cfg, over)
    env = cfg.get("env")
    if isinstance(env, dict) and isinstance(env.get("randomize"), dict):
        env["randomize"] = flatten_spec(env["randomize"])  # as drawn: one key per parameter
    if cfg.get("algo", algo) != algo:
        raise InputError(f"config is for {cfg.get('algo')!r}, not {algo!r}")
    cfg["algo"] = algo
    return cfg


def make_vec_env(cfg: dict, n_envs: int, seed: int):
    from seat_env.sb3 import make_sb3_vec_env

    return make_sb3_vec_env(n_envs, seed=seed, rescale_actions=bool(cfg.get("rescale_actions", True)),
                            obs_scale=cfg.get("obs_scale"), frame_stack=int(cfg.get("frame_stack", 1)),
                            **dict(cfg.get("env", {})))


def check_buffer_memory(algo: str, cfg: dict, n_envs: int) -> None:
    """Refuse, before allocating, an SB3 buffer past the memory budget: PPO's rollout
    buffer holds n_steps x n_envs observations and 7 more float32 per step, SAC's and
    TD3's replay buffer buffer_size transitions (two observations and 4 more)."""
    from seat_env.memory import check_memory

    obs = 6 * int(cfg.get("frame_stack", 1))
    hyper = cfg.get("hyper", {})
    try:
        if algo == "ppo":
            n_steps = int(hyper.get("n_steps", 2048))
            need, what = n_steps * n_envs * (obs + 7) * 4.0, f"{n_envs} envs x n_steps {n_steps}"
        else:
            size = int(hyper.get("buffer_size", 1_000_000))
            need, what = size * (2 * obs + 4) * 4.0, f"buffer_size {size}"
    except (TypeError, ValueError):
        return  # SB3 refuses the value itself, in one line (train's config error)
    check_memory(need, f"train: the {algo.upper()} buffer of {what}",
                 "give fewer --n-envs or a smaller hyper.n_steps / hyper.buffer_size")


def policy_metadata(cfg: dict, vec, timesteps: int, seed: int) -> dict[str, Any]:
    p = vec.venv.params
    return {"algo": cfg["algo"], "rescale_actions": bool(cfg.get("rescale_actions", True)),
            "obs_scale": cfg.get("obs_scale"), "u_min": p.u_min, "u_max": p.u_max,
            "frame_stack": int(cfg.get("frame_stack", 1)), "env": cfg.get("env", {}),
            "timesteps": int(timesteps), "seed": int(seed)}


def evaluate_policy_batch(model, cfg: dict, loads, rms_values, duration_s: float, seed: int) -> list[dict]:
    """Deterministic episodes at every load x intensity, batched in one vector env
    (:func:`seat_env.evaluation.evaluate_batch`): a monitoring figure; the
    benchmark uses the recorded single-env path (:mod:`agents.evaluate`)."""
    from seat_env.env_settings import EnvSettings
    from seat_env.evaluation import EvalEpisode, evaluate_batch
    from seat_env.sb3 import sb3_policy

    from seat_env._agents import agents_module

    excitation_seed_for = agents_module("evaluate").excitation_seed_for

    conds = [(float(m), float(r)) for m in loads for r in rms_values]
    env_kw = dict(cfg.get("env", {}))
    env_kw.update(episode_s=duration_s)
    env_kw.pop("randomize", None)  # monitoring on the nominal plant
    settings = EnvSettings.for_vector(**env_kw)
    policy = sb3_policy(model, settings.params, rescale_actions=bool(cfg.get("rescale_actions", True)),
                        obs_scale=cfg.get("obs_scale"), frame_stack=int(cfg.get("frame_stack", 1)))
    episodes = [EvalEpisode(m, rms_ms2=r, excitation_seed=excitation_seed_for(seed)) for m, r in conds]
    st = evaluate_batch(policy, episodes, settings, seeds=seed)
    return [{"load_kg": m, "rms_ms2": r, "tfe": float(st.tfe[i]), "s_tx_mm": float(st.s_tx_mm[i]),
             "stop_contact_steps": int(st.stop_contact_steps[i])} for i, (m, r) in enumerate(conds)]


def train(algo: str, config: str | None = None, overrides: Sequence[str] | None = None,
          total_timesteps: int | None = None, n_envs: int | None = None, seed: int | None = None,
          logdir: str | None = None, name: str | None = None, progress: bool = True,
          callbacks: Sequence[Any] = (), init_model: str | Path | None = None,
          resume: str | Path | None = None, warm_start: str | Path | None = None) -> dict:
    """Train and write ``run_dir``; returns the ``train.json`` record.

    ``callbacks``: further SB3 callbacks (e.g. the sweep's reporting to Ray Tune).
    ``init_model``: an SB3 zip saved by this function (``save_policy``) to continue
    from: its weights, optimiser and timestep count, up to ``total_timesteps``.
    ``warm_start``: a policy zip (e.g. ``agents/pretrained/best.zip``) whose network
    weights, read as tensors only, start the new run; its optimiser state and step
    count are not taken. The network of the config must match it.
    ``resume``: a run folder to continue in place (``seat-env train --resume``): its
    config, its latest model (``interrupted.zip`` or a checkpoint), the same
    TensorBoard run and evaluation schedule; ``algo`` and ``config`` are ignored.

    On SIGINT or SIGTERM the model is saved to ``interrupted.zip`` and the
    TensorBoard file closed; the record then has ``interrupted`` (the signal's
    name). Checkpoints come every ``checkpoint_every`` steps and every
    ``checkpoint_every_s`` seconds of wall time."""
    if resume is not None:
        run_dir = Path(resume)
        saved = read_run_file(run_dir)
        algo, cfg = saved["algo"], saved["config"]
        init_model = latest_model(run_dir)
        total = int(total_timesteps if total_timesteps is not None else saved["total_timesteps"])
        n_envs, seed, run_name = int(saved["n_envs"]), int(saved["seed"]), str(saved["name"])
    else:
        cfg = load_train_config(algo, config, overrides)
        total = int(total_timesteps if total_timesteps is not None else cfg["total_timesteps"])
        n_envs = int(n_envs if n_envs is not None else cfg.get("n_envs", 8))
        seed = int(seed if seed is not None else cfg.get("seed", 0))
        run_name = name or f"{algo}-s{seed}-{time.strftime('%Y%m%d-%H%M%S')}"
        if not run_name.strip() or run_name in (".", "..") or any(c in run_name for c in "/\\\0"):
            raise InputError(f"--name {run_name!r} must be a plain folder name (no '/', '\\' or '..')")
        run_dir = Path(logdir) if logdir else ROOT_RUNS / run_name
    if total <= 0 or n_envs <= 0:
        raise InputError("--total-timesteps and --n-envs must be positive")
    check_target(run_dir, "--logdir", folder=True)
    if resume is None and run_dir.exists() and any(run_dir.iterdir()):
        raise InputError(f"{run_dir}: log folder exists and is not empty (choose --name or --logdir, or "
                         f"--resume {run_dir})")

    import torch
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(int(cfg.get("torch_threads", 1)))
    check_buffer_memory(algo, cfg, n_envs)
    vec = make_vec_env(cfg, n_envs, seed)
    kwargs: dict[str, Any] = dict(cfg.get("hyper", {}))
    if algo == "td3":
        std = float(cfg.get("action_noise_std", 0.2))
        kwargs["action_noise"] = NormalActionNoise(np.zeros(1), std * np.ones(1))
    policy_kwargs = copy.deepcopy(cfg.get("policy_kwargs", {}))
    if algo != "ppo":
        policy_kwargs.pop("log_std_init", None)
    model_cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
    try:
        model = model_cls(cfg.get("policy", "MlpPolicy"), vec, seed=seed, device="cpu", verbose=0,
                          tensorboard_log=str(run_dir), policy_kwargs=policy_kwargs, **kwargs)
    except (TypeError, ValueError, AssertionError) as exc:  # SB3 checks some values with assert
        raise InputError(f"training config: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") \
            from None
    if init_model is not None:
        resume_state(model, init_model)
    elif warm_start is not None:
        load_policy_weights(model, warm_start, int(cfg.get("frame_stack", 1)))
    start = int(model.num_timesteps)
    if start >= total:
        raise InputError(f"{run_dir}: already trained for {start} steps; give --total-timesteps above that "
                         "to train longer")
    run_dir.mkdir(parents=True, exist_ok=True)
    if resume is None:
        write_json(run_dir / RUN_FILE, {"algo": algo, "name": run_name, "total_timesteps": total,
                                         "n_envs": n_envs, "seed": seed, "config": cfg,
                                         **({"warm_start": str(warm_start)} if warm_start else {})})
    if init_model is None and warm_start is None and algo == "ppo" and cfg.get("policy_init_action") is not None:
        # start from a chosen voltage (in [-1, 1] units), e.g. -1 = u_min: the passive seat
        with torch.no_grad():
            model.policy.action_net.bias.fill_(float(cfg["policy_init_action"]))
    ev = cfg.get("eval", {})
    meta_base = dict(cfg=cfg)

    class Progress(BaseCallback):
        def _on_training_start(self):
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="step", desc=f"{algo} {run_name}", disable=not progress,
                            file=sys.stderr, smoothing=0.05, mininterval=2.0)

        def _on_step(self):
            done = min(self.num_timesteps, total)
            if done > self.bar.n:
                self.bar.update(done - self.bar.n)
            return True

        def _on_training_end(self):
            self.bar.close()

    class PhysicalEval(BaseCallback):
        """Every ``every_steps``: TFE, s_tx and stop contacts to TensorBoard; checkpoints."""

        def __init__(self):
            super().__init__()
            self.every = int(ev.get("every_steps", 100_000))
            self.ck_every = int(cfg.get("checkpoint_every", 250_000))
            self.ck_every_s = float(cfg.get("checkpoint_every_s", 600.0))
            self.next_eval = (start // self.every + 1) * self.every
            self.next_ck = (start // self.ck_every + 1) * self.ck_every
            self.last_ck_time = time.monotonic()
            self.history: list[dict] = []

        def _on_step(self):
            if self.num_timesteps >= self.next_eval:
                self.next_eval += self.every
                self.evaluate()
            if self.num_timesteps >= self.next_ck or time.monotonic() - self.last_ck_time >= self.ck_every_s:
                self.next_ck = (self.num_timesteps // self.ck_every + 1) * self.ck_every
                self.last_ck_time = time.monotonic()
                save_policy(self.model, run_dir / "checkpoints" / f"step-{self.num_timesteps}.zip", cfg, vec,
                            self.num_timesteps, seed)
            return stop.signal is None

        def evaluate(self):
            rows = evaluate_policy_batch(self.model, cfg, ev.get("loads", [55.0, 90.0]),
                                         ev.get("rms", [1.02, 1.36, 1.91]), float(ev.get("duration_s", 30.0)),
                                         int(ev.get("seed", 90001)))
            for r in rows:
                tag = f"{r['load_kg']:g}kg_{r['rms_ms2']:g}"
                self.logger.record(f"physical/tfe_{tag}", r["tfe"])
                self.logger.record(f"physical/s_tx_mm_{tag}", r["s_tx_mm"])
                self.logger.record(f"physical/stop_contact_steps_{tag}", r["stop_contact_steps"])
            self.logger.record("physical/tfe_mean", float(np.mean([r["tfe"] for r in rows])))
            self.logger.dump(self.num_timesteps)
            self.history.append({"timesteps": int(self.num_timesteps), "rows": rows})

    stop = StopOnSignal()
    evaluator = PhysicalEval()
    t0 = time.perf_counter()
    with stop:
        model.learn(total_timesteps=max(total - start, 1),
                    callback=CallbackList([Progress(), evaluator, *callbacks]), tb_log_name="tb",
                    reset_num_timesteps=init_model is None, progress_bar=False)
        if stop.signal is not None:
            path = run_dir / "interrupted.zip"
            save_policy(model, path, cfg, vec, model.num_timesteps, seed)
            model.logger.close()
            return {"algo": algo, "name": run_name, "run_dir": str(run_dir), "interrupted": stop.signal,
                    "timesteps": int(model.num_timesteps), "total_timesteps": total, "model": str(path),
                    "evaluations": evaluator.history}
    wall = time.perf_counter() - t0
    final = run_dir / "final.zip"
    save_policy(model, final, cfg, vec, total, seed, extra={"wall_s": round(wall, 1)})
    evaluator.evaluate()
    model.logger.close()
    record = {"algo": algo, "name": run_name, "run_dir": str(run_dir), "final_model": str(final),
              "total_timesteps": total, "n_envs": n_envs, "seed": seed, "wall_s": round(wall, 1),
              "steps_per_s": round(total / wall, 1), "config": meta_base["cfg"],
              "evaluations": evaluator.history}
    write_json(run_dir / "train.json", record)
    return record


class StopOnSignal:
    """While active (a ``with`` block in the main thread), SIGINT and SIGTERM ask the
    training to stop at its next step (``signal`` holds the name); a second signal
    interrupts at once."""

    def __init__(self):
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        import signal

        if self.signal is not None:
            self.__exit__()
            raise KeyboardInterrupt
        self.signal = signal.Signals(signum).name

    def __exit__(self, *exc):
        import signal

        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}


def read_run_file(run_dir: Path) -> dict[str, Any]:
    """The resolved config a run folder was started with (``run.json``)."""
    path = Path(run_dir) / RUN_FILE
    if not Path(run_dir).is_dir():
        raise InputError(f"{run_dir}: --resume needs a run folder written by seat-env train")
    try:
        saved = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{run_dir}: no {RUN_FILE}; not a run folder of seat-env train") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(f"{path}: not valid JSON") from None
    need = ("algo", "name", "total_timesteps", "n_envs", "seed", "config")
    if not isinstance(saved, dict) or any(k not in saved for k in need) or saved["algo"] not in ALGOS:
        raise InputError(f"{path}: lacks {', '.join(need)}")
    return saved


def latest_model(run_dir: Path) -> Path:
    """The model of ``run_dir`` with the most timesteps: ``final.zip``, ``interrupted.zip``
    or a checkpoint."""
    from seat_env._agents import agents_module

    read_metadata = agents_module("policy").read_metadata
    candidates = [Path(run_dir) / "final.zip", Path(run_dir) / "interrupted.zip",
                  *sorted((Path(run_dir) / "checkpoints").glob("step-*.zip"))]
    found = []
    for path in candidates:
        if path.is_file():
            steps = read_metadata(path).get("timesteps")
            if isinstance(steps, int):
                found.append((steps, path))
    if not found:
        raise InputError(f"{run_dir}: nothing to resume from (no interrupted.zip and no checkpoints/step-*.zip)")
    return max(found)[1]


def resume_state(model, path: str | Path) -> None:
    """Continue ``model`` (built from the run's own config) from the checkpoint
    ``path``: its network and optimiser state through SB3's ``set_parameters``
    (tensors only, torch ``weights_only``) and its step count from
    ``seat_env.json``. Nothing of the zip is unpickled."""
    from seat_env._agents import agents_module

    meta = agents_module("policy").read_metadata(path)
    steps = meta.get("timesteps")
    if not isinstance(steps, int) or steps < 0:
        raise InputError(f"{path}: seat_env.json has no step count; cannot resume from it")
    try:
        model.set_parameters(str(path), exact_match=True, device="cpu")
    except Exception as exc:  # weights_only refuses anything but tensors; a wrong network does not fit
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot resume from it ({msg[:160]})") from None
    model.num_timesteps = steps


def load_policy_weights(model, path: str | Path, frame_stack: int = 1) -> None:
    """Start ``model`` (whose policy sees ``frame_stack`` observations) from the
    network of the seat-env policy zip ``path`` (tensors only); a policy of a
    shorter frame stack starts the longer one as itself (``policy.widen_frames``)."""
    from seat_env._agents import agents_module

    policy = agents_module("policy")
    meta = policy.read_metadata(path)
    policy.load_weights(model, path, mismatch="does not fit the training config's network",
                        frames=(int(meta.get("frame_stack", 1)), int(frame_stack)))


def save_policy(model, path: Path, cfg: dict, vec, timesteps: int, seed: int, extra: dict | None = None) -> None:
    from seat_env._agents import agents_module

    policy = agents_module("policy")
    model_description, write_metadata = policy.model_description, policy.write_metadata

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.zip")
    model.save(str(tmp))
    meta = policy_metadata(cfg, vec, timesteps, seed)
    meta["model"] = model_description(model, cfg.get("policy", "MlpPolicy"))
    meta.update(extra or {})
    write_metadata(tmp, meta)
    tmp.replace(path)


def _whole(minimum: int, maximum: int = 2 ** 63):
    """An argparse type: a whole number in [``minimum``, ``maximum``)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if not minimum <= value < maximum:
            raise argparse.ArgumentTypeError(f"expected a whole number from {minimum} to {maximum - 1}, got {text!r}")
        return value

    return parse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--algo", choices=ALGOS, help="algorithm (required unless --resume)")
    p.add_argument("--resume", metavar="RUN_DIR", help="continue an interrupted or checkpointed run in place")
    p.add_argument("--config", help="training YAML (default configs/train/<algo>.yaml)")
    p.add_argument("--total-timesteps", type=_whole(1))
    p.add_argument("--n-envs", type=_whole(1))
    p.add_argument("--seed", type=_whole(0, 2 ** 32))
    p.add_argument("--logdir", help="folder for TensorBoard logs and models (default runs/<name>/)")
    p.add_argument("--name", help="run name (default <algo>-s<seed>-<time>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", dest="overrides",
                   help="override a config entry, e.g. --set hyper.learning_rate=1e-4 (repeatable)")
    p.add_argument("--plant", help="plant preset or YAML to train on, e.g. a diagnose --export-plant file "
                                   "(the same as --set env.plant=...)")
    p.add_argument("--warm-start", metavar="POLICY.zip", help="start from this policy's network weights "
                                                              "(tensors only), e.g. to fine-tune on a randomised plant")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run_from_args(a: argparse.Namespace) -> int:
    overrides = list(a.overrides or [])
    if getattr(a, "plant", None):
        overrides.append(f"env.plant={a.plant}")
    a.overrides = overrides
    if a.resume:
        given = [o for o, v in (("--algo", a.algo), ("--config", a.config), ("--set", a.overrides),
                                ("--n-envs", a.n_envs), ("--seed", a.seed), ("--logdir", a.logdir),
                                ("--name", a.name), ("--warm-start", a.warm_start)) if v]
        if given:
            raise InputError(f"--resume continues the run as it was started: {', '.join(given)} cannot change it "
                             "(only --total-timesteps can)")
        rec = train(None, total_timesteps=a.total_timesteps, progress=not a.no_progress, resume=a.resume)
    elif not a.algo:
        raise InputError("--algo is required (or --resume RUN_DIR)")
    else:
        rec = train(a.algo, a.config, a.overrides, a.total_timesteps, a.n_envs, a.seed, a.logdir, a.name,
                    progress=not a.no_progress, warm_start=a.warm_start)
    if rec.get("interrupted"):
        print(f"seat-env: interrupted ({rec['interrupted']}) at step {rec['timesteps']} of {rec['total_timesteps']}; "
              f"saved {rec['model']}; continue with: seat-env train --resume {rec['run_dir']}", file=sys.stderr)
        return SIGNAL_EXIT.get(rec["interrupted"], 130)
    print(f"trained {rec['algo']} for {rec['total_timesteps']} steps in {rec['wall_s']:.0f} s "
          f"({rec['steps_per_s']:.0f} steps/s); model {rec['final_model']}; TensorBoard: "
          f"tensorboard --logdir {rec['run_dir']}")
    last = rec["evaluations"][-1]["rows"] if rec["evaluations"] else []
    for r in last:
        print(f"  {r['load_kg']:g} kg, {r['rms_ms2']:.2f} m/s^2: TFE {r['tfe']:.3f}  s_tx {r['s_tx_mm']:.1f} mm")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    from seat_env.cli import main as cli_main

    return cli_main(["train", *(argv if argv is not None else sys.argv[1:])])


if __name__ == "__main__":
    sys.exit(main())
