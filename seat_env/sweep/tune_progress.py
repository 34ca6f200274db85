"""A sweep's progress where Tune's status tables do not belong (a log, a pipe): the
timesteps the trials report, summed, as :class:`seat_env.progress.Progress` lines
(start, each further tenth of all the trials' timesteps, end).

Imported by the driver only when it runs a sweep (it imports Ray Tune).
"""

from __future__ import annotations

import math

from ray import tune

from ..progress import Progress


def planned_trials(spec: dict) -> int:
    """Trials of the sweep: seeds x grid points x samples (``driver._space``'s grid)."""
    grid = math.prod(len(e["grid"]) for e in spec["space"].values() if "grid" in e)
    return int(spec["trials"]) * grid * int(spec["samples"])


class TimestepsProgress(tune.Callback):
    """Counts each trial's latest reported ``timesteps`` (a trial restored from a checkpoint
    counts from there) into one :class:`Progress` over all the planned trials. Tune saves
    its callbacks with the experiment: the progress itself (and its stream) is not saved,
    and starts again when the experiment does."""

    def __init__(self, spec: dict):
        self.trials, self.steps = planned_trials(spec), int(spec["total_timesteps"])
        self.bar: Progress | None = None
        self.seen: dict[str, int] = {}

    def __getstate__(self):
        return {"trials": self.trials, "steps": self.steps, "bar": None, "seen": {}}

    def setup(self, total_num_samples: int | None = None, **info):
        self.bar = Progress((total_num_samples or self.trials) * self.steps, "sweep", "step")

    def on_trial_result(self, iteration, trials, trial, result, **info):
        steps = int(result.get("timesteps", 0))
        gained = steps - self.seen.get(trial.trial_id, 0)
        if gained > 0:
            self.seen[trial.trial_id] = steps
            if self.bar is None:
                self.setup()
            self.bar.update(gained)

    def on_experiment_end(self, trials, **info):
        if self.bar is not None:
            self.bar.close()
