"""The skill learner: SAC on a skill objective's reward, all networks updated in one step.

One :meth:`SkillAgent.update` does a single forward pass over every network, sums the losses,
calls ``backward`` once and takes one fused Adam step. Each loss reaches only its own network's
parameters: the SAC actor sees the critics through detached weights, phi sees lambda detached,
and the reward the critics regress on is computed (without gradient) from the *current* phi and
discriminator, i.e. recomputed at sampling time as METRA does, never read from the buffer. The
objective (METRA, DIAYN, ...) is an :class:`~primitives.objectives.Objective` chosen by
``config.algo``; this module knows none of them by name.

The networks live on ``config.device``; with ``config.bf16`` (`primitives.precision`) the loss
computation runs under bf16 autocast, its output layers and every loss staying fp32.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from primitives.config import TrainConfig
from primitives.networks import EnsembleMLP, TanhGaussianPolicy
from primitives.objectives import OBJECTIVES
from primitives.precision import autocast, resolve_bf16, resolve_device

#: The SAC learner's own stats (``charts/skill_reward`` is the mean reward the critics regress on).
SAC_STAT_NAMES = ("losses/critic", "losses/actor", "losses/alpha", "charts/skill_reward",
                   "charts/alpha", "charts/q_mean", "charts/entropy")
#: Names of the scalars returned by :meth:`SkillAgent.update`, in order (tensorboard tags): SAC's,
#: then every objective's; those of objectives other than the run's are 0.
STAT_NAMES = SAC_STAT_NAMES + tuple(
    dict.fromkeys(name for objective in OBJECTIVES.values() for name in objective.stat_names)
)


class SkillAgent(nn.Module):
    """Policy pi(a | s, z), twin critics Q(s, z, a), and the objective's networks (phi, lambda, q(z | s_in)).

    Args:
        config: the run's configuration (algo, widths, learning rates, ...).
        obs_size: length of the robot's observation.
        action_size: length of the action.
        skill_input_size: length of the skill-discovery input.
        generator: the torch generator (a CPU one) for initialisation and for every sample in
            ``update``; its draws are moved to the device, so a run's numbers do not depend on it.
    """

    def __init__(
        self, config: TrainConfig, *, obs_size: int, action_size: int, skill_input_size: int,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.config = config
        self.generator = generator
        d, width, layers = config.skill_dim, config.hidden_size, config.hidden_layers

        self.policy = TanhGaussianPolicy(obs_size + d, action_size, width, layers, generator)
        self.critic = EnsembleMLP(2, obs_size + d + action_size, 1, width, layers, generator)
        self.target_critic = EnsembleMLP(2, obs_size + d + action_size, 1, width, layers, generator)
        self.target_critic.load_state_dict(self.critic.state_dict())
        self.target_critic.requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(math.log(config.init_alpha)))
        self.target_entropy = (
            -float(action_size) if config.target_entropy is None else config.target_entropy
        )
        groups = [
            {"params": [*self.policy.parameters(), *self.critic.parameters(), self.log_alpha],
             "lr": config.learning_rate},
        ]
        # Built after the SAC networks: the generator's draws, and so the weights, stay those of
        # every earlier run. The networks are held under their own names (the checkpoint's keys).
        self.objective = OBJECTIVES[config.algo](
            config, skill_input_size=skill_input_size, generator=generator
        )
        skill_params: list[nn.Parameter] = []
        for name, network in self.objective.networks().items():
            setattr(self, name, network)
            skill_params += [network] if isinstance(network, nn.Parameter) else list(network.parameters())
        groups.append({"params": skill_params, "lr": config.phi_lr})
        self.device = resolve_device(config.device)
        self.bf16 = resolve_bf16(config.bf16, self.device)
        self.to(self.device)  # before the optimizer: Adam's fused kernel wants its state there
        self.optimizer = _adam(groups)
        self._target_params = list(self.target_critic.parameters())
        self._online_params = list(self.critic.parameters())
        self._actor_params = [*self.policy.parameters(), self.log_alpha]
        self._zero = torch.zeros((), device=self.device)
        # torch.compile traces the loss graph (forward and, through AOTAutograd, backward) into
        # fused kernels; the optimizer step is already one fused Adam kernel.
        self._losses = torch.compile(self.losses, dynamic=False) if config.compile else self.losses

    # --- acting ------------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: torch.Tensor, z: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        """Actions for a batch of (CPU or device) observations and skills, as a CPU tensor."""
        x = torch.cat((obs, z), dim=-1).to(self.device)
        if deterministic:
            return self.policy.deterministic(x).cpu()
        return self.policy.sample(x, self.generator)[0].cpu()

    # --- learning ----------------------------------------------------------------------------
    def losses(
        self, batch: tuple[torch.Tensor, ...], next_noise: torch.Tensor, noise: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The sum of every network's loss on ``batch`` and the stats of :data:`STAT_NAMES`.

        ``next_noise`` and ``noise`` are the standard-normal draws of the policy at s' and s.
        """
        cfg = self.config
        obs, action, next_obs, skill_input, next_skill_input, z, done = batch
        skill = self.objective(skill_input, next_skill_input, z)
        reward = skill.reward
        x = torch.cat((obs, z), dim=1)
        next_x = torch.cat((next_obs, z), dim=1)
        alpha = self.log_alpha.exp()
        with torch.no_grad():
            next_action, next_log_prob = self.policy.sample(next_x, noise=next_noise)
            next_q = self.target_critic(torch.cat((next_x, next_action), dim=1)).squeeze(-1)
            # Time-limit ends bootstrap; only a terminal transition (a flip, with
            # terminate_on_flip) has done = 1 and no future.
            bootstrap = cfg.gamma * (1.0 - done.squeeze(-1))
            target = reward + bootstrap * (next_q.min(0).values - alpha.detach() * next_log_prob)
        q = self.critic(torch.cat((x, action), dim=1)).squeeze(-1)
        loss_critic = 0.5 * (q - target).square().mean(1).sum()

        new_action, log_prob = self.policy.sample(x, noise=noise)
        q_new = self.critic(torch.cat((x, new_action), dim=1), detach=True).squeeze(-1)
        loss_actor = (alpha.detach() * log_prob - q_new.min(0).values).mean()
        loss_alpha = -(self.log_alpha * (log_prob.detach() + self.target_entropy)).mean()

        named = {
            "losses/critic": loss_critic, "losses/actor": loss_actor, "losses/alpha": loss_alpha,
            "charts/skill_reward": reward.mean(), "charts/alpha": alpha, "charts/q_mean": q.mean(),
            "charts/entropy": -log_prob.mean(), **skill.stats,
        }
        stats = torch.stack([named.get(name, self._zero) for name in STAT_NAMES]).detach()
        return loss_critic + loss_actor + loss_alpha + skill.loss, stats

    def update(self, batch: tuple[torch.Tensor, ...], *, train_actor: bool = True) -> torch.Tensor:
        """One gradient step of every network on ``batch`` (``train_actor`` False: all but the
        policy and the temperature); returns the stats of :data:`STAT_NAMES`."""
        shape = (batch[0].shape[0], self.policy.action_size)
        next_noise = torch.randn(shape, generator=self.generator).to(self.device)
        noise = torch.randn(shape, generator=self.generator).to(self.device)
        batch = tuple(part.to(self.device) for part in batch)
        with autocast(self.bf16, self.device):
            loss, stats = self._losses(batch, next_noise, noise)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if not train_actor:  # Adam leaves a parameter without a gradient as it is
            for parameter in self._actor_params:
                parameter.grad = None
        self.optimizer.step()
        with torch.no_grad():
            torch._foreach_lerp_(self._target_params, self._online_params, self.config.tau)
        return stats


def _adam(groups: list[dict]) -> torch.optim.Adam:
    """Adam with the fused CPU kernel where this torch has it (one kernel for all parameters)."""
    groups = [g for g in groups if g["params"]]
    try:
        return torch.optim.Adam(groups, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam(groups, foreach=True)
