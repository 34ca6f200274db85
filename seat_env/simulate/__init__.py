"""Making runs from the kernel (:mod:`seat_env.plant.kernel`).

============================  ==============================================================
module                        job
============================  ==============================================================
:mod:`.step`                  the closed-loop control step (sensors, Wd filter, statistics)
:mod:`.workspace`             the env's workspace and the env step on it
:mod:`.vector_kernel`         the vector env's threaded step of every sub-env
:mod:`.rollout`               whole closed-loop runs under a jitted law; ``simulate``
:mod:`.tally`                 the same runs reduced to their criteria in the loop (fronts)
:mod:`.replay`                open-loop replay of measured runs
:mod:`.intrinsics`            numba machinery (borrowed arrays, atomics, compiled entries)
============================  ==============================================================
"""

from .intrinsics import compiled_for
from .replay import replay, replay_arrays, replay_through
from .rollout import (Controller, Setup, law_rows, pack_plant, rollout, rollout_batch, rollout_criteria,
                      rollout_many, run_from_record, simulate)
from .step import INTERNAL_HZ, LOOP_STATE, RECORD, WD_SECTIONS, control_step, padded_wd_sos, substeps
from .tally import TALLY, rollout_tally, rollout_tally_batch, tally_criteria
from .vector_kernel import VECTOR_FLAG, VECTOR_RESULT, steal_counters, vector_step, vector_step_serial
from .workspace import (WORKSPACE, EpisodeStatistics, env_reset, env_step, env_step_record, episode_statistics,
                        new_workspace, workspace_size, workspace_views)

__all__ = ["INTERNAL_HZ", "LOOP_STATE", "RECORD", "TALLY", "VECTOR_FLAG", "VECTOR_RESULT", "WD_SECTIONS", "WORKSPACE",
           "Controller", "EpisodeStatistics", "Setup", "compiled_for", "control_step", "env_reset", "env_step",
           "env_step_record", "episode_statistics", "law_rows", "new_workspace", "pack_plant", "padded_wd_sos",
           "replay", "replay_arrays", "replay_through", "rollout", "rollout_batch", "rollout_criteria", "rollout_many", "rollout_tally",
           "rollout_tally_batch", "run_from_record", "simulate", "steal_counters", "substeps", "tally_criteria",
           "vector_step", "vector_step_serial", "workspace_size", "workspace_views"]
