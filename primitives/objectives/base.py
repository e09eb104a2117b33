"""The interface every skill objective follows: what it learns, and the reward it gives SAC."""

from __future__ import annotations

import abc
from typing import ClassVar, NamedTuple, Protocol

import numpy as np
import torch
from torch import nn

from primitives.objectives import terms
from primitives.skill_space import SPHERE_SKILLS


class ObjectiveConfig(Protocol):
    """What an objective reads of the run's configuration: the fields of `primitives.config.TrainConfig`
    that size its networks and weight its terms (an objective names only those, so that the config,
    which lists the objectives, and the objectives do not depend on each other)."""

    skill_dim: int
    skill_hidden_size: int
    hidden_layers: int
    dual_slack: float
    dual_lambda_init: float
    diayn_kappa: float
    diayn_alpha: float
    skill_zero_share: float


class SkillReward(NamedTuple):
    """What an objective computes on a batch of transitions."""

    loss: torch.Tensor
    """The objective's own loss (it reaches only the objective's networks), a scalar."""
    reward: torch.Tensor
    """The skill reward SAC's critics regress on, per transition, without gradient."""
    stats: dict[str, torch.Tensor]
    """Scalars to log, by tensorboard tag; exactly the objective's ``stat_names``."""


class Objective(abc.ABC):
    """A skill-discovery objective: its networks, and its loss and SAC reward on a batch.

    A module of :mod:`primitives.objectives` that sets ``OBJECTIVE = TheClass`` adds one; its
    ``name`` is then a value of ``--algo``. The agent holds the objective's networks under the
    names :meth:`networks` gives (they are the checkpoint's keys), trains them with Adam at
    ``phi_lr`` in one step with the SAC networks, and recomputes the reward with the current
    networks at every update (never read from the replay buffer).

    Args:
        config: the run's configuration (skill_dim, widths, the objective's hyperparameters).
        skill_input_size: length of the skill-discovery input s_in.
        generator: the torch generator that initialises the networks.
    """

    #: The value of ``TrainConfig.algo`` that selects this objective.
    name: ClassVar[str]
    #: Tensorboard tags of the stats :meth:`__call__` returns.
    stat_names: ClassVar[tuple[str, ...]]
    #: Where its skills lie (`primitives.skill_space`), recorded in the policy file.
    skill_space: ClassVar[str] = SPHERE_SKILLS

    @classmethod
    def sample_skills(cls, rng: np.random.Generator, n: int, config: ObjectiveConfig) -> np.ndarray:
        """The ``n`` skills, ``(n, skill_dim)`` float32, that training episodes act with: uniform
        on the unit sphere (an objective of another :attr:`skill_space` draws its own)."""
        return terms.sample_skills(rng, n, config.skill_dim)

    @abc.abstractmethod
    def __init__(self, config: ObjectiveConfig, *, skill_input_size: int, generator: torch.Generator) -> None:
        """Build the networks, drawing their initial weights from ``generator``."""

    @abc.abstractmethod
    def networks(self) -> dict[str, nn.Module | nn.Parameter]:
        """The networks and parameters the objective learns, by attribute name, in optimizer order."""

    @abc.abstractmethod
    def __call__(
        self, skill_input: torch.Tensor, next_skill_input: torch.Tensor, z: torch.Tensor
    ) -> SkillReward:
        """Loss, reward and stats on the transitions s_in -> s_in' done with skills ``z``."""
