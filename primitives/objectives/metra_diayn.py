"""METRA + alpha * DIAYN: METRA's reward plus ``diayn_alpha`` times DIAYN's, both networks learnt."""

from __future__ import annotations

import torch
from torch import nn

from primitives.objectives.base import Objective, SkillReward
from primitives.objectives.diayn import Diayn
from primitives.objectives.metra import Metra


class MetraDiayn(Objective):
    """phi, lambda and the discriminator; the reward r_METRA + diayn_alpha * r_DIAYN."""

    name = "metra_diayn"
    stat_names = Metra.stat_names + Diayn.stat_names

    def __init__(self, config, *, skill_input_size: int, generator: torch.Generator) -> None:
        self.metra = Metra(config, skill_input_size=skill_input_size, generator=generator)
        self.diayn = Diayn(config, skill_input_size=skill_input_size, generator=generator,
                           weight=config.diayn_alpha)

    def networks(self) -> dict[str, nn.Module | nn.Parameter]:
        return {**self.metra.networks(), **self.diayn.networks()}

    def __call__(
        self, skill_input: torch.Tensor, next_skill_input: torch.Tensor, z: torch.Tensor
    ) -> SkillReward:
        metra = self.metra(skill_input, next_skill_input, z)
        diayn = self.diayn(skill_input, next_skill_input, z)
        return SkillReward(metra.loss + diayn.loss, metra.reward + diayn.reward,
                           {**metra.stats, **diayn.stats})


OBJECTIVE = MetraDiayn
