"""PPO on the native vector env with whole-batch rollouts and updates.

:class:`BatchedPPO` is Stable-Baselines3's :class:`~stable_baselines3.PPO` -- the
same policy class and tensors, optimiser, losses, logger keys, ``save`` and
``set_parameters`` -- with its two loops rewritten for a batched env:

- **rollout** (:meth:`BatchedPPO.collect_rollouts`): the policy's input, action,
  value and log-probability of every sub-env go straight into preallocated
  ``(n_steps, n_envs, ...)`` tensors; the env is stepped through
  :meth:`seat_env.sb3.SB3VecEnv.step_arrays` (arrays, no list of per-env info
  dicts), and the time-limit bootstrap ``r += gamma V(s_last)`` is SB3's, one
  value call per row that ended;
- **advantages** (:func:`gae`): GAE(lambda) over whole rows of sub-envs, SB3's
  recursion and its ``returns = advantages + values``;
- **update** (:meth:`BatchedPPO.train`): minibatches are index tensors into the
  flattened rollout, the clipped surrogate, value and entropy losses are SB3's,
  and the statistics SB3 logs are summed as tensors and read once per update.

The random draws are SB3's, in SB3's order (gSDE's exploration matrices every
``sde_sample_freq`` steps, the minibatch permutation from NumPy's global generator), and the rollout is
flattened sub-env major as SB3's buffer is: under the same seed and
hyper-parameters the trained policy is SB3's PPO's up to float rounding
(tested). No per-env info dicts are built during the rollout (SB3 reads them only
for Monitor episode statistics, which this env's adapter does not produce).
"""

from __future__ import annotations

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.utils import explained_variance


