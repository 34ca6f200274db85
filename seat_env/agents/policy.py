"""A trained Stable-Baselines3 policy as an agent (``seat-env evaluate --agent PATH.zip``).

The zip carries a ``seat_env.json`` member beside SB3's own files: the algorithm,
the network (``model``: policy class, keyword arguments, gSDE), the observation
scale and history, the action rescaling, the env settings and the training
record. Loading never unpickles: the network is built from that metadata and only
the tensors of ``policy.pth`` are read, through torch's ``weights_only`` loader.
SB3's ``data`` member (pickled objects) is never opened.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from seat_env.config import is_number, is_whole
from seat_env.errors import InputError

from .base import Agent, ResettingEnv
from seat_env.history import ObsHistory
from seat_env.sensors import OBS

META_NAME = "seat_env.json"
ALGOS = ("ppo", "sac", "td3")
#: Policy classes a policy file may name (SB3's registered aliases).
POLICIES = ("MlpPolicy",)


def write_metadata(zip_path: str | Path, meta: dict[str, Any]) -> None:
    with zipfile.ZipFile(zip_path, "a") as zf:
        if META_NAME in zf.namelist():
            raise ValueError(f"{zip_path} already holds {META_NAME}")
        zf.writestr(META_NAME, json.dumps(meta, indent=2))


def read_metadata(zip_path: str | Path) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(zip_path) as zf:
            if META_NAME not in zf.namelist():
                raise InputError(f"{zip_path}: not a seat-env policy (no {META_NAME} inside; "
                                 "train it with seat-env train)")
            meta = json.loads(zf.read(META_NAME))
    except zipfile.BadZipFile:
        raise InputError(f"{zip_path}: not a zip file") from None
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise InputError(f"{zip_path}: {META_NAME} is not valid JSON") from None
    if not isinstance(meta, dict):
        raise InputError(f"{zip_path}: {META_NAME} must be a JSON object")
    return meta


def model_spec(meta: dict[str, Any], path: str | Path) -> dict[str, Any]:
    """The network description in ``meta`` (checked), or a one-line refusal."""
    algo = meta.get("algo")
    if algo not in ALGOS:
        raise InputError(f"{path}: unknown algorithm {algo!r} in {META_NAME}")
    spec = meta.get("model")
    if not isinstance(spec, dict) or spec.get("policy") not in POLICIES \
            or not isinstance(spec.get("policy_kwargs", {}), dict):
        raise InputError(f"{path}: {META_NAME} does not describe the network ('model': policy class, "
                         "policy_kwargs, use_sde); the file cannot be loaded without unpickling it")
    for key in ("u_min", "u_max"):
        if not is_number(meta.get(key)):
            raise InputError(f"{path}: {META_NAME} lacks the action range ({key})")
    if meta["u_max"] <= meta["u_min"]:
        raise InputError(f"{path}: {META_NAME}: u_max ({meta['u_max']:g} V) must be above u_min ({meta['u_min']:g} V)")
    check_input_settings(meta, path)
    return spec


def check_input_settings(meta: dict[str, Any], path: str | Path) -> None:
    """The policy's input as ``seat_env.json`` states it: ``frame_stack`` a whole number >= 1,
    ``obs_scale`` absent or six positive numbers."""
    fs = meta.get("frame_stack", 1)
    if not is_whole(fs, 1):
        raise InputError(f"{path}: {META_NAME}: frame_stack must be a whole number >= 1, got {fs!r}")
    scale = meta.get("obs_scale")
    if scale is None:
        return
    if not isinstance(scale, list) or len(scale) != OBS.size or not all(is_number(v) and v > 0 for v in scale):
        raise InputError(f"{path}: {META_NAME}: obs_scale must list {OBS.size} positive numbers, got {scale!r}")


def model_description(model, policy: str = "MlpPolicy") -> dict[str, Any]:
    """The ``model`` entry of ``seat_env.json`` for a trained SB3 model."""
    kwargs = {k: v for k, v in dict(model.policy_kwargs).items() if k != "use_sde"}
    return {"policy": policy, "policy_kwargs": json.loads(json.dumps(kwargs)),
            "use_sde": bool(getattr(model, "use_sde", False))}


def obs_dim(meta: dict[str, Any]) -> int:
    """Length of the policy's input: six sensors times the frame stack."""
    return OBS.size * int(meta.get("frame_stack", 1))


