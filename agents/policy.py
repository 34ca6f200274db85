"""A trained Stable-Baselines3 policy as an agent (``seat-env evaluate --agent PATH.zip``).

The zip carries a ``seat_env.json`` member beside SB3's own files: the algorithm,
the observation scale and the action rescaling used in training, the env settings
and the training record, so that the policy is evaluated exactly as it was trained.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from seat_env.errors import InputError

from .base import Agent

META_NAME = "seat_env.json"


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
            return json.loads(zf.read(META_NAME))
    except zipfile.BadZipFile:
        raise InputError(f"{zip_path}: not a zip file") from None


class PolicyAgent(Agent):
    name = "policy"

    def __init__(self, model, meta: dict[str, Any], path: str):
        self.model = model
        self.meta = meta
        self.path = path
        self.obs_scale = np.asarray(meta["obs_scale"], dtype=np.float32) if meta.get("obs_scale") else None
        self.rescale = bool(meta.get("rescale_actions", True))
        self.u_min, self.u_max = float(meta["u_min"]), float(meta["u_max"])

    @classmethod
    def load(cls, path: str | Path) -> "PolicyAgent":
        meta = read_metadata(path)
        import torch
        from stable_baselines3 import PPO, SAC, TD3

        torch.set_num_threads(1)
        algos = {"ppo": PPO, "sac": SAC, "td3": TD3}
        algo = meta.get("algo")
        if algo not in algos:
            raise InputError(f"{path}: unknown algorithm {algo!r} in {META_NAME}")
        model = algos[algo].load(str(path), device="cpu")
        return cls(model, meta, str(path))

    def volts(self, a: np.ndarray) -> np.ndarray:
        if self.rescale:
            a = self.u_min + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (self.u_max - self.u_min)
        return np.asarray(a, dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        o = np.asarray(obs, dtype=np.float32)
        if self.obs_scale is not None:
            o = o / self.obs_scale
        a, _ = self.model.predict(o, deterministic=deterministic)
        return self.volts(a), None

    def act(self, obs):
        return self.predict(obs)[0]

    def describe(self):
        return {"agent": "policy", "path": self.path, "algo": self.meta.get("algo"),
                "timesteps": self.meta.get("timesteps"), "seed": self.meta.get("seed")}
