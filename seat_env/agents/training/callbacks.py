"""The SB3 callbacks of ``seat-env train``: a progress bar, the periodic physical
evaluation (TensorBoard ``physical/*``), checkpoints, and stopping on a signal."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ...progress import Progress
from .config import EVAL_DEFAULTS
from .interrupt import StopOnSignal
from .monitor import evaluate_policy_batch
from .saving import save_policy



def _next_multiple(steps: int, every: int) -> int:
    return (steps // every + 1) * every


class ProgressBar(BaseCallback):
    """Progress up to ``total`` timesteps on stderr (:class:`seat_env.progress.Progress`:
    a bar on a terminal, a few plain lines otherwise)."""

    def __init__(self, total: int, desc: str, enabled: bool = True):
        super().__init__()
        self.total, self.desc, self.enabled = total, desc, enabled

    def _on_training_start(self):
        self.bar = Progress(self.total, self.desc, "step", enabled=self.enabled, smoothing=0.05, mininterval=2.0)

    def _on_step(self):
        done = min(self.num_timesteps, self.total)
        if done > self.bar.n:
            self.bar.update(done - self.bar.n)
        return True

    def _on_training_end(self):
        self.bar.close()


class PhysicalEval(BaseCallback):
    """Every ``eval.every_steps`` timesteps: TFE, s_tx and stop contacts at every load x
    intensity of the config's ``eval`` section to TensorBoard (``physical/*``);
    ``history`` keeps each evaluation's rows."""

    def __init__(self, cfg: dict, start: int):
        super().__init__()
        self.cfg = cfg
        ev = {**EVAL_DEFAULTS, **cfg.get("eval", {})}
        self.every = int(ev["every_steps"])
        self.loads, self.rms = ev["loads"], ev["rms"]
        self.duration_s, self.seed = float(ev["duration_s"]), int(ev["seed"])
        self.next_eval = _next_multiple(start, self.every)
        self.history: list[dict] = []

    def _on_step(self):
        if self.num_timesteps >= self.next_eval:
            self.next_eval += self.every
            self.evaluate()
        return True

    def evaluate(self):
        rows = evaluate_policy_batch(self.model, self.cfg, self.loads, self.rms, self.duration_s, self.seed)
        for r in rows:
            tag = f"{r['load_kg']:g}kg_{r['rms_ms2']:g}"
            self.logger.record(f"physical/tfe_{tag}", r["tfe"])
            self.logger.record(f"physical/s_tx_mm_{tag}", r["s_tx_mm"])
            self.logger.record(f"physical/stop_contact_steps_{tag}", r["stop_contact_steps"])
        self.logger.record("physical/tfe_mean", float(np.mean([r["tfe"] for r in rows])))
        self.logger.dump(self.num_timesteps)
        self.history.append({"timesteps": int(self.num_timesteps), "rows": rows})


class Checkpoints(BaseCallback):
    """``run_dir/checkpoints/step-N.zip`` every ``checkpoint_every`` timesteps and every
    ``checkpoint_every_s`` seconds of wall time."""

    def __init__(self, run_dir: Path, cfg: dict, vec, seed: int, start: int):
        super().__init__()
        self.folder, self.cfg, self.vec, self.seed = Path(run_dir) / "checkpoints", cfg, vec, seed
        self.every = int(cfg.get("checkpoint_every", 250_000))
        self.every_s = float(cfg.get("checkpoint_every_s", 600.0))
        self.next_ck = _next_multiple(start, self.every)
        self.last_time = time.monotonic()

    def _on_step(self):
        if self.num_timesteps >= self.next_ck or time.monotonic() - self.last_time >= self.every_s:
            self.next_ck = _next_multiple(self.num_timesteps, self.every)
            self.last_time = time.monotonic()
            save_policy(self.model, self.folder / f"step-{self.num_timesteps}.zip", self.cfg, self.vec,
                        self.num_timesteps, self.seed)
        return True


class StopTrainingOnSignal(BaseCallback):
    """Ends ``learn`` at the step after SIGINT or SIGTERM (:class:`StopOnSignal`)."""

    def __init__(self, stop: StopOnSignal):
        super().__init__()
        self.stop = stop

    def _on_step(self):
        return self.stop.signal is None
