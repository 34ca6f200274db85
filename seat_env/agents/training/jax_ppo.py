"""PPO with the batched rollout and a compiled JAX update.

:class:`JaxPPO` is :class:`~.batched_ppo.BatchedPPO` (SB3's PPO: the policy, its
torch tensors, the rollout, GAE, logs, ``save``, checkpoints, resume) whose
:meth:`~JaxPPO.train` runs the whole update -- every epoch and minibatch, SB3's
loss, gradient clipping and Adam -- as one XLA program
(:func:`.jax_update.make_update`). Before the update the policy's weights and
Adam's moments and step count are read from torch; after it they are written
back, so the torch policy and optimiser are always the state of the run (what
the rollout acts with, what ``save`` writes and a resumed run reads). The
minibatch permutations are SB3's draws (NumPy's global generator, one per
epoch). With gSDE the rollout's forward pass is NumPy's on views of the torch
weights (:meth:`JaxPPO.act`), with SB3's exploration matrices (torch's draws).
The trained policy is SB3's PPO's up to float rounding, which is not bit for
bit: XLA and NumPy order sums differently and their ``tanh`` differs from
torch's in the last bits.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from seat_env.errors import InputError

from .batched_ppo import BatchedPPO

LOG_SQRT_2PI = np.float32(0.5 * np.log(2.0 * np.pi))


def policy_layout(policy):
    """The :class:`~.jax_update.PolicyLayout` of an SB3 ``ActorCriticPolicy``, or an
    ``InputError`` naming what the JAX update does not compute."""
    from stable_baselines3.common.distributions import DiagGaussianDistribution, StateDependentNoiseDistribution
    from stable_baselines3.common.torch_layers import FlattenExtractor

    from .jax_update import PolicyLayout

    index = {id(p): i for i, p in enumerate(policy.parameters())}
    acts = {nn.Tanh: "tanh", nn.ReLU: "relu"}
    activation = policy.activation_fn
    if activation not in acts:
        raise InputError(f"trainer jax: activation {activation.__name__} is not computed (use Tanh or ReLU)")

    def layers(net: nn.Sequential) -> tuple[tuple[int, int], ...]:
        mods = list(net)
        if len(mods) % 2 or not all(isinstance(m, nn.Linear) for m in mods[::2]) \
                or not all(isinstance(m, activation) for m in mods[1::2]):
            raise InputError("trainer jax: the policy's hidden layers must be Linear layers, each followed by "
                             "its activation")
        return tuple((index[id(m.weight)], index[id(m.bias)]) for m in mods[::2])

    dist = policy.action_dist
    if not isinstance(policy.features_extractor, FlattenExtractor):
        raise InputError("trainer jax: only the MlpPolicy's flat observation is computed")
    if isinstance(dist, StateDependentNoiseDistribution):
        if dist.use_expln or not dist.full_std or dist.learn_features or dist.bijector is not None:
            raise InputError("trainer jax: gSDE is computed with full_std, without expln, learnt features "
                             "or a squashed output only")
    elif not isinstance(dist, DiagGaussianDistribution):
        raise InputError(f"trainer jax: the {type(dist).__name__} action distribution is not computed")
    head = (index[id(policy.action_net.weight)], index[id(policy.action_net.bias)])
    value = (index[id(policy.value_net.weight)], index[id(policy.value_net.bias)])
    sde = isinstance(dist, StateDependentNoiseDistribution)
    return PolicyLayout(layers(policy.mlp_extractor.policy_net), layers(policy.mlp_extractor.value_net), head, value,
                        index[id(policy.log_std)], acts[activation], sde, float(dist.epsilon) if sde else 0.0)


class JaxPPO(BatchedPPO):
    """:class:`~.batched_ppo.BatchedPPO` with the update in JAX (module docstring)."""

    def _setup_model(self) -> None:
        from . import jax_update  # noqa: F401  (before SB3 seeds: importing JAX draws from NumPy)

        super()._setup_model()
        group = self.policy.optimizer.param_groups[0]
        if not isinstance(self.policy.optimizer, torch.optim.Adam) or group["weight_decay"] or group["amsgrad"] \
                or group["maximize"]:
            raise InputError("trainer jax: the optimiser must be Adam without weight decay, amsgrad or maximize")
        self.layout = policy_layout(self.policy)
        self._compiled: dict = {}  # one compiled update per UpdateSettings
        self._exploration = None

    def _excluded_save_params(self) -> list[str]:
        """The batched trainer's, and the layout, the compiled updates and the NumPy views
        (rebuilt by ``_setup_model``; SB3 would otherwise pickle them into the zip)."""
        return [*super()._excluded_save_params(), "layout", "_compiled", "_exploration", "_weights"]

    def compiled_update(self):
        """The compiled update for the model's current PPO settings (compiled at the first
        update with them; SB3 reads the settings at every update, so a changed one is taken)."""
        from .jax_update import UpdateSettings, make_update

        group = self.policy.optimizer.param_groups[0]
        n = self.n_steps * self.n_envs
        settings = UpdateSettings(
            n_epochs=int(self.n_epochs), batch_size=int(min(self.batch_size, n)), n_samples=n,
            normalize_advantage=bool(self.normalize_advantage), ent_coef=float(self.ent_coef),
            vf_coef=float(self.vf_coef), max_grad_norm=float(self.max_grad_norm),
            clip_value=self.clip_range_vf is not None,
            target_kl=None if self.target_kl is None else float(self.target_kl),
            beta1=float(group["betas"][0]), beta2=float(group["betas"][1]), eps=float(group["eps"]))
        if settings not in self._compiled:
            self._compiled[settings] = make_update(self.layout, settings)
        return self._compiled[settings]

    def reset_noise(self, n_envs: int) -> None:
        """SB3's new exploration matrices, and NumPy views of them and of the weights
        for :meth:`act` (the update writes the weights in place)."""
        super().reset_noise(n_envs)
        self._exploration = self.policy.action_dist.exploration_matrices.detach().numpy()
        self._weights = [p.detach().numpy() for p in self.policy.parameters()]

    def act(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """SB3's forward pass in NumPy with gSDE: ``a = mu + latent_pi @ E`` with the
        sub-env's exploration matrix ``E``, the value, and ``log N(a; mu, sigma)`` with
        ``sigma^2 = latent_pi^2 @ exp(log_std)^2 + epsilon``; without gSDE or for a
        single sub-env, torch's."""
        lay = self.layout
        if not lay.sde or self._exploration is None or len(self._exploration) != len(obs) or len(obs) == 1:
            return super().act(obs)  # one row: SB3 samples from its single exploration matrix instead
        w = self._weights
        act = np.tanh if lay.activation == "tanh" else (lambda x: np.maximum(x, 0.0))
        latent_pi = latent_vf = obs.numpy()
        for i, j in lay.pi_layers:
            latent_pi = act(latent_pi @ w[i].T + w[j])
        for i, j in lay.vf_layers:
            latent_vf = act(latent_vf @ w[i].T + w[j])
        i, j = lay.action_head
        noise = np.einsum("ek,eka->ea", latent_pi, self._exploration)
        actions = latent_pi @ w[i].T + w[j] + noise
        i, j = lay.value_head
        values = (latent_vf @ w[i].T + w[j])[:, 0]
        variance = (latent_pi * latent_pi) @ np.exp(2.0 * w[lay.log_std]) + np.float32(lay.sde_epsilon)
        log_prob = np.sum(-0.5 * noise * noise / variance - 0.5 * np.log(variance) - LOG_SQRT_2PI, axis=1)
        return (torch.from_numpy(actions), torch.from_numpy(values),
                torch.from_numpy(log_prob))

    def adam_state(self) -> tuple[list[np.ndarray], list[np.ndarray], float]:
        """Adam's first and second moments of every parameter and its step count
        (zeros before the first step)."""
        state = self.policy.optimizer.state
        params = list(self.policy.parameters())
        if not state:
            zeros = [np.zeros(p.shape, np.float32) for p in params]
            return zeros, [z.copy() for z in zeros], 0.0
        return ([state[p]["exp_avg"].numpy() for p in params], [state[p]["exp_avg_sq"].numpy() for p in params],
                float(state[params[0]]["step"]))

    def set_adam_state(self, m, v, step: float) -> None:
        """Write Adam's moments and step count into the torch optimiser (the state its
        ``state_dict`` saves)."""
        state = self.policy.optimizer.state
        for p, mi, vi in zip(self.policy.parameters(), m, v):
            state[p] = {"step": torch.tensor(step, dtype=torch.float32), "exp_avg": torch.tensor(np.asarray(mi)),
                        "exp_avg_sq": torch.tensor(np.asarray(vi))}

    def minibatch_orders(self, n: int) -> tuple[np.ndarray, list]:
        """One permutation of the ``n`` samples per epoch, SB3's draws from NumPy's global
        generator, and the generator's state after each draw (SB3 draws an epoch's
        permutation only when the epoch runs: :meth:`train` winds the generator back
        to the last epoch run when ``target_kl`` stops the update early)."""
        perms, states = [], []
        for _ in range(self.n_epochs):
            perms.append(np.random.permutation(n))
            states.append(np.random.get_state())
        return np.stack(perms).astype(np.int32), states

    def train(self) -> None:
        """``n_epochs`` passes over the rollout in minibatches of ``batch_size`` in one
        compiled call; SB3's logs."""
        policy = self.policy
        policy.set_training_mode(True)
        self._update_learning_rate(policy.optimizer)
        lr = float(policy.optimizer.param_groups[0]["lr"])
        progress = self._current_progress_remaining
        clip_range = float(self.clip_range(progress))
        clip_range_vf = None if self.clip_range_vf is None else float(self.clip_range_vf(progress))
        data = {k: t.numpy() for k, t in self.rollout.flat().items()}
        perms, rng_states = self.minibatch_orders(data["values"].shape[0])
        params = [p.detach().numpy() for p in policy.parameters()]
        m, v, step = self.adam_state()
        out = self.compiled_update()(params, m, v, np.float32(step), data, perms, np.float32(lr),
                                     np.float32(clip_range), np.float32(clip_range_vf or 0.0))
        new_params, m, v, step, sums, count, kl, last_loss, epochs = out
        if int(epochs) < self.n_epochs:
            np.random.set_state(rng_states[int(epochs) - 1])
        with torch.no_grad():
            for p, value in zip(policy.parameters(), new_params):
                p.copy_(torch.from_numpy(np.array(value)))
        self.set_adam_state(m, v, float(step))
        self._n_updates += int(epochs)
        means = torch.from_numpy(np.asarray(sums) / max(float(count), 1.0))
        self.log_update(means, float(kl), float(last_loss), clip_range, clip_range_vf)
