"""The env's workspace and the env step on it.

Every array of one plant's env step lives in one float64 buffer, the workspace
(:data:`WORKSPACE`), so that a Python-side env step crosses into numba with four
arguments; the vector env keeps one workspace per sub-env, as the rows of a
matrix. Besides the step's settings and buffers, the workspace keeps the books
of the episode so far: its stroke and the sums behind its TFE and stop contacts
(:class:`EpisodeStatistics`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ..plant import kernel as K
from ..plant.kernel import PARAM, load_y, start
from ..rewards import STEP_STATS, wd_reward
from ..sensors import OBS
from .intrinsics import borrowed
from .step import LOOP_STATE, RECORD, WD_SECTIONS, control_step, reset_observer

#: One env's workspace: settings, the episode's books, then the step's buffers.
WORKSPACE = Layout(
    "env workspace",
    ("sample_index", "the episode's current input sample"),
    ("samples_per_step", "input samples per control step"),
    ("sample_period", "Ts, s"),
    ("substeps", "RK4 sub-steps per sample (at least)"),
    ("v_abs_pole", "pole of the v_abs estimator's high-pass"),
    ("x_soft", "soft stroke limit of the reward's stroke term, m"),
    ("wd_scale", "multiplier of the reward's Wd term"),
    ("stop_penalty", "reward weight of the stop penetration, (m/s^2)^2 per mm^2"),
    ("stroke_penalty", "reward weight of the excursion beyond x_soft, (m/s^2)^2 per mm^2"),
    ("episode_x_max", "largest x_rel of the episode so far, m"),
    ("episode_x_min", "smallest x_rel of the episode so far, m"),
    ("statistics_from_sample", "first sample of the steps that the episode's Wd sums count (start-up skip)"),
    ("episode_sum_aw2", "sum of a_w^2 over the counted steps' samples, (m/s^2)^2"),
    ("episode_aw_samples", "samples in that sum"),
    ("episode_contact_steps", "control steps of the episode with a stop contact"),
    ("params", PARAM.size, "the plant's parameters (seat_env.plant.kernel.PARAM)"),
    ("wd_sections", WD_SECTIONS, "the reward's Wd filter (three sos rows)"),
    ("loop_state", LOOP_STATE.size, "sensors, Wd filter, RK4 carry (seat_env.simulate.step.LOOP_STATE)"),
    ("step_stats", STEP_STATS.size, "the last step's statistics (seat_env.rewards.STEP_STATS)"),
    ("obs", OBS.size, "the observation (unclipped)"),
    ("obs_limits", OBS.size, "the sensors' ranges"),
    tail=("plant_state", "the plant's state (seat_env.plant.kernel.STATE)"),
)

_HOT = dict(cache=True)  # strict IEEE, as the kernel (see plant/kernel.py)
_INLINE = dict(cache=True, inline="always")


def workspace_size(state_len: int) -> int:
    return WORKSPACE.plant_state + state_len


def new_workspace(params: np.ndarray, state_len: int, samples_per_step: int, Ts: float, n_sub: int,
                  v_abs_pole: float, x_soft: float, wd_sos: np.ndarray, obs_limits: np.ndarray,
                  reward_weights: tuple[float, float], statistics_from_sample: int) -> np.ndarray:
    """A workspace for plant ``params`` (packed) with a state of ``state_len``
    slots; ``reward_weights``: the default reward's ``(stop_penalty, stroke_penalty)``."""
    W = np.zeros(workspace_size(state_len))
    W[WORKSPACE.samples_per_step], W[WORKSPACE.sample_period], W[WORKSPACE.substeps] = samples_per_step, Ts, n_sub
    W[WORKSPACE.v_abs_pole] = v_abs_pole
    W[WORKSPACE.x_soft] = x_soft
    W[WORKSPACE.wd_scale] = 1.0
    W[WORKSPACE.stop_penalty], W[WORKSPACE.stroke_penalty] = reward_weights
    W[WORKSPACE.statistics_from_sample] = statistics_from_sample
    W[WORKSPACE.slice("wd_sections")] = np.asarray(wd_sos, dtype=float).reshape(WD_SECTIONS)
    W[WORKSPACE.slice("obs_limits")] = obs_limits
    W[WORKSPACE.slice("params")] = params
    return W


