"""DIAYN (Eysenbach et al., 2019) for continuous skills: a discriminator q(z | s') tells the skill.

q is a von Mises-Fisher density on the sphere around a learnt mean direction mu(s'); the reward is
log q(z | s') - log p(z), with p uniform on the sphere.
"""

from __future__ import annotations

import torch
from torch import nn

from primitives.networks import MLP
from primitives.objectives import terms
from primitives.objectives.base import Objective, SkillReward


class Diayn(Objective):
    """The discriminator's mean direction mu(s_in'); the reward ``weight`` * (log q - log p).

    Args:
        weight: factor on the reward (1 for DIAYN alone; METRA + DIAYN uses ``diayn_alpha``).
    """

    name = "diayn"
    stat_names = ("losses/discriminator", "charts/diayn_reward")

    def __init__(
        self, config, *, skill_input_size: int, generator: torch.Generator, weight: float = 1.0
    ) -> None:
        self.kappa = config.diayn_kappa
        self.weight = weight
        self.discriminator = MLP(skill_input_size, config.skill_dim, config.skill_hidden_size,
                                 config.hidden_layers, generator)

    def networks(self) -> dict[str, nn.Module | nn.Parameter]:
        return {"discriminator": self.discriminator}

    def __call__(
        self, skill_input: torch.Tensor, next_skill_input: torch.Tensor, z: torch.Tensor
    ) -> SkillReward:
        log_q = terms.vmf_log_prob(self.discriminator(next_skill_input), z, self.kappa)
        loss = -log_q.mean()
        reward = terms.diayn_reward(log_q.detach(), z.shape[-1])
        stats = {"losses/discriminator": loss, "charts/diayn_reward": reward.mean()}
        return SkillReward(loss, self.weight * reward, stats)


OBJECTIVE = Diayn
