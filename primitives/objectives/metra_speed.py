"""METRA with a speed: the skill z, in the unit ball, is a velocity in phi's space.

METRA's z lies on the unit sphere and its reward (phi(s') - phi(s))^T z is largest at full speed,
so its skills can be pointed but not slowed or stopped. Here phi and the dual variable lambda
learn exactly as METRA's (Eq. 4: phi maximises E[dphi^T z] subject to ||dphi|| <= 1), and SAC's
reward is `terms.speed_matching_reward`, -1/2 ||dphi - z||^2 up to a constant of z, largest where
dphi = z: the direction of z says where the skill goes, its length how fast (||dphi|| per env
step, in the constraint's units), and z = 0 holds still (the norm matching of Atanassov et al.,
2024). Training draws z with a length uniform on [0, 1] and z = 0 in ``skill_zero_share`` of the
draws (`terms.sample_ball_skills`).
"""

from __future__ import annotations

import numpy as np
import torch

from primitives.objectives import terms
from primitives.objectives.base import ObjectiveConfig, SkillReward
from primitives.objectives.metra import Metra
from primitives.skill_space import BALL_SKILLS


class MetraSpeed(Metra):
    """METRA's phi and lambda; SAC's reward dphi^T z - 1/2 ||dphi||^2, skills in the unit ball."""

    name = "metra_speed"
    skill_space = BALL_SKILLS

    @classmethod
    def sample_skills(cls, rng: np.random.Generator, n: int, config: ObjectiveConfig) -> np.ndarray:
        return terms.sample_ball_skills(rng, n, config.skill_dim, zero_share=config.skill_zero_share)

    def __call__(
        self, skill_input: torch.Tensor, next_skill_input: torch.Tensor, z: torch.Tensor
    ) -> SkillReward:
        phi_s, phi_next = self.phi(torch.cat((skill_input, next_skill_input))).chunk(2)
        dphi = phi_next - phi_s
        # phi learns from METRA's own term: with the speed term, phi could shrink every
        # transition to earn -1/2 ||dphi||^2 and leave no room to tell speeds apart.
        penalty = terms.temporal_distance_penalty(dphi, self.slack)
        dual_lambda = self.log_dual_lambda.exp()
        metra = terms.metra_reward(dphi, z)
        loss_phi = terms.phi_loss(metra, penalty, dual_lambda)
        loss_lambda = terms.dual_lambda_loss(self.log_dual_lambda, penalty)
        stats = {
            "losses/phi": loss_phi, "losses/dual_lambda": loss_lambda,
            "charts/metra_reward": metra.mean(), "charts/dual_lambda": dual_lambda,
            "charts/dphi_norm": dphi.norm(dim=-1).mean(),
        }
        reward = terms.speed_matching_reward(dphi.detach(), z)
        return SkillReward(loss_phi + loss_lambda, reward, stats)


OBJECTIVE = MetraSpeed
