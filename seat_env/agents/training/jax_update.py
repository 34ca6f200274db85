"""PPO's update (SB3's loss, gradient clipping and Adam) as one compiled JAX function.

:func:`make_update` builds, for one policy layout and one set of PPO settings, a
function that runs all ``n_epochs`` passes over a rollout in minibatches as a
single XLA program (``jax.lax.scan`` over epochs and minibatches): no Python,
autograd or optimiser call per gradient step. Its arithmetic is SB3's
(:meth:`seat_env.agents.training.batched_ppo.BatchedPPO.train`):

- the policy: tanh or ReLU layers for the actor and the critic (SB3's
  ``MlpExtractor``), a linear action head and value head, and SB3's Gaussian
  (state-independent ``log_std``) or gSDE distribution (``full_std``, no
  ``expln``, features not learnt: the noise variance is
  ``(latent_pi**2) @ exp(log_std)**2 + epsilon`` with ``latent_pi`` held constant);
- the loss: per-minibatch advantage normalisation, the clipped surrogate, the
  (optionally clipped) value loss, the entropy term;
- ``clip_grad_norm_`` over all parameters, then torch's ``Adam`` (bias-corrected
  moments, ``eps`` added to the corrected root), one step count for all tensors;
- ``target_kl``: a minibatch whose approximate KL exceeds 1.5 ``target_kl``
  is counted in the statistics and ends the update without its step.

Parameters and moments are lists of arrays in the policy's ``parameters()``
order. This module imports JAX; nothing in ``seat_env`` imports it but the JAX
trainer.
"""

from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass
from typing import Callable, NamedTuple

import jax
import jax.numpy as jnp

LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


@dataclass(frozen=True)
class PolicyLayout:
    """Where each tensor of the policy sits in its parameter list."""

    pi_layers: tuple[tuple[int, int], ...]   # (weight, bias) indices of the actor's hidden layers
    vf_layers: tuple[tuple[int, int], ...]   # the critic's
    action_head: tuple[int, int]
    value_head: tuple[int, int]
    log_std: int
    activation: str                          # "tanh" or "relu"
    sde: bool                                # gSDE (True) or a state-independent Gaussian
    sde_epsilon: float = 1e-6                # gSDE's variance floor (SB3's StateDependentNoiseDistribution.epsilon)


@dataclass(frozen=True)
class UpdateSettings:
    """PPO's constants of one run (those that change the compiled program)."""

    n_epochs: int
    batch_size: int
    n_samples: int
    normalize_advantage: bool
    ent_coef: float
    vf_coef: float
    max_grad_norm: float
    clip_value: bool
    target_kl: float | None
    beta1: float
    beta2: float
    eps: float


def _mlp(params, layers, x, act):
    for w, b in layers:
        x = act(x @ params[w].T + params[b])
    return x


def evaluate_actions(params, layout: PolicyLayout, obs, actions):
    """Values, log-probabilities and entropies of ``actions`` under the policy
    (SB3's ``ActorCriticPolicy.evaluate_actions``)."""
    act = jnp.tanh if layout.activation == "tanh" else jax.nn.relu
    latent_pi = _mlp(params, layout.pi_layers, obs, act)
    latent_vf = _mlp(params, layout.vf_layers, obs, act)
    w, b = layout.action_head
    mean = latent_pi @ params[w].T + params[b]
    w, b = layout.value_head
    values = (latent_vf @ params[w].T + params[b])[:, 0]
    log_std = params[layout.log_std]
    if layout.sde:
        variance = jax.lax.stop_gradient(latent_pi) ** 2 @ jnp.exp(log_std) ** 2
        log_sigma = 0.5 * jnp.log(variance + layout.sde_epsilon)
    else:
        log_sigma = jnp.broadcast_to(log_std, mean.shape)
    z = (actions - mean) * jnp.exp(-log_sigma)
    log_prob = jnp.sum(-0.5 * z * z - log_sigma - LOG_SQRT_2PI, axis=1)
    entropy = jnp.sum(0.5 + LOG_SQRT_2PI + log_sigma, axis=1)
    return values, log_prob, entropy


