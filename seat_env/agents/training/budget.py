"""Memory of a training run, estimated before anything is allocated: the native
vector env of ``--n-envs`` sub-envs, the algorithm's rollout or replay buffer and
the monitoring episodes, against the budget of :mod:`seat_env.memory`."""

from __future__ import annotations

from seat_env.memory import VECTOR_BYTES_PER_SAMPLE, check_memory, format_size
from seat_env.registration import EPISODE_S
from seat_env.sensors import OBS

from .algorithm import Algorithm
from .config import EVAL_DEFAULTS

#: Sample rate of the env when the config does not set one, Hz.
SAMPLE_HZ = 1000.0


def _episode_samples(env: dict, episode_s: float | None = None) -> int:
    s = float(env.get("episode_s", EPISODE_S) if episode_s is None else episode_s)
    return int(round(s * float(env.get("sample_hz", SAMPLE_HZ)))) + 1


def training_bytes(algo: Algorithm, cfg: dict, n_envs: int) -> tuple[float, str]:
    """Bytes a run of ``cfg`` with ``n_envs`` sub-envs allocates, and what they are.
    Raises TypeError or ValueError on a config value the env or SB3 refuses itself."""
    env = dict(cfg.get("env", {}) or {})
    ev = {**EVAL_DEFAULTS, **(cfg.get("eval", {}) or {})}
    obs_dim = OBS.size * int(cfg.get("frame_stack", 1))
    buffer, what = algo.buffer(cfg.get("hyper", {}) or {}, n_envs, obs_dim)
    vector = n_envs * _episode_samples(env) * VECTOR_BYTES_PER_SAMPLE
    n_eval = len(ev["loads"]) * len(ev["rms"])
    monitor = n_eval * _episode_samples(env, float(ev["duration_s"])) * VECTOR_BYTES_PER_SAMPLE
    parts = (f"{n_envs} envs x {float(env.get('episode_s', EPISODE_S)):g} s episodes ({format_size(vector)}), "
             f"the {algo.name.upper()} buffer of {what} ({format_size(buffer)}) and {n_eval} monitoring "
             f"episodes ({format_size(monitor)})")
    return vector + buffer + monitor, parts


def check_training_memory(algo: Algorithm, cfg: dict, n_envs: int) -> None:
    """Refuse, in one line naming ``--n-envs``, a run past the memory budget."""
    try:
        need, parts = training_bytes(algo, cfg, n_envs)
    except (TypeError, ValueError, AttributeError):
        return  # the env or SB3 refuses the value itself, in one line (train's config error)
    check_memory(need, f"train: {parts}",
                 "give fewer --n-envs, a shorter env.episode_s or a smaller hyper.n_steps / hyper.buffer_size")
