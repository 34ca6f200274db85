"""Policy zips of a training run: SB3's files plus ``seat_env.json`` (the metadata
:mod:`seat_env.agents.policy` loads them by, tensors only), and starting a new
run from another policy's weights (``--warm-start``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..policy import check_input_settings, load_weights, model_description, read_metadata, write_metadata


def policy_metadata(cfg: dict, vec, timesteps: int, seed: int) -> dict[str, Any]:
    p = vec.venv.params
    return {"algo": cfg["algo"], "rescale_actions": bool(cfg.get("rescale_actions", True)),
            "obs_scale": cfg.get("obs_scale"), "u_min": p.u_min, "u_max": p.u_max,
            "frame_stack": int(cfg.get("frame_stack", 1)), "env": cfg.get("env", {}),
            "trainer": cfg.get("trainer", "sb3"), "timesteps": int(timesteps), "seed": int(seed)}


def save_policy(model, path: Path, cfg: dict, vec, timesteps: int, seed: int, extra: dict | None = None) -> None:
    """``model`` as ``path`` with its ``seat_env.json``, replaced whole (temporary file, rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.zip")
    model.save(str(tmp))
    meta = policy_metadata(cfg, vec, timesteps, seed)
    meta["model"] = model_description(model, cfg.get("policy", "MlpPolicy"))
    meta.update(extra or {})
    write_metadata(tmp, meta)
    tmp.replace(path)


def load_policy_weights(model, path: str | Path, frame_stack: int = 1) -> None:
    """Start ``model`` (whose policy sees ``frame_stack`` observations) from the
    network of the seat-env policy zip ``path`` (tensors only); a policy of a
    shorter frame stack starts the longer one as itself (``policy.widen_frames``)."""
    meta = read_metadata(path)
    check_input_settings(meta, path)
    load_weights(model, path, mismatch="does not fit the training config's network",
                 frames=(int(meta.get("frame_stack", 1)), int(frame_stack)))
