"""The fused SAC step (`baselines.sac.fused_sac`): the same three losses in one graph and one backward."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_speed import _parameters, _sac

from baselines import flat_her, hier_her
from baselines.sac import sac_her
from baselines.sac.fused_sac import FusedBF16SAC, FusedSAC


def _batch(model):
    np.random.seed(3)  # SB3's replay buffer samples from numpy's global generator
    return model.replay_buffer.sample(64)


def _grads(params) -> list[torch.Tensor]:
    return [p.grad.detach().clone() for p in params]


def test_one_backward_gives_each_network_its_own_losses_gradient():
    """Critics: the critic loss's gradient; actor: the actor loss's through the critics as they
    are (SB3 reads them after their step); temperature: its own loss's, all from one backward."""
    model = _sac(FusedSAC, width=32)
    data = _batch(model)
    torch.manual_seed(5)
    loss, _ = model.fused_losses(data)
    loss.backward()
    actor, critic = list(model.actor.parameters()), list(model.critic.parameters())
    fused = _grads(actor), _grads(critic), _grads([model.log_ent_coef])

    torch.manual_seed(5)  # SB3's own modules, in SB3's order of draws: the action at s, then s'
    actions_pi, log_prob = model.actor.action_log_prob(data.observations)
    log_prob = log_prob.reshape(-1, 1)
    ent_coef = torch.exp(model.log_ent_coef.detach())
    ent_coef_loss = -(model.log_ent_coef * (log_prob + model.target_entropy).detach()).mean()
    with torch.no_grad():
        next_actions, next_log_prob = model.actor.action_log_prob(data.next_observations)
        next_q = torch.cat(model.critic_target(data.next_observations, next_actions), dim=1)
        next_q = next_q.min(dim=1, keepdim=True).values - ent_coef * next_log_prob.reshape(-1, 1)
        target = data.rewards + (1 - data.dones) * model.gamma * next_q
    current = model.critic(data.observations, data.actions)
    critic_loss = 0.5 * sum(torch.nn.functional.mse_loss(q, target) for q in current)
    q_pi = torch.cat(model.critic(data.observations, actions_pi), dim=1)
    actor_loss = (ent_coef * log_prob - q_pi.min(dim=1, keepdim=True).values).mean()
    reference = (torch.autograd.grad(actor_loss, actor, retain_graph=True),
                 torch.autograd.grad(critic_loss, critic),
                 torch.autograd.grad(ent_coef_loss, [model.log_ent_coef]))
    for got, expected in zip(fused, reference):
        for a, b in zip(got, expected):
            torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)


def test_bf16_losses_are_close_to_fp32_on_the_same_batch():
    fp32, bf16 = _sac(FusedSAC, width=64), _sac(FusedBF16SAC, width=64)
    bf16.policy.load_state_dict(fp32.policy.state_dict())
    losses = []
    for model in (fp32, bf16):
        torch.manual_seed(2)
        losses.append(model.fused_losses(_batch(model))[1])
    torch.testing.assert_close(losses[1], losses[0], rtol=0.03, atol=0.01)
    assert not torch.equal(losses[0], losses[1])  # bf16 did run


@pytest.mark.parametrize("cls", [FusedSAC, FusedBF16SAC])
def test_fused_training_is_deterministic_and_saves_an_ordinary_sac(cls, tmp_path):
    from stable_baselines3 import SAC

    runs = []
    for _ in range(2):
        model = _sac(cls, width=32)
        torch.manual_seed(1)
        np.random.seed(1)
        model.train(gradient_steps=25, batch_size=64)
        runs.append(model)
    trained = _parameters(runs[0])
    assert all(torch.equal(a, b) for a, b in zip(trained, _parameters(runs[1])))
    assert any(not torch.equal(a, b) for a, b in zip(trained, _parameters(_sac(cls, width=32))))
    assert all(torch.isfinite(p).all() for p in trained)
    runs[0].save(tmp_path / "model.zip")
    loaded = SAC.load(tmp_path / "model.zip", device="cpu")
    obs = np.linspace(-1, 1, 6, dtype=np.float32)
    np.testing.assert_array_equal(loaded.predict(obs, deterministic=True)[0],
                                  runs[0].predict(obs, deterministic=True)[0])


def test_the_hierarchy_fuses_sac_only_and_older_runs_keep_sb3s_steps():
    assert issubclass(sac_her.algorithm_class(hier_her.HierHerConfig(bf16="off")), FusedSAC)
    assert issubclass(sac_her.algorithm_class(hier_her.HierHerConfig(bf16="on")), FusedBF16SAC)
    tqc = sac_her.algorithm_class(hier_her.HierHerConfig(algo="tqc"))
    assert not issubclass(tqc, FusedSAC)
    assert not issubclass(sac_her.algorithm_class(flat_her.FlatHerConfig()), FusedSAC)
    assert not issubclass(sac_her.algorithm_class(hier_her.HierHerConfig(fused_updates=False)), FusedSAC)


def test_networks_other_than_relu_mlps_are_refused():
    from stable_baselines3.common.logger import configure  # noqa: F401  (SB3 is importable)
    from test_speed import _BoxEnv

    with pytest.raises(TypeError, match="ReLU MLPs"):
        FusedSAC("MlpPolicy", _BoxEnv(), policy_kwargs={"activation_fn": torch.nn.Tanh}, device="cpu")


def test_the_squashed_gaussian_is_sb3s_with_sb3s_draws():
    from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution

    from baselines.sac.fused_sac import squashed_gaussian_sample

    mean, log_std = torch.randn(32, 3), torch.randn(32, 3).clamp(-5, 2)
    torch.manual_seed(4)
    expected = SquashedDiagGaussianDistribution(3).log_prob_from_params(mean, log_std)
    torch.manual_seed(4)
    actions, log_prob = squashed_gaussian_sample(mean, log_std)
    torch.testing.assert_close(actions, expected[0], rtol=0, atol=1e-6)
    torch.testing.assert_close(log_prob, expected[1].reshape(-1, 1), rtol=1e-5, atol=1e-4)