def build_model(meta: dict[str, Any], path: str | Path):
    """An SB3 model of the algorithm and network ``meta`` names, weights from
    ``path``'s ``policy.pth`` only (torch ``weights_only``)."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO, SAC, TD3

    spec = model_spec(meta, path)
    torch.set_num_threads(1)
    lo, hi = (-1.0, 1.0) if meta.get("rescale_actions", True) else (meta["u_min"], meta["u_max"])

    class SpacesOnly(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim(meta),), np.float32)
        action_space = gym.spaces.Box(np.float32(lo), np.float32(hi), (1,), np.float32)

    cls = {"ppo": PPO, "sac": SAC, "td3": TD3}[meta["algo"]]
    kwargs: dict[str, Any] = {} if meta["algo"] == "td3" else {"use_sde": bool(spec.get("use_sde", False))}
    try:
        model = cls(spec["policy"], SpacesOnly(), policy_kwargs=dict(spec.get("policy_kwargs") or {}),
                    device="cpu", verbose=0, **kwargs)
    except (TypeError, ValueError, KeyError) as exc:
        raise InputError(f"{path}: {META_NAME} 'model' cannot be built ({exc})") from None
    load_weights(model, path)
    model.policy.set_training_mode(False)
    return model


def widen_frames(source: dict, target: dict, frames_from: int, frames_to: int) -> dict:
    """``source``'s tensors for a network that sees ``frames_to`` stacked
    observations instead of ``frames_from`` (oldest first): each input layer's
    weights go to the newest frames, zeros to the older ones, so that the wider
    network starts as the same policy (and learns to use the history)."""
    if frames_to < frames_from:
        raise InputError(f"a policy of frame stack {frames_from} cannot start one of frame stack {frames_to}")
    out = dict(source)
    for key, t in target.items():
        s = source.get(key)
        if (s is not None and s.ndim == 2 and t.ndim == 2 and s.shape[0] == t.shape[0]
                and s.shape[1] == OBS.size * frames_from and t.shape[1] == OBS.size * frames_to):
            w = t.new_zeros(t.shape)
            w[:, -s.shape[1]:] = s
            out[key] = w
    return out


def load_weights(model, path: str | Path, mismatch: str = "does not fit the network in " + META_NAME,
                 frames: tuple[int, int] | None = None) -> None:
    """Copy ``path``'s ``policy.pth`` into ``model.policy``: tensors only (torch
    ``weights_only``), nothing of the zip is unpickled. ``frames = (f_zip, f_model)``:
    the zip's network saw ``f_zip`` stacked observations, ``model`` sees ``f_model``
    (:func:`widen_frames`)."""
    from stable_baselines3.common.save_util import load_from_zip_file

    try:
        _, params, _ = load_from_zip_file(str(path), device="cpu", load_data=False)
    except Exception as exc:  # weights_only refuses anything but tensors and plain containers
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: the weights are not plain tensors, refused ({msg[:160]})") from None
    if "policy" not in params:
        raise InputError(f"{path}: no policy.pth inside")
    state = params["policy"]
    if frames is not None and frames[0] != frames[1]:
        try:
            state = widen_frames(state, model.policy.state_dict(), *frames)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None
    try:
        model.policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, AttributeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: policy.pth {mismatch} ({first[:160]})") from None


class PolicyAgent(Agent):
    name = "policy"

    def __init__(self, model, meta: dict[str, Any], path: str):
        self.model = model
        self.meta = meta
        self.path = path
        self.obs_scale = np.asarray(meta["obs_scale"], dtype=np.float32) if meta.get("obs_scale") else None
        self.rescale = bool(meta.get("rescale_actions", True))
        self.u_min, self.u_max = float(meta["u_min"]), float(meta["u_max"])
        self.history = ObsHistory(int(meta.get("frame_stack", 1)))

    @classmethod
    def load(cls, path: str | Path) -> "PolicyAgent":
        meta = read_metadata(path)
        return cls(build_model(meta, path), meta, str(path))

    def volts(self, a: np.ndarray) -> np.ndarray:
        if self.rescale:
            a = self.u_min + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (self.u_max - self.u_min)
        return np.asarray(a, dtype=np.float32)

    def policy_input(self, obs) -> np.ndarray:
        """What the network sees for a raw observation: scaled (and stacked with
        the last ones when trained with a frame stack)."""
        o = np.asarray(obs, dtype=np.float32)
        if self.obs_scale is not None:
            o = o / self.obs_scale
        return self.history.push(o)

    def reset(self) -> None:
        self.history.clear()

    def wrap_env(self, env):
        """Clears the observation history at every reset of ``env``."""
        return ResettingEnv(env, self) if self.history.n > 1 else env

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        a, _ = self.model.predict(self.policy_input(obs), deterministic=deterministic)
        return self.volts(a), None

    def act(self, obs):
        return self.predict(obs)[0]

    def describe(self):
        return {"agent": "policy", "path": self.path, "algo": self.meta.get("algo"),
                "timesteps": self.meta.get("timesteps"), "seed": self.meta.get("seed"),
                "frame_stack": int(self.meta.get("frame_stack", 1))}


class OnnxAgent(Agent):
    """An exported policy (:class:`seat_env.deploy.OnnxPolicy`) as an agent."""

    name = "onnx"

    def __init__(self, folder: str | Path):
        from seat_env.deploy import OnnxPolicy

        self.policy = OnnxPolicy(folder)
        self.path = str(folder)

    def reset(self) -> None:
        self.policy.reset()

    def wrap_env(self, env):
        return ResettingEnv(env, self) if self.policy.frame_stack > 1 else env

    def act(self, obs):
        return self.policy.act(obs)

    def describe(self):
        src = self.policy.contract.get("source", {})
        return {"agent": "onnx", "path": self.path, "algo": src.get("algo"), "timesteps": src.get("timesteps"),
                "seed": src.get("seed"), "frame_stack": self.policy.frame_stack,
                "sha256": self.policy.contract.get("sha256")}