def gae(rewards: torch.Tensor, values: torch.Tensor, episode_starts: torch.Tensor, last_values: torch.Tensor,
        last_dones: torch.Tensor, gamma: float, gae_lambda: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Advantages and TD(lambda) returns of a rollout, shape ``(n_steps, n_envs)``
    each (the recursion of SB3's ``RolloutBuffer.compute_returns_and_advantage``).

    ``episode_starts[t]``: sub-env's step ``t`` began an episode; ``last_values``,
    ``last_dones``: the value of the observation after the last step and whether
    that step ended an episode."""
    n_steps = rewards.shape[0]
    advantages = torch.empty_like(rewards)
    last_gae = torch.zeros_like(last_values)
    next_values, next_non_terminal = last_values, 1.0 - last_dones
    for t in range(n_steps - 1, -1, -1):
        delta = rewards[t] + gamma * next_values * next_non_terminal - values[t]
        last_gae = delta + (gamma * gae_lambda) * next_non_terminal * last_gae
        advantages[t] = last_gae
        next_values, next_non_terminal = values[t], 1.0 - episode_starts[t]
    return advantages, advantages + values


class Rollout:
    """The rollout tensors of ``n_steps`` steps of ``n_envs`` sub-envs."""

    def __init__(self, n_steps: int, n_envs: int, obs_dim: int, act_dim: int):
        z = torch.zeros
        self.obs = z((n_steps, n_envs, obs_dim))
        self.actions = z((n_steps, n_envs, act_dim))
        self.rewards = z((n_steps, n_envs))
        self.episode_starts = z((n_steps, n_envs))
        self.values = z((n_steps, n_envs))
        self.log_probs = z((n_steps, n_envs))
        self.advantages = z((n_steps, n_envs))
        self.returns = z((n_steps, n_envs))

    def flat(self) -> dict[str, torch.Tensor]:
        """The rollout with sub-envs and steps in one axis, sub-env major (the order
        of SB3's ``RolloutBuffer``, so that the same permutation picks the same samples)."""
        n = self.rewards.numel()

        def f(t: torch.Tensor) -> torch.Tensor:
            return t.transpose(0, 1).reshape(n, *t.shape[2:])

        return {"obs": f(self.obs), "actions": f(self.actions), "values": f(self.values),
                "log_probs": f(self.log_probs), "advantages": f(self.advantages), "returns": f(self.returns)}


class BatchedPPO(PPO):
    """SB3's PPO with batched rollouts and updates (module docstring). Needs a
    :class:`seat_env.sb3.SB3VecEnv` and a Box action space."""

    def _setup_model(self) -> None:
        super()._setup_model()
        if not isinstance(self.action_space, spaces.Box):
            raise ValueError("BatchedPPO acts in a Box action space")
        obs_dim = int(np.prod(self.observation_space.shape))
        self.rollout_buffer = None  # SB3's, replaced by the rollout tensors (the same size)
        self.rollout = Rollout(self.n_steps, self.n_envs, obs_dim, int(np.prod(self.action_space.shape)))
        self._low = self.action_space.low.astype(np.float32)
        self._high = self.action_space.high.astype(np.float32)

    def _excluded_save_params(self) -> list[str]:
        """SB3's, and the rollout tensors and action bounds, which ``_setup_model`` rebuilds
        (SB3 would otherwise serialise them into the zip's ``data``)."""
        return [*super()._excluded_save_params(), "rollout", "_low", "_high"]

    def learn(self, *args, **kwargs):
        # torch.distributions checks every Normal's arguments unless told not to (the values are the same);
        # torch's default, checks on unless Python runs with -O, is restored afterwards
        torch.distributions.Distribution.set_default_validate_args(False)
        try:
            return super().learn(*args, **kwargs)
        finally:
            torch.distributions.Distribution.set_default_validate_args(__debug__)

    # ------------------------------------------------------------------ rollout
    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps: int) -> bool:
        """``n_rollout_steps`` steps of every sub-env into :attr:`rollout`, then GAE
        (SB3's ``collect_rollouts`` on whole batches; ``rollout_buffer`` is unused)."""
        ro, policy = self.rollout, self.policy
        policy.set_training_mode(False)
        if self.use_sde:
            self.reset_noise(env.num_envs)
        callback.on_rollout_start()
        obs = torch.as_tensor(self._last_obs)
        starts = torch.as_tensor(self._last_episode_starts, dtype=torch.float32)
        for step in range(n_rollout_steps):
            if self.use_sde and self.sde_sample_freq > 0 and step % self.sde_sample_freq == 0:
                self.reset_noise(env.num_envs)
            actions, values, log_probs = self.act(obs)
            new_obs, rewards, dones, truncated, last_obs, _ = env.step_arrays(self.volts(env, actions))
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            rewards = torch.from_numpy(rewards)
            for i in np.flatnonzero(truncated):  # a time limit is not a terminal state: bootstrap with the value there
                with torch.no_grad():  # one row per call, as SB3 does (a batched call rounds differently)
                    rewards[i] += self.gamma * policy.predict_values(torch.as_tensor(last_obs[i:i + 1]))[0, 0]
            ro.obs[step], ro.actions[step], ro.rewards[step] = obs, actions, rewards
            ro.episode_starts[step], ro.values[step], ro.log_probs[step] = starts, values, log_probs
            obs = torch.as_tensor(new_obs)
            starts = torch.as_tensor(dones, dtype=torch.float32)
        self._last_obs, self._last_episode_starts = new_obs, dones
        with torch.no_grad():
            last_values = policy.predict_values(obs).flatten()
        ro.advantages[:], ro.returns[:] = gae(ro.rewards, ro.values, ro.episode_starts, last_values, starts,
                                              self.gamma, self.gae_lambda)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def reset_noise(self, n_envs: int) -> None:
        """New gSDE exploration matrices, one per sub-env (SB3's draw)."""
        self.policy.reset_noise(n_envs)

    def act(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The policy's sampled actions, values (flat) and log-probabilities for every
        sub-env (SB3's forward pass)."""
        with torch.no_grad():
            actions, values, log_probs = self.policy(obs)
        return actions, values.flatten(), log_probs

    def volts(self, env, actions: torch.Tensor) -> np.ndarray:
        """The env's voltages for the policy's actions: clipped to the action space
        (as SB3 clips an unbounded Gaussian's sample), then the adapter's rescale."""
        return env.volts(np.clip(actions.numpy(), self._low, self._high))

    # ------------------------------------------------------------------ update
    def train(self) -> None:
        """``n_epochs`` passes over the rollout in minibatches of ``batch_size``:
        SB3's PPO loss, optimiser step and logs."""
        policy = self.policy
        policy.set_training_mode(True)
        self._update_learning_rate(policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)
        clip_range_vf = None if self.clip_range_vf is None else self.clip_range_vf(self._current_progress_remaining)
        data = self.rollout.flat()
        n = data["values"].numel()
        sums = torch.zeros(5)  # policy, value, entropy losses, clip fraction, approx KL
        count = 0
        continue_training = True
        for epoch in range(self.n_epochs):
            kl_sum, kl_count = torch.zeros(()), 0
            for idx in torch.from_numpy(np.random.permutation(n)).split(self.batch_size):  # SB3's draw
                loss, stats = self.minibatch_loss({k: v[idx] for k, v in data.items()}, clip_range, clip_range_vf)
                sums += stats
                count += 1
                kl_sum += stats[4]
                kl_count += 1
                if self.target_kl is not None and float(stats[4]) > 1.5 * self.target_kl:
                    continue_training = False
                    break
                policy.optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(policy.parameters(), self.max_grad_norm)
                policy.optimizer.step()
            self._n_updates += 1
            if not continue_training:
                break
        self.log_update(sums / count, float(kl_sum / kl_count), float(loss.detach()), clip_range, clip_range_vf)

    def minibatch_loss(self, mb: dict[str, torch.Tensor], clip_range: float, clip_range_vf: float | None):
        """SB3's PPO loss on one minibatch and its statistics (policy, value and
        entropy losses, clip fraction, approximate KL) as one tensor."""
        values, log_prob, entropy = self.policy.evaluate_actions(mb["obs"], mb["actions"])
        values = values.flatten()
        advantages = mb["advantages"]
        if self.normalize_advantage and len(advantages) > 1:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        log_ratio = log_prob - mb["log_probs"]
        ratio = torch.exp(log_ratio)
        clipped = torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
        policy_loss = -torch.min(advantages * ratio, advantages * clipped).mean()
        if clip_range_vf is not None:
            values = mb["values"] + torch.clamp(values - mb["values"], -clip_range_vf, clip_range_vf)
        value_loss = torch.nn.functional.mse_loss(mb["returns"], values)
        entropy_loss = -torch.mean(-log_prob) if entropy is None else -torch.mean(entropy)
        loss = policy_loss + self.ent_coef * entropy_loss + self.vf_coef * value_loss
        with torch.no_grad():
            clip_fraction = torch.mean((torch.abs(ratio - 1) > clip_range).float())
            approx_kl = torch.mean((ratio - 1) - log_ratio)
            stats = torch.stack([policy_loss, value_loss, entropy_loss, clip_fraction, approx_kl]).detach()
        return loss, stats

    def log_update(self, means: torch.Tensor, approx_kl: float, last_loss: float, clip_range: float,
                   clip_range_vf: float | None) -> None:
        """The ``train/*`` records of SB3's PPO."""
        pg, vf, ent, clip_fraction, _ = means.tolist()
        ro = self.rollout
        self.logger.record("train/entropy_loss", ent)
        self.logger.record("train/policy_gradient_loss", pg)
        self.logger.record("train/value_loss", vf)
        self.logger.record("train/approx_kl", approx_kl)
        self.logger.record("train/clip_fraction", clip_fraction)
        self.logger.record("train/loss", last_loss)
        self.logger.record("train/explained_variance",
                           explained_variance(ro.values.flatten().numpy(), ro.returns.flatten().numpy()))
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", torch.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
        if clip_range_vf is not None:
            self.logger.record("train/clip_range_vf", clip_range_vf)
