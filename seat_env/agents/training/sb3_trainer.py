"""The Stable-Baselines3 trainer: PPO, SAC or TD3 on the native vector env.

Builds the model of the plan's algorithm (:mod:`.algorithms`) on
:func:`seat_env.sb3.make_sb3_vec_env`, starts it from a checkpoint, a policy's
weights or scratch, and runs ``learn`` with the callbacks of :mod:`.callbacks`;
writes ``final.zip`` (or ``interrupted.zip`` after a signal) and returns the
record of the run.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from seat_env.errors import InputError

from .algorithms import algorithm
from .budget import check_training_memory
from .plan import RunPlan
from .resume import resume_state, write_run_file
from .saving import load_policy_weights, save_policy


def make_vec_env(cfg: dict, n_envs: int, seed: int):
    from seat_env.sb3 import make_sb3_vec_env

    return make_sb3_vec_env(n_envs, seed=seed, rescale_actions=bool(cfg.get("rescale_actions", True)),
                            obs_scale=cfg.get("obs_scale"), frame_stack=int(cfg.get("frame_stack", 1)),
                            **dict(cfg.get("env", {})))


def set_env_threads(value) -> None:
    """Threads of the native vector env's numba kernels in this process (the config's
    ``env_threads``: 1 to the number of cores, or 0 for numba's default, one per core).
    numba's OpenMP pool is torch's, and beside torch on one thread the two pools contend
    (docs/training-speed.md), so the default is 1."""
    import numba

    most = int(numba.config.NUMBA_NUM_THREADS)
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= most:
        raise InputError(f"env_threads {value!r}: use a whole number from 0 (one per core) to {most}")
    numba.set_num_threads(value or most)


def build_model(plan: RunPlan, vec, model_class=None):
    """The SB3 model of ``plan`` on ``vec`` (``model_class``: an SB3 class of the same
    arguments; default the algorithm's); a config value SB3 refuses is one line."""
    algo = algorithm(plan.algo)
    cfg = plan.cfg
    cls = model_class or algo.model_class()
    try:
        return cls(cfg.get("policy", "MlpPolicy"), vec, seed=plan.seed, device="cpu", verbose=0,
                   tensorboard_log=str(plan.run_dir), policy_kwargs=algo.policy_kwargs(cfg), **algo.model_kwargs(cfg))
    except (TypeError, ValueError, AssertionError) as exc:  # SB3 checks some values with assert
        raise InputError(f"training config: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}") \
            from None


def start_model(plan: RunPlan, model) -> int:
    """Load what the run starts from (checkpoint or warm start) into ``model``;
    returns its timestep count, refusing a run already at its total."""
    if plan.init_model is not None:
        resume_state(model, plan.init_model)
    elif plan.warm_start is not None:
        load_policy_weights(model, plan.warm_start, int(plan.cfg.get("frame_stack", 1)))
    start = int(model.num_timesteps)
    if start >= plan.total:
        raise InputError(f"{plan.run_dir}: already trained for {start} steps; give --total-timesteps above that "
                         "to train longer")
    return start


class SB3Trainer:
    """``Trainer`` (:mod:`.trainer`) of the Stable-Baselines3 algorithms."""

    name = "sb3"

    def model_class(self, algo: str):
        """The SB3 class that trains ``algo`` (imports SB3)."""
        return algorithm(algo).model_class()

    def train(self, plan: RunPlan, progress: bool = True, callbacks: Sequence[Any] = ()) -> dict:
        import torch

        torch.set_num_threads(int(plan.cfg.get("torch_threads", 1)))
        set_env_threads(plan.cfg.get("env_threads", 1))
        check_training_memory(algorithm(plan.algo), plan.cfg, plan.n_envs)
        vec = make_vec_env(plan.cfg, plan.n_envs, plan.seed)
        model = build_model(plan, vec, self.model_class(plan.algo))
        start = start_model(plan, model)
        plan.run_dir.mkdir(parents=True, exist_ok=True)
        if not plan.resumed:
            write_run_file(plan.run_dir, plan.run_record())
        if plan.init_model is None and plan.warm_start is None:
            algorithm(plan.algo).prepare_fresh(model, plan.cfg)
        return self.learn(plan, model, vec, start, progress, callbacks)

    def learn(self, plan: RunPlan, model, vec, start: int, progress: bool, callbacks: Sequence[Any]) -> dict:
        """``model.learn`` up to the plan's total; the final (or interrupted) model saved."""
        from stable_baselines3.common.callbacks import CallbackList

        from .callbacks import Checkpoints, PhysicalEval, ProgressBar, StopTrainingOnSignal
        from .interrupt import StopOnSignal

        stop = StopOnSignal()
        evaluator = PhysicalEval(plan.cfg, start)
        own = [ProgressBar(plan.total, f"{plan.algo} {plan.name}", progress), evaluator,
               Checkpoints(plan.run_dir, plan.cfg, vec, plan.seed, start), StopTrainingOnSignal(stop)]
        t0 = time.perf_counter()
        with stop:
            model.learn(total_timesteps=max(plan.total - start, 1), callback=CallbackList([*own, *callbacks]),
                        tb_log_name="tb", reset_num_timesteps=plan.init_model is None, progress_bar=False)
            if stop.signal is not None:
                return self.interrupted(plan, model, vec, stop.signal, evaluator.history)
        wall = time.perf_counter() - t0
        final = plan.run_dir / "final.zip"
        save_policy(model, final, plan.cfg, vec, plan.total, plan.seed, extra={"wall_s": round(wall, 1)})
        evaluator.evaluate()
        model.logger.close()
        return {"algo": plan.algo, "name": plan.name, "run_dir": str(plan.run_dir), "final_model": str(final),
                "total_timesteps": plan.total, "n_envs": plan.n_envs, "seed": plan.seed, "wall_s": round(wall, 1),
                "steps_per_s": round(plan.total / wall, 1), "config": plan.cfg, "evaluations": evaluator.history}

    @staticmethod
    def interrupted(plan: RunPlan, model, vec, signal_name: str, history: list) -> dict:
        """Save ``interrupted.zip`` and close the TensorBoard file; the record says where to resume."""
        path = plan.run_dir / "interrupted.zip"
        save_policy(model, path, plan.cfg, vec, model.num_timesteps, plan.seed)
        model.logger.close()
        return {"algo": plan.algo, "name": plan.name, "run_dir": str(plan.run_dir), "interrupted": signal_name,
                "timesteps": int(model.num_timesteps), "total_timesteps": plan.total, "model": str(path),
                "evaluations": history}