def _loss(params, layout, s: UpdateSettings, mb, clip_range, clip_range_vf):
    """SB3's PPO loss of one minibatch and its statistics (policy, value and entropy
    losses, clip fraction, approximate KL)."""
    values, log_prob, entropy = evaluate_actions(params, layout, mb["obs"], mb["actions"])
    advantages = mb["advantages"]
    if s.normalize_advantage and advantages.shape[0] > 1:
        advantages = (advantages - advantages.mean()) / (jnp.std(advantages, ddof=1) + 1e-8)
    log_ratio = log_prob - mb["log_probs"]
    ratio = jnp.exp(log_ratio)
    clipped = jnp.clip(ratio, 1 - clip_range, 1 + clip_range)
    policy_loss = -jnp.mean(jnp.minimum(advantages * ratio, advantages * clipped))
    if s.clip_value:
        values = mb["values"] + jnp.clip(values - mb["values"], -clip_range_vf, clip_range_vf)
    value_loss = jnp.mean((mb["returns"] - values) ** 2)
    entropy_loss = -jnp.mean(entropy)
    loss = policy_loss + s.ent_coef * entropy_loss + s.vf_coef * value_loss
    clip_fraction = jnp.mean((jnp.abs(ratio - 1) > clip_range).astype(jnp.float32))
    approx_kl = jnp.mean((ratio - 1) - log_ratio)
    stats = jax.lax.stop_gradient(jnp.stack([policy_loss, value_loss, entropy_loss, clip_fraction, approx_kl]))
    return loss, stats


def _adam(params, grads, m, v, step, lr, s: UpdateSettings):
    """``clip_grad_norm_(max_grad_norm)`` then one step of torch's Adam."""
    total = jnp.sqrt(sum(jnp.sum(g * g) for g in grads))
    scale = jnp.minimum(s.max_grad_norm / (total + 1e-6), 1.0)
    step = step + 1.0
    # 1 - beta**t as -expm1(t log beta): torch computes it in double, and in float32 the plain form
    # is off by ~1e-5 relative for the first thousand steps
    step_size = lr / -jnp.expm1(step * math.log(s.beta1))
    root_correction = jnp.sqrt(-jnp.expm1(step * math.log(s.beta2)))
    new_p, new_m, new_v = [], [], []
    for p, g, mi, vi in zip(params, grads, m, v):
        g = g * scale
        mi = mi + (1.0 - s.beta1) * (g - mi)
        vi = s.beta2 * vi + (1.0 - s.beta2) * g * g
        new_p.append(p - step_size * mi / (jnp.sqrt(vi) / root_correction + s.eps))
        new_m.append(mi)
        new_v.append(vi)
    return new_p, new_m, new_v, step


def start_cpu_backend_on_one_thread() -> None:
    """Start JAX's CPU backend with a one-thread compute pool (Linux).

    XLA sizes the pool from the process's CPU affinity at the backend's start (the
    way JAX's maintainers give to limit it, jax-ml/jax#1539); on two threads this
    update's small matrix products cost more CPU and more wall time than on one
    (docs/training-speed.md). The affinity is narrowed for the start only and then
    given back to the calling thread and to every thread the start created. Where
    the backend was started before (JAX used earlier in the process), or on a system
    without per-thread affinities (macOS, Windows), the pool stays XLA's default:
    the results are the same, only slower."""
    try:
        mask = os.sched_getaffinity(0)
        before = set(os.listdir("/proc/self/task"))
    except (AttributeError, OSError):  # no sched_getaffinity, or no /proc
        jax.devices("cpu")
        return
    os.sched_setaffinity(0, {min(mask)})
    try:
        jax.devices("cpu")
    finally:
        for tid in {str(threading.get_native_id()), *(set(os.listdir("/proc/self/task")) - before)}:
            try:
                os.sched_setaffinity(int(tid), mask)
            except OSError:  # a thread that has ended since
                pass


