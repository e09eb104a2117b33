"""Every skill objective follows the `Objective` interface and returns its statistics by name."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from primitives import objectives
from primitives.agent import SAC_STAT_NAMES, STAT_NAMES, SkillAgent
from primitives.config import ALGOS, TrainConfig
from primitives.objectives import OBJECTIVES, Objective


def _batch(n: int = 16) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(3)
    z = torch.from_numpy(objectives.sample_skills(np.random.default_rng(3), n, 2))
    return torch.randn(n, 2, generator=g), torch.randn(n, 2, generator=g), z


def test_the_objectives_are_found_one_module_each():
    assert set(OBJECTIVES) == {"metra", "diayn", "metra_diayn"} == set(ALGOS)
    for name, objective in OBJECTIVES.items():
        assert issubclass(objective, Objective) and objective.name == name
        assert set(objective.stat_names) <= set(STAT_NAMES)
    with pytest.raises(ValueError, match="algo must be one of"):
        TrainConfig(algo="csd").validate()


@pytest.mark.parametrize("algo", sorted(OBJECTIVES))
def test_an_objective_returns_its_named_stats_and_a_reward_without_gradient(algo):
    config = TrainConfig(algo=algo, skill_hidden_size=8)
    objective = OBJECTIVES[algo](config, skill_input_size=2, generator=torch.Generator().manual_seed(0))
    out = objective(*_batch())
    assert set(out.stats) == set(objective.stat_names)
    assert out.reward.shape == (16,) and not out.reward.requires_grad
    assert out.loss.shape == () and all(value.shape == () for value in out.stats.values())
    out.loss.backward()
    for name, network in objective.networks().items():
        parameters = [network] if isinstance(network, torch.nn.Parameter) else list(network.parameters())
        assert all(p.grad is not None for p in parameters), name


@pytest.mark.parametrize("algo", sorted(OBJECTIVES))
def test_the_agent_holds_the_objectives_networks_and_logs_only_its_stats(algo, tmp_path):
    config = TrainConfig(algo=algo, hidden_size=8, skill_hidden_size=8, run_dir=str(tmp_path))
    agent = SkillAgent(config, obs_size=5, action_size=3, skill_input_size=2,
                       generator=torch.Generator().manual_seed(0))
    for name, network in agent.objective.networks().items():
        assert getattr(agent, name) is network
    s, s_next, z = _batch()
    batch = (torch.randn(16, 5), torch.rand(16, 3) * 2 - 1, torch.randn(16, 5), s, s_next, z,
             torch.zeros(16, 1))
    stats = dict(zip(STAT_NAMES, agent.update(batch).tolist()))
    others = set(STAT_NAMES) - set(SAC_STAT_NAMES) - set(agent.objective.stat_names)
    assert all(stats[name] == 0.0 for name in others)  # other objectives' tags
    assert all(stats[name] != 0.0 for name in agent.objective.stat_names)
