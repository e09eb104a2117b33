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
    assert set(OBJECTIVES) == {"metra", "diayn", "metra_diayn", "metra_speed"} == set(ALGOS)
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
    config = TrainConfig(algo=algo, hidden_size=8, skill_hidden_size=8, out=str(tmp_path))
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


# --- the speed objective (skills in the unit ball) --------------------------------------------
def test_the_speed_reward_is_largest_where_dphi_equals_z():
    rng = np.random.default_rng(0)
    z = torch.from_numpy(objectives.sample_ball_skills(rng, 64, 2, zero_share=0.25))
    at_z = objectives.speed_matching_reward(z, z)
    torch.testing.assert_close(at_z, 0.5 * z.square().sum(-1))
    for scale in (0.0, 0.5, 1.5, 2.0):  # slower and faster along z, and any other dphi
        assert (objectives.speed_matching_reward(scale * z, z) <= at_z + 1e-7).all()
    dphi = torch.randn(64, 2, generator=torch.Generator().manual_seed(1))
    torch.testing.assert_close(objectives.speed_matching_reward(dphi, z),
                               -0.5 * (dphi - z).square().sum(-1) + 0.5 * z.square().sum(-1))
    assert (objectives.speed_matching_reward(dphi, z) < at_z).all()
    # z = 0 rewards holding still and nothing else.
    still = torch.zeros(1, 2)
    assert objectives.speed_matching_reward(still, still).item() == 0.0
    assert objectives.speed_matching_reward(torch.tensor([[0.1, 0.0]]), still).item() < 0.0


def test_ball_skills_have_uniform_lengths_and_a_share_of_zeros():
    z = objectives.sample_ball_skills(np.random.default_rng(0), 20_000, 2, zero_share=0.2)
    assert z.shape == (20_000, 2) and z.dtype == np.float32
    length = np.linalg.norm(z, axis=1)
    assert length.max() <= 1.0
    zero = length == 0.0
    assert abs(zero.mean() - 0.2) < 0.015  # 4.7 binomial standard deviations
    moving = length[~zero]
    # Uniform on [0, 1]: each quarter holds a quarter of the moving skills.
    np.testing.assert_allclose(np.histogram(moving, bins=4, range=(0, 1))[0] / len(moving), 0.25, atol=0.02)
    angles = np.arctan2(z[~zero, 1], z[~zero, 0])
    np.testing.assert_allclose(np.histogram(angles, bins=4, range=(-np.pi, np.pi))[0] / len(moving),
                               0.25, atol=0.02)
    assert not (objectives.sample_ball_skills(np.random.default_rng(0), 1000, 2, zero_share=0.0)
                == 0).all(axis=1).any()
    for share in (-0.1, 1.0):
        with pytest.raises(ValueError, match=r"zero_share must be in \[0, 1\)"):
            objectives.sample_ball_skills(np.random.default_rng(0), 4, 2, zero_share=share)
    with pytest.raises(ValueError, match=r"skill_zero_share must be in \[0, 1\).*got 1.5"):
        TrainConfig(algo="metra_speed", skill_zero_share=1.5).validate()


def test_each_objective_draws_the_skills_of_its_space():
    config = TrainConfig(algo="metra_speed", skill_zero_share=0.5)
    ball = OBJECTIVES["metra_speed"].sample_skills(np.random.default_rng(0), 400, config)
    assert OBJECTIVES["metra_speed"].skill_space == "ball"
    assert (np.linalg.norm(ball, axis=1) < 0.999).any() and (ball == 0).all(axis=1).any()
    for name in ("metra", "diayn", "metra_diayn"):
        assert OBJECTIVES[name].skill_space == "sphere"
        # The sphere objectives draw exactly what they drew before the ball existed.
        np.testing.assert_array_equal(
            OBJECTIVES[name].sample_skills(np.random.default_rng(0), 50, config),
            objectives.sample_skills(np.random.default_rng(0), 50, 2))


def test_the_speed_objective_learns_phi_as_metra_does_and_rewards_sac_for_matching_z():
    config = TrainConfig(algo="metra_speed", skill_hidden_size=8)
    speed = OBJECTIVES["metra_speed"](config, skill_input_size=2, generator=torch.Generator().manual_seed(0))
    metra = OBJECTIVES["metra"](config, skill_input_size=2, generator=torch.Generator().manual_seed(0))
    s, s_next, _ = _batch()
    z = torch.from_numpy(objectives.sample_ball_skills(np.random.default_rng(4), 16, 2, zero_share=0.25))
    out, reference = speed(s, s_next, z), metra(s, s_next, z)
    torch.testing.assert_close(out.loss, reference.loss)
    assert out.stats.keys() == reference.stats.keys()
    for name in out.stats:
        torch.testing.assert_close(out.stats[name], reference.stats[name], msg=name)
    dphi = speed.phi(s_next) - speed.phi(s)
    torch.testing.assert_close(out.reward, reference.reward - 0.5 * dphi.square().sum(-1))
