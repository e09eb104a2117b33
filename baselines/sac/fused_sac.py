"""SAC's gradient step as one graph: one backward pass and one optimiser step for all its losses.

SB3's `SAC.train` makes three passes per gradient step: the temperature's loss and step, the
critics' loss, backward and step, then the actor's loss (read through the *updated* critics),
backward and step. On a CPU these networks are small (two hidden layers of 256), and the step's
time goes to the few hundred small torch calls around the matrix products rather than to the
products themselves (docs/benchmarks.md, "Trainer speed"). `FusedSAC` computes the same three
losses on one minibatch in one graph and calls ``backward`` once:

* the critics regress on the same soft Bellman target (target critics, the current actor at s',
  the temperature before its step);
* the actor's loss reads the critics through *detached* weights, so it reaches only the actor;
  unlike SB3's, it reads them before their step of this gradient step (as in the fused skill
  learner of `primitives.agent`);
* the temperature's loss is SB3's.

The hidden layers run in ``compute_dtype``: bf16 in `FusedBF16SAC`, for CPUs with AMX (each
weight is cast once per gradient step, where autocast casts each use), fp32 in `FusedSAC`. The
output layers (the actor's heads, each critic's last layer), the losses, the weights and Adam's
state stay fp32, so a saved model is an ordinary SAC model (`SAC.load` reads it). The networks
must be SB3's MLPs with ReLU (its ``MlpPolicy`` / ``MultiInputPolicy`` with the default
``activation_fn``, without gSDE); anything else raises a ``TypeError`` when the model is built.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN
from torch import nn
from torch.nn import functional as F

#: A ReLU MLP as (hidden layers, output layer); a layer is its (weight, bias).
Layers = list[tuple[torch.Tensor, torch.Tensor]]


def hidden_layers(sequence: nn.Sequential, *, with_output: bool) -> list[nn.Linear]:
    """The Linear layers of SB3's ``Linear, ReLU, ..., [Linear]`` MLP; a TypeError for anything else."""
    modules = list(sequence)
    linears = modules[0::2]
    activations = modules[1::2]
    shape_ok = all(isinstance(m, nn.Linear) for m in linears) and all(
        isinstance(m, nn.ReLU) for m in activations)
    expected = len(activations) + 1 if with_output else len(activations)
    if not shape_ok or len(linears) != expected:
        raise TypeError("FusedSAC needs SB3's ReLU MLPs (Linear, ReLU, ...), got "
                        + ", ".join(type(m).__name__ for m in modules))
    return linears


def _hidden_and_head(sequence: nn.Sequential) -> tuple[list[nn.Linear], nn.Linear]:
    *hidden, head = hidden_layers(sequence, with_output=True)
    return hidden, head


def relu_mlp(x: torch.Tensor, layers: Layers) -> torch.Tensor:
    """``x`` through ``layers`` with a ReLU after each, in their dtype."""
    for weight, bias in layers:
        x = torch.relu(torch.addmm(bias, x, weight.t()))
    return x


def squashed_gaussian_sample(mean: torch.Tensor, log_std: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """SB3's `SquashedDiagGaussianDistribution.log_prob_from_params` without its distribution
    objects: a reparameterised tanh-Gaussian action and its log-probability ``(batch, 1)``, with
    SB3's draw (``normal_`` on a new tensor, as `torch.distributions.Normal.rsample`) and SB3's
    correction ``log(1 - tanh(u)^2 + 1e-6)``."""
    noise = torch.empty_like(mean).normal_()
    actions = torch.tanh(mean + noise * log_std.exp())
    log_prob = (-0.5 * noise.square() - log_std - _HALF_LOG_2PI).sum(dim=1, keepdim=True)
    return actions, log_prob - torch.log(1.0 - actions.square() + _SQUASH_EPSILON).sum(dim=1, keepdim=True)


_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)
#: SB3's epsilon in the squashing correction (`SquashedDiagGaussianDistribution`).
_SQUASH_EPSILON = 1e-6


#: Modules whose output depends on the training mode.
_MODE_DEPENDENT = (nn.modules.batchnorm._NormBase, nn.modules.dropout._DropoutNd)


def _mode_free(policy: nn.Module):
    """``set_training_mode`` for a policy whose modules ignore the mode: it records it only."""
    def set_training_mode(mode: bool) -> None:
        policy.training = mode

    return set_training_mode