def workspace_views(W: np.ndarray) -> dict[str, np.ndarray]:
    """Named numpy views into a workspace (or the rows of a batch of them)."""
    out = {name: W[..., WORKSPACE.slice(name)] for name in
           ("params", "loop_state", "step_stats", "obs", "obs_limits", "plant_state")}
    out["wd_sections"] = W[..., WORKSPACE.slice("wd_sections")].reshape(W.shape[:-1] + (3, 6))
    return out


@dataclass(frozen=True)
class EpisodeStatistics:
    """An episode's figures so far (floats for one env, arrays for a batch).

    ``tfe``: Wd-weighted RMS of the seat over the steps after the start-up skip
    (:data:`seat_env.metrics.SKIP_S`), over that of the episode's base excitation
    (TFE_x); ``s_tx_mm``: stroke used, max - min of x_rel (mm);
    ``stop_contact_steps``: control steps with the seat on a limit stop;
    ``steps``: control steps taken; ``wd_rms_seat``: the numerator of ``tfe``
    (m/s^2)."""

    steps: np.ndarray | int
    tfe: np.ndarray | float
    s_tx_mm: np.ndarray | float
    stop_contact_steps: np.ndarray | int
    wd_rms_seat: np.ndarray | float


def episode_statistics(W: np.ndarray, wd_rms_base) -> EpisodeStatistics:
    """The books of workspace ``W`` (or of each row of a batch) as statistics;
    ``wd_rms_base``: the Wd-weighted RMS of each episode's base excitation."""
    steps = W[..., WORKSPACE.sample_index] // W[..., WORKSPACE.samples_per_step]
    with np.errstate(divide="ignore", invalid="ignore"):
        wd_rms_seat = np.sqrt(W[..., WORKSPACE.episode_sum_aw2] / W[..., WORKSPACE.episode_aw_samples])
        tfe = wd_rms_seat / wd_rms_base
    s_tx = (W[..., WORKSPACE.episode_x_max] - W[..., WORKSPACE.episode_x_min]) * 1e3
    contacts = W[..., WORKSPACE.episode_contact_steps]
    if W.ndim == 1:
        return EpisodeStatistics(int(steps), float(tfe), float(s_tx), int(contacts), float(wd_rms_seat))
    return EpisodeStatistics(steps.astype(np.int64), tfe, s_tx, contacts.astype(np.int64), wd_rms_seat)


@njit(**_INLINE)
def workspace_parts(W):
    """``(P, sos, E, stats, obs, obs_limits, S)``: views of a workspace's blocks."""
    return (W[WORKSPACE.params:WORKSPACE.params_end], W[WORKSPACE.wd_sections:WORKSPACE.wd_sections_end],
            W[WORKSPACE.loop_state:WORKSPACE.loop_state_end], W[WORKSPACE.step_stats:WORKSPACE.step_stats_end],
            W[WORKSPACE.obs:WORKSPACE.obs_end], W[WORKSPACE.obs_limits:WORKSPACE.obs_limits_end],
            W[WORKSPACE.plant_state:])


@njit(**_INLINE)
def _export_obs(obs, hi, out):
    for q in range(OBS.size):
        out[q] = min(hi[q], max(-hi[q], obs[q]))


