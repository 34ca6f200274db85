"""The training config: ``configs/train/<algo>.yaml`` with ``--set`` overrides, checked.

A ``--set`` key the config (or the env, the SB3 class, its policy) does not
have is refused naming the nearest valid keys.
"""

from __future__ import annotations

import difflib
import inspect
from typing import Sequence

from seat_env.config import is_number, is_whole, load_config, merge, parse_overrides
from seat_env.errors import InputError
from seat_env.randomize import flatten_spec
from seat_env.sensors import OBS

from .algorithms import ALGOS, algorithm

#: Top-level keys of a training config (a config file may add its own).
TOP_KEYS = ("algo", "total_timesteps", "n_envs", "seed", "torch_threads", "env_threads", "policy",
            "policy_kwargs", "policy_init_action", "rescale_actions", "obs_scale", "frame_stack", "env", "hyper",
            "eval", "checkpoint_every", "checkpoint_every_s", "action_noise_std", "trainer")
EVAL_KEYS = ("every_steps", "loads", "rms", "duration_s", "seed")
#: Defaults of the ``eval`` section of a training config.
EVAL_DEFAULTS = {"every_steps": 100_000, "loads": [55.0, 90.0], "rms": [1.02, 1.36, 1.91], "duration_s": 30.0,
                 "seed": 90001}
#: Sections whose keys are checked (the others are free-form below the top level).
SECTIONS = ("env", "hyper", "eval", "policy_kwargs")
#: Arguments of an SB3 class that a config never sets.
_SB3_OWN = {"self", "policy", "env", "observation_space", "action_space", "lr_schedule", "seed", "device",
            "verbose", "tensorboard_log", "policy_kwargs", "_init_setup_model"}


def _sb3_keys(section: str, algo: str) -> set[str]:
    cls = algorithm(algo).model_class()
    if section == "policy_kwargs":
        cls = cls.policy_aliases["MlpPolicy"]
    return set(inspect.signature(cls.__init__).parameters) - _SB3_OWN


def _valid_keys(section: str | None, algo: str, base: dict) -> set[str] | None:
    """Keys allowed in ``section`` of the config (None: free-form below this level)."""
    if section is None:
        return set(TOP_KEYS) | set(base)
    have = set(base.get(section, {}) or {}) if isinstance(base.get(section), dict) else set()
    if section == "eval":
        return set(EVAL_KEYS) | have
    if section == "env":
        from seat_env.env import SeatSuspensionEnv

        return set(inspect.signature(SeatSuspensionEnv.__init__).parameters) - {"self"} | have
    if section in ("hyper", "policy_kwargs"):
        return _sb3_keys(section, algo) | have
    return None


def _nearest(key, valid: set[str]) -> str:
    """The valid keys nearest to an unknown ``key``, or all of them."""
    near = difflib.get_close_matches(str(key), sorted(valid), n=3, cutoff=0.5)
    return f"nearest: {', '.join(near)}" if near else f"valid: {', '.join(sorted(valid))}"


def check_override_keys(overrides: dict, algo: str, base: dict, prefix: str = "", section: str | None = None) -> None:
    """Refuse a ``--set`` key the config does not have, naming the nearest valid keys."""
    valid = _valid_keys(section, algo, base) if not prefix or section is not None else None
    for key, value in overrides.items():
        name = f"{prefix}{key}"
        if valid is not None and key not in valid:
            raise InputError(f"--set {name}: unknown key {key!r}{' in ' + prefix[:-1] if prefix else ''} "
                             f"({_nearest(key, valid)})")
        if isinstance(value, dict) and not prefix and key in SECTIONS:
            check_override_keys(value, algo, base, prefix=f"{name}.", section=key)


def load_train_config(algo: str, config: str | None = None, overrides: Sequence[str] | None = None) -> dict:
    """The config of ``algo`` (``config``: a name in configs/train or a YAML path;
    default ``configs/train/<algo>.yaml``) with the ``--set`` ``overrides`` merged in."""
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
    source = config or algo
    if cfg.get("algo", algo) != algo:
        raise InputError(f"{source}: config is for {cfg.get('algo')!r}, not {algo!r}")
    cfg["algo"] = algo
    check_config_keys(cfg, algo, source)
    check_config_values(cfg, source)
    return cfg


def check_config_keys(cfg: dict, algo: str, source: str) -> None:
    """Refuse a key of the config file (top level, ``env``, ``eval``) that training does not
    know, naming the nearest valid keys, as ``--set`` does."""
    for section, valid in ((None, set(TOP_KEYS)), ("env", _valid_keys("env", algo, {})),
                           ("eval", set(EVAL_KEYS))):
        part = cfg if section is None else cfg.get(section)
        if not isinstance(part, dict):
            continue
        for key in part:
            if key not in valid:
                where = f"{section}.{key}" if section else str(key)
                raise InputError(f"{source}: unknown key {where!r} ({_nearest(key, valid)})")


def _whole(value, name: str, source: str, low: int = 1) -> None:
    if not is_whole(value, low):
        raise InputError(f"{source}: {name} must be a whole number >= {low}, got {value!r}")


def _positive(value, name: str, source: str) -> None:
    if not (is_number(value) and value > 0):
        raise InputError(f"{source}: {name} must be a positive number, got {value!r}")


def check_config_values(cfg: dict, source: str) -> None:
    """Refuse, before anything is built, the settings that would fail (or misbehave) later:
    counts, intervals, the evaluation's points, the observation scale, PPO's discounts."""
    for key in ("total_timesteps", "n_envs", "checkpoint_every", "frame_stack"):
        if key in cfg:
            _whole(cfg[key], key, source)
    if "checkpoint_every_s" in cfg:
        _positive(cfg["checkpoint_every_s"], "checkpoint_every_s", source)
    ev = cfg.get("eval") or {}
    if not isinstance(ev, dict):
        raise InputError(f"{source}: eval must be a mapping")
    if "every_steps" in ev:
        _whole(ev["every_steps"], "eval.every_steps", source)
    for key in ("loads", "rms"):
        values = ev.get(key, EVAL_DEFAULTS[key])
        if not isinstance(values, list) or not values:
            raise InputError(f"{source}: eval.{key} must be a non-empty list of numbers, got {values!r}")
        for v in values:
            _positive(v, f"eval.{key}", source)
    if "duration_s" in ev:
        _positive(ev["duration_s"], "eval.duration_s", source)
    scale = cfg.get("obs_scale")
    if scale is not None:
        if not isinstance(scale, list) or len(scale) != OBS.size:
            raise InputError(f"{source}: obs_scale must list {OBS.size} numbers ({', '.join(OBS.names)}), got {scale!r}")
        for v in scale:
            _positive(v, "obs_scale", source)
    hyper = cfg.get("hyper") or {}
    if "clip_range" in hyper:
        _positive(hyper["clip_range"], "hyper.clip_range", source)
    lr = hyper.get("learning_rate", 0.0)      # 0: the weights stay as they start (a warm start's check)
    if not (is_number(lr) and lr >= 0):
        raise InputError(f"{source}: hyper.learning_rate must be a number >= 0, got {lr!r}")
    for key in ("n_steps", "batch_size", "n_epochs"):
        if key in hyper:
            _whole(hyper[key], f"hyper.{key}", source)
    for key in ("gamma", "gae_lambda"):
        if key in hyper and not (is_number(hyper[key]) and 0.0 < hyper[key] <= 1.0):
            raise InputError(f"{source}: hyper.{key} must be in (0, 1], got {hyper[key]!r}")
