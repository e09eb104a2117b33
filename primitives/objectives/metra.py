"""METRA (Park et al., 2024): skills that move the temporal-distance representation phi along z.

phi maximises E[(phi(s') - phi(s))^T z] subject to ||phi(s') - phi(s)|| <= 1 for every
transition (Eq. 4 and Algorithm 1), through a dual variable lambda; SAC's reward is the first term.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from primitives.networks import MLP
from primitives.objectives import terms
from primitives.objectives.base import Objective, SkillReward


class Metra(Objective):
    """phi(s_in) in R^D and log lambda; the reward (phi(s') - phi(s))^T z."""

    name = "metra"
    stat_names = ("losses/phi", "losses/dual_lambda", "charts/metra_reward", "charts/dual_lambda",
                  "charts/dphi_norm")

    def __init__(self, config, *, skill_input_size: int, generator: torch.Generator) -> None:
        self.slack = config.dual_slack
        self.phi = MLP(skill_input_size, config.skill_dim, config.skill_hidden_size,
                       config.hidden_layers, generator)
        self.log_dual_lambda = nn.Parameter(torch.tensor(math.log(config.dual_lambda_init)))

    def networks(self) -> dict[str, nn.Module | nn.Parameter]:
        return {"phi": self.phi, "log_dual_lambda": self.log_dual_lambda}

    def __call__(
        self, skill_input: torch.Tensor, next_skill_input: torch.Tensor, z: torch.Tensor
    ) -> SkillReward:
        # phi(s) and phi(s') in one forward pass.
        phi_s, phi_next = self.phi(torch.cat((skill_input, next_skill_input))).chunk(2)
        dphi = phi_next - phi_s
        reward = terms.metra_reward(dphi, z)
        penalty = terms.temporal_distance_penalty(dphi, self.slack)
        dual_lambda = self.log_dual_lambda.exp()
        loss_phi = terms.phi_loss(reward, penalty, dual_lambda)
        loss_lambda = terms.dual_lambda_loss(self.log_dual_lambda, penalty)
        stats = {
            "losses/phi": loss_phi, "losses/dual_lambda": loss_lambda,
            "charts/metra_reward": reward.mean(), "charts/dual_lambda": dual_lambda,
            "charts/dphi_norm": dphi.norm(dim=-1).mean(),
        }
        return SkillReward(loss_phi + loss_lambda, reward.detach(), stats)


OBJECTIVE = Metra