@njit(**_INLINE)
def _keep_books(W, k0, n, stats):
    """The episode's books after a step from sample ``k0`` over ``n`` samples (its
    samples ``k0+1 .. k0+n``). The Wd sums count the samples from
    ``statistics_from_sample`` on, as :func:`seat_env.metrics.weighted_rms` does on a
    recording: the steps from there, and the last sample of the step that ends on it."""
    W[WORKSPACE.episode_x_max] = max(W[WORKSPACE.episode_x_max], stats[STEP_STATS.x_max])
    W[WORKSPACE.episode_x_min] = min(W[WORKSPACE.episode_x_min], stats[STEP_STATS.x_min])
    first = W[WORKSPACE.statistics_from_sample]
    if k0 >= first:
        W[WORKSPACE.episode_sum_aw2] += stats[STEP_STATS.sum_aw2]
        W[WORKSPACE.episode_aw_samples] += n
    elif k0 + n == first:
        W[WORKSPACE.episode_sum_aw2] += stats[STEP_STATS.last_aw2]
        W[WORKSPACE.episode_aw_samples] += 1
    if stats[STEP_STATS.stop_contact_samples] > 0.0:
        W[WORKSPACE.episode_contact_steps] += 1.0


@njit(**_HOT)
def env_step_record(W, a_base, out, u, rec):
    """One env step on workspace ``W``: hold ``u`` over the next
    ``samples_per_step`` samples, advance the sample index, write the clipped
    observation to ``out`` (float32) and, if ``rec`` has rows (``RECORD.size``
    columns; none: no record), the trajectory of the step's samples. Returns the default reward's
    terms and the step's books: ``(r, r_wd, r_stop, u_applied, stop_contact,
    s_tx_mm)``, s_tx over the episode so far."""
    W, a_base, out = borrowed(W), borrowed(a_base), borrowed(out)
    P, sos, E, stats, obs, hi, S = workspace_parts(W)
    k0 = int(W[WORKSPACE.sample_index])
    n = int(W[WORKSPACE.samples_per_step])
    control_step(S, E, P, a_base, k0, n, u, W[WORKSPACE.sample_period], int(W[WORKSPACE.substeps]), sos,
                 W[WORKSPACE.v_abs_pole], W[WORKSPACE.x_soft], stats, obs, rec)
    W[WORKSPACE.sample_index] = k0 + n
    _export_obs(obs, hi, out)
    _keep_books(W, k0, n, stats)
    r, r_wd, r_stop = wd_reward(stats, W[WORKSPACE.wd_scale], W[WORKSPACE.stop_penalty], W[WORKSPACE.stroke_penalty])
    s_tx_mm = (W[WORKSPACE.episode_x_max] - W[WORKSPACE.episode_x_min]) * 1e3
    return r, r_wd, r_stop, stats[STEP_STATS.u_applied], stats[STEP_STATS.stop_contact_samples] > 0.0, s_tx_mm


@njit(**_HOT)
def env_step(W, a_base, out, u):
    """:func:`env_step_record` without a trajectory. An empty record, not None:
    one compiled step serves both."""
    return env_step_record(W, a_base, out, u, borrowed(np.empty((0, RECORD.size))))


@njit(**_HOT)
def env_reset(W, a_base, out, rec):
    """Plant and sensors at rest at sample 0, the episode's books cleared; row 0
    of ``rec`` (if any) gets t = 0."""
    P, sos, E, stats, obs, hi, S = workspace_parts(W)
    S[:] = 0.0
    W[WORKSPACE.sample_index] = 0.0
    W[WORKSPACE.episode_x_max] = 0.0
    W[WORKSPACE.episode_x_min] = 0.0
    W[WORKSPACE.episode_sum_aw2] = 0.0
    W[WORKSPACE.episode_aw_samples] = 0.0
    W[WORKSPACE.episode_contact_steps] = 0.0
    reset_observer(S, E, P, a_base[0], obs)
    _export_obs(obs, hi, out)
    if rec.shape[0] > 0:
        k1, a_seat, f_mr = start(S, K.p_tuple(P), a_base[0], 0.0)
        K.record_sample(S, load_y(S), a_seat, f_mr, rec, 0)
        rec[0, RECORD.u] = 0.0
