"""The Tune trial: ``seat-env train`` with reports and checkpoints at every validation.

Each ``eval_every`` timesteps (and at the end) the trial saves its policy,
scores it on the validation front and calls ``tune.report`` with the physical
metrics and a checkpoint (``policy.zip``: the network, the optimiser state and
``seat_env.json``, which ``seat_env.agents.policy`` scores and ``train`` continues from
reading tensors only; ``state.json``). A trial Tune restarts, after its
worker died or the sweep was resumed, continues from its latest checkpoint; one
whose latest checkpoint is its final one reports it again and trains no more.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any


def _reporter(spec: dict, cfg: dict, front: dict, seed: int, state: dict):
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from ..agents.policy import PolicyAgent
    from ..agents.training.saving import save_policy
    from .validation import score, tune_metrics

    total = int(spec["total_timesteps"])
    every = int(spec["eval_every"])

    class TuneReport(BaseCallback):
        """Validation, checkpoint and ``tune.report`` every ``eval_every`` timesteps and at the end."""

        def _on_training_start(self):
            self.t0 = time.perf_counter()
            self.next = (self.num_timesteps // every + 1) * every

        def _on_step(self):
            if self.num_timesteps >= self.next and self.num_timesteps < total:
                self.next = (self.num_timesteps // every + 1) * every
                self.report(final=False)
            return True

        def _on_training_end(self):
            self.report(final=self.num_timesteps >= total)

        def report(self, final: bool):
            now = time.perf_counter()
            state["wall_s"] += now - self.t0
            self.t0 = now
            with tempfile.TemporaryDirectory(prefix="seat-env-ckpt-") as d:
                save_policy(self.model, Path(d) / "policy.zip", cfg, self.training_env, self.num_timesteps, seed)
                scored = score(PolicyAgent.load(Path(d) / "policy.zip"), front)
                state["timesteps"] = int(self.num_timesteps)
                state["points"] = scored["points"]
                state["metrics"] = {**tune_metrics(scored), "timesteps": state["timesteps"], "finished": final,
                                    "wall_s": round(state["wall_s"], 1), "attempts": state["attempts"],
                                    "restored_from": state["restored_from"]}
                (Path(d) / "state.json").write_text(json.dumps(state))
                tune.report(state["metrics"], checkpoint=tune.Checkpoint.from_directory(d))

    return TuneReport()


def run_trial(config: dict[str, Any], spec: dict[str, Any], front: dict[str, Any], experiment_dir: str) -> None:
    """Tune function trainable; ``config`` = ``{"seed": int, "set": {key: value}}``.

    The training runs (TensorBoard, ``train.json``, SB3 checkpoints) go straight
    to the trial's folder under ``experiment_dir`` (on a cluster, a shared
    filesystem), not to Tune's staging folder, which Tune copies while they are
    being written."""
    import seat_env  # noqa: F401  registers SeatSuspension-v0 in this worker process
    from ray import tune

    from ..agents.training import load_train_config, train
    from .spec import override_strings

    overrides = override_strings({**spec["set"], **config.get("set", {})})
    cfg = load_train_config(spec["algo"], spec["train_config"], overrides)
    seed = int(config["seed"])
    trial_dir = Path(experiment_dir) / Path(tune.get_context().get_trial_dir()).name
    state: dict[str, Any] = {"timesteps": 0, "wall_s": 0.0, "attempts": 0, "restored_from": 0}
    work = Path(tempfile.mkdtemp(prefix="seat-env-trial-"))
    try:
        init = None
        ckpt = tune.get_checkpoint()
        if ckpt is not None:
            with ckpt.as_directory() as d:
                state = json.loads((Path(d) / "state.json").read_text())
                init = work / "policy.zip"
                shutil.copy(Path(d) / "policy.zip", init)
            state["restored_from"] = state["timesteps"]
        state["attempts"] += 1
        if ckpt is not None and state["metrics"]["finished"]:
            tune.report({**state["metrics"], "attempts": state["attempts"]})
            return
        train(spec["algo"], spec["train_config"], overrides, total_timesteps=int(spec["total_timesteps"]),
              seed=seed, logdir=str(trial_dir / f"train-{state['attempts']}"), name=trial_dir.name,
              progress=False, callbacks=[_reporter(spec, cfg, front, seed, state)], init_model=init)
    finally:
        shutil.rmtree(work, ignore_errors=True)