class _Carry(NamedTuple):
    """What the update carries from one minibatch to the next."""

    params: list
    m: list                 # Adam's first moments
    v: list                 # Adam's second moments
    step: jax.Array         # Adam's step count
    sums: jax.Array         # the five statistics summed over the minibatches run
    count: jax.Array        # minibatches run
    kl_sum: jax.Array       # approximate KL summed over the current epoch's minibatches
    kl_count: jax.Array
    active: jax.Array       # False once target_kl has stopped the update
    last_loss: jax.Array
    epochs: jax.Array       # epochs begun


def make_update(layout: PolicyLayout, s: UpdateSettings) -> Callable:
    """The compiled update ``(params, m, v, step, data, perms, lr, clip_range,
    clip_range_vf) -> (params, m, v, step, sums, count, last_kl_mean, last_loss,
    epochs_run)``; ``data``: the flattened rollout (``obs``, ``actions``,
    ``values``, ``log_probs``, ``advantages``, ``returns``), ``perms``: one
    permutation of the samples per epoch, shape ``(n_epochs, n_samples)``. Starts JAX's
    CPU backend if it has not started (:func:`start_cpu_backend_on_one_thread`)."""
    start_cpu_backend_on_one_thread()
    grad_fn = jax.value_and_grad(_loss, has_aux=True)
    n_full, rest = divmod(s.n_samples, s.batch_size)
    kl_limit = None if s.target_kl is None else 1.5 * s.target_kl

    def minibatch_step(c: _Carry, idx, data, lr, clip_range, clip_range_vf) -> _Carry:
        mb = {k: x[idx] for k, x in data.items()}
        (loss, stats), grads = grad_fn(c.params, layout, s, mb, clip_range, clip_range_vf)
        params, m, v, step = _adam(c.params, grads, c.m, c.v, c.step, lr, s)
        if kl_limit is None:  # every minibatch runs and steps
            return c._replace(params=params, m=m, v=v, step=step, sums=c.sums + stats, count=c.count + 1.0,
                              kl_sum=c.kl_sum + stats[4], kl_count=c.kl_count + 1.0, last_loss=loss)
        # with target_kl: the minibatch over the limit is counted and not stepped, and those after it count
        # for nothing; a NaN KL steps, as in SB3 (NaN > limit is false)
        on = c.active.astype(jnp.float32)
        stepping = c.active & ~(stats[4] > kl_limit)

        def keep(new, old):
            return [jnp.where(stepping, a, b) for a, b in zip(new, old)]

        return c._replace(params=keep(params, c.params), m=keep(m, c.m), v=keep(v, c.v),
                          step=jnp.where(stepping, step, c.step), sums=c.sums + on * stats, count=c.count + on,
                          kl_sum=c.kl_sum + on * stats[4], kl_count=c.kl_count + on, active=stepping,
                          last_loss=jnp.where(c.active, loss, c.last_loss))

    def update(params, m, v, step, data, perms, lr, clip_range, clip_range_vf):
        def body(c, idx):
            return minibatch_step(c, idx, data, lr, clip_range, clip_range_vf), None

        def epoch(c: _Carry, perm):
            c = c._replace(epochs=c.epochs + c.active.astype(jnp.int32),  # the KL logged is the last epoch's
                           kl_sum=jnp.where(c.active, 0.0, c.kl_sum), kl_count=jnp.where(c.active, 0.0, c.kl_count))
            c, _ = jax.lax.scan(body, c, perm[:n_full * s.batch_size].reshape(n_full, s.batch_size))
            if rest:  # a last, shorter minibatch, as SB3's
                c, _ = body(c, perm[n_full * s.batch_size:])
            return c, None

        zero = jnp.float32(0)
        c = _Carry(params, m, v, step, jnp.zeros(5, jnp.float32), zero, zero, zero, jnp.bool_(True), zero,
                   jnp.int32(0))
        c, _ = jax.lax.scan(epoch, c, perms)
        return c.params, c.m, c.v, c.step, c.sums, c.count, c.kl_sum / jnp.maximum(c.kl_count, 1.0), c.last_loss, \
            c.epochs

    return jax.jit(update)