class FusedSAC(SAC):
    """SAC whose gradient steps are fused (see the module docstring); hidden layers in fp32."""

    #: The dtype of the hidden layers' matrix products.
    compute_dtype: ClassVar[torch.dtype] = torch.float32

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.use_sde:
            raise TypeError("FusedSAC does not support gSDE (use_sde)")
        actor = self.actor
        self._actor_hidden = hidden_layers(actor.latent_pi, with_output=False)
        self._actor_heads = [actor.mu, actor.log_std]
        # Each critic as (its hidden layers, its output layer).
        self._critic_nets = [_hidden_and_head(q) for q in self.critic.q_networks]
        self._target_nets = [_hidden_and_head(q) for q in self.critic_target.q_networks]
        self._online = list(self.critic.parameters())
        self._target = list(self.critic_target.parameters())
        # SB3 switches the policy's training mode at every train() and every predict(), twice a
        # skill choice, and each switch walks every module (about 0.2 ms); in these networks
        # (Linear, ReLU, parameter-free feature extractors) the mode changes nothing.
        if not any(isinstance(m, _MODE_DEPENDENT) for m in self.policy.modules()):
            self.policy.set_training_mode = _mode_free(self.policy)

    # --- the losses of one minibatch ----------------------------------------------------------
    def _cast(self, linears: list[nn.Linear]) -> Layers:
        dtype = self.compute_dtype
        return [(layer.weight.to(dtype), layer.bias.to(dtype)) for layer in linears]

    def _policy(self, features: torch.Tensor, hidden: Layers) -> tuple[torch.Tensor, torch.Tensor]:
        """An action drawn by the actor and its log-probability, ``(batch, act)`` and ``(batch, 1)``."""
        latent = relu_mlp(features.to(self.compute_dtype), hidden).float()
        mu, log_std_head = self._actor_heads
        mean = F.linear(latent, mu.weight, mu.bias)
        log_std = torch.clamp(F.linear(latent, log_std_head.weight, log_std_head.bias),
                              LOG_STD_MIN, LOG_STD_MAX)
        return squashed_gaussian_sample(mean, log_std)

    def _q_values(self, q_input: torch.Tensor, nets: list[tuple[Layers, nn.Linear]],
                  detach: bool = False) -> torch.Tensor:
        """Every critic's Q-value, ``(batch, n_critics)``; ``detach``: through detached weights."""
        x = q_input.to(self.compute_dtype)
        values = []
        for hidden, head in nets:
            if detach:
                hidden = [(w.detach(), b.detach()) for w, b in hidden]
            weight, bias = (head.weight.detach(), head.bias.detach()) if detach else (head.weight, head.bias)
            values.append(F.linear(relu_mlp(x, hidden).float(), weight, bias))
        return torch.cat(values, dim=1)

    def fused_losses(self, data) -> tuple[torch.Tensor, torch.Tensor]:
        """The sum of the critics', the actor's and the temperature's losses on the minibatch
        ``data`` (SB3's replay samples), and those losses with the temperature, detached."""
        actor_hidden = self._cast(self._actor_hidden)
        critics = [(self._cast(hidden), head) for hidden, head in self._critic_nets]
        actor_features = self.actor.extract_features(data.observations, self.actor.features_extractor)
        actions_pi, log_prob = self._policy(actor_features, actor_hidden)

        if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
            ent_coef = torch.exp(self.log_ent_coef.detach())
            ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
        else:
            ent_coef = self.ent_coef_tensor
            ent_coef_loss = torch.zeros(())

        discounts = data.discounts if data.discounts is not None else self.gamma
        with torch.no_grad():
            next_features = self.actor.extract_features(data.next_observations,
                                                        self.actor.features_extractor)
            next_actions, next_log_prob = self._policy(next_features, actor_hidden)
            targets = [(self._cast(hidden), head) for hidden, head in self._target_nets]
            next_critic_features = self.critic_target.extract_features(
                data.next_observations, self.critic_target.features_extractor)
            next_q = self._q_values(torch.cat([next_critic_features, next_actions], dim=1), targets)
            next_q = next_q.min(dim=1, keepdim=True).values - ent_coef * next_log_prob
            target_q = data.rewards + (1 - data.dones) * discounts * next_q

        with torch.set_grad_enabled(not self.critic.share_features_extractor):
            critic_features = self.critic.extract_features(data.observations,
                                                           self.critic.features_extractor)
        current_q = self._q_values(torch.cat([critic_features, data.actions], dim=1), critics)
        squared_errors = F.mse_loss(current_q, target_q.expand_as(current_q), reduction="none")
        critic_loss = 0.5 * squared_errors.mean(0).sum()  # SB3's: half the sum of each critic's MSE

        q_pi = self._q_values(torch.cat([critic_features.detach(), actions_pi], dim=1), critics,
                              detach=True)
        actor_loss = (ent_coef * log_prob - q_pi.min(dim=1, keepdim=True).values).mean()
        stats = torch.stack([critic_loss, actor_loss, ent_coef_loss, ent_coef.reshape(())]).detach()
        return critic_loss + actor_loss + ent_coef_loss, stats

    # --- SB3's train, fused --------------------------------------------------------------------
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)

        stats = []
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            loss, step_stats = self.fused_losses(data)
            for optimizer in optimizers:
                optimizer.zero_grad(set_to_none=True)
            loss.backward()
            for optimizer in optimizers:
                optimizer.step()
            if gradient_step % self.target_update_interval == 0:
                with torch.no_grad():
                    torch._foreach_lerp_(self._target, self._online, self.tau)
                    for stat, target in zip(self.batch_norm_stats, self.batch_norm_stats_target):
                        target.copy_(stat)
            stats.append(step_stats)

        self._n_updates += gradient_steps
        if not stats:
            return
        critic_loss, actor_loss, ent_coef_loss, ent_coef = np.mean(torch.stack(stats).numpy(), axis=0)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", float(ent_coef))
        self.logger.record("train/actor_loss", float(actor_loss))
        self.logger.record("train/critic_loss", float(critic_loss))
        if self.ent_coef_optimizer is not None:
            self.logger.record("train/ent_coef_loss", float(ent_coef_loss))


class FusedBF16SAC(FusedSAC):
    """`FusedSAC` with its hidden layers in bf16 (for CPUs with AMX; see the module docstring)."""

    compute_dtype: ClassVar[torch.dtype] = torch.bfloat16
