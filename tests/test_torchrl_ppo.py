"""MAPPO and IPPO on TorchRL (baselines.ppo.torchrl_ppo): the centralised critic reads the env's
state(), smoke runs of both methods on every task, --eval of a saved model, --resume."""

from __future__ import annotations

import csv
import dataclasses
import json

import pytest
import torch

from baselines import ippo, mappo
from baselines.ppo import torchrl_ppo
from baselines.run import checkpoints, files
from baselines.run.method import Budget

#: The two methods' configs: they differ by the critic alone.
CONFIGS = {"mappo": mappo.MappoConfig, "ippo": ippo.IppoConfig}


def _tiny(method: str, task: str, tmp_path, **overrides) -> torchrl_ppo.TorchRLPpoConfig:
    """A run of a few seconds: 2 batches of 50 team steps, 25-step episodes, one eval episode."""
    settings = dict(task=task, env_steps=100, num_copies=1, rollout_steps=50, minibatches=1, n_epochs=1,
                    hidden_size=16, max_cycles=25, eval_freq=50, eval_episodes=1, out=tmp_path,
                    progress=False, device="cpu")
    settings.update(overrides)
    return CONFIGS[method](**settings)


def _task_name(env_module) -> str:
    return env_module.__name__.rpartition(".")[2]


def test_the_centralised_critic_reads_the_env_state(env_module, tmp_path):
    config = _tiny("mappo", _task_name(env_module), tmp_path)
    shapes = torchrl_ppo.Shapes.of_task(config.task)
    critic = torchrl_ppo.build_critic(shapes, config, torch.device("cpu"))
    assert critic.in_keys == ["state"]
    env = torchrl_ppo.make_task_env(config)
    observed = env.reset(seed=3)
    task = env._env  # the PettingZoo env inside TorchRL's wrapper
    assert torch.equal(observed["state"], torch.as_tensor(task.state()))
    assert observed["state"].shape == task.state_space.shape == (shapes.state_size,)
    value = critic(observed.float())[shapes.group, "state_value"]
    assert value.shape == (shapes.n_agents, 1) and torch.equal(value[0], value[1])
    net = critic.module
    with pytest.raises(ValueError, match=rf"state has shape \(4, {shapes.state_size + 1}\), "
                                         rf"expected \(\.\.\., {shapes.state_size}\)"):
        net(torch.zeros(4, shapes.state_size + 1))
    with pytest.raises(ValueError, match="StateCritic: state has shape"):
        critic(observed.float().set("state", torch.zeros(shapes.state_size - 1)))
    env.close()


def test_the_independent_critic_reads_each_agents_observation(tmp_path):
    config = _tiny("ippo", "two_ant_reach_v0", tmp_path)
    shapes = torchrl_ppo.Shapes.of_task(config.task)
    critic = torchrl_ppo.build_critic(shapes, config, torch.device("cpu"))
    assert critic.in_keys == [(shapes.group, "observation")]


@pytest.mark.parametrize("method", sorted(CONFIGS))
def test_smoke_on_every_task_and_eval_reproduces_the_saved_figure(method, env_module, tmp_path):
    config = _tiny(method, _task_name(env_module), tmp_path)
    summary = torchrl_ppo.train(config)
    run_dir = config.run_dir
    for name in ("model.pt", "curve.csv", "curve.png", "losses.csv", "summary.json"):
        assert (run_dir / name).is_file(), name
    assert not (run_dir / files.CHECKPOINT).exists()  # a finished run drops its checkpoint
    with open(run_dir / "curve.csv") as f:
        assert [int(row["low_level_steps"]) for row in csv.DictReader(f)] == [0, 50, 100]
    assert summary["method"] == method and summary["low_level_steps"] == 100
    assert summary["gradient_steps"] == 2
    assert json.loads((run_dir / "summary.json").read_text())["final_eval"] == summary["final_eval"]
    # --eval takes the run's episode length from the model; the figure is the curve's last row.
    evaluated = torchrl_ppo.evaluate_saved(CONFIGS[method](task=config.task, model=run_dir / "model.pt",
                                                           eval_episodes=1))
    final = summary["final_eval"]
    assert {key: final[key] for key in evaluated} == evaluated


def test_resume_ends_with_the_uninterrupted_model(tmp_path, monkeypatch):
    whole = _tiny("mappo", "two_ant_reach_v0", tmp_path / "whole", env_steps=150)
    torchrl_ppo.train(whole)

    class Interrupted(Exception):
        """Stands for a kill right after the first checkpoint was written."""

    original = torchrl_ppo._save_checkpoint

    def save_then_stop(*args, **kwargs):
        original(*args, **kwargs)
        raise Interrupted

    killed = dataclasses.replace(whole, out=tmp_path / "killed")
    monkeypatch.setattr(torchrl_ppo, "_save_checkpoint", save_then_stop)
    with pytest.raises(Interrupted):
        torchrl_ppo.train(killed)
    monkeypatch.setattr(torchrl_ppo, "_save_checkpoint", original)
    with pytest.raises(files.RunError, match="--resume"):
        torchrl_ppo.train(killed)  # a new run over an unfinished one's checkpoint
    torchrl_ppo.train(checkpoints.resumed_config(mappo.MappoConfig(resume=killed.run_dir, progress=False)))
    saved = [torch.load(config.run_dir / "model.pt", weights_only=True) for config in (whole, killed)]
    for part in ("policy", "critic"):
        for name, tensor in saved[0][part].items():
            assert torch.equal(tensor, saved[1][part][name]), (part, name)
    for name in ("curve.csv", "losses.csv"):
        assert (whole.run_dir / name).read_text() == (killed.run_dir / name).read_text(), name


def test_eval_writes_a_video_and_refuses_a_model_of_another_task_or_file(tmp_path):
    config = _tiny("ippo", "two_ant_reach_v0", tmp_path, env_steps=50)
    torchrl_ppo.train(config)
    model = config.run_dir / "model.pt"
    video = tmp_path / "episode.gif"
    torchrl_ppo.evaluate_saved(ippo.IppoConfig(model=model, video=video, eval_episodes=1, max_cycles=5,
                                               render_preset="fast"))
    assert video.stat().st_size > 1000
    with pytest.raises(files.RunError, match="trained on two_ant_reach_v0, not two_ant_bar_push_v2"):
        torchrl_ppo.evaluate_saved(ippo.IppoConfig(task="two_ant_bar_push_v2", model=model))
    with pytest.raises(files.RunError, match="no saved model"):
        torchrl_ppo.evaluate_saved(ippo.IppoConfig(model=tmp_path / "missing.pt"))
    (tmp_path / "other.pt").write_bytes(b"not a model")
    with pytest.raises(files.RunError, match="not a readable torch file"):
        torchrl_ppo.evaluate_saved(ippo.IppoConfig(model=tmp_path / "other.pt"))


@pytest.mark.parametrize("overrides, message", [
    ({"task": "three_ant_dance_v0"}, "task must be one of"),
    ({"num_copies": 0}, "num_copies must be a positive integer, got 0"),
    ({"rollout_steps": 2.5}, "rollout_steps must be a positive integer, got 2.5"),
    ({"minibatches": 0}, "minibatches must be a positive integer, got 0"),
    ({"minibatches": 2001}, r"minibatches must be at most a batch's .* = 2000, got 2001"),
    ({"gamma": 0.0}, r"gamma must be in \(0.0, 1.0\], got 0.0"),
    ({"gae_lambda": 1.5}, r"gae_lambda must be in \[0.0, 1.0\], got 1.5"),
    ({"clip_epsilon": -0.1}, "clip_epsilon must be a finite number > 0, got -0.1"),
    ({"entropy_coef": float("nan")}, "entropy_coef must be a finite number >= 0, got nan"),
    ({"max_cycles": 0}, "max_cycles must be a positive integer, got 0"),
    ({"device": "tpu"}, "device must be one of"),
])
def test_bad_config_values_are_named(overrides, message):
    with pytest.raises(ValueError, match=message):
        mappo.MappoConfig(**overrides)


def test_a_batch_holds_whole_episodes_by_default():
    """Each batch starts new episodes: the default rollout is one episode of the task, so the
    learner sees every step of an episode (the ant bar push's 600, not the reach's 500)."""
    for task, steps in (("two_ant_reach_v0", 500), ("two_ant_bar_push_v2", 600),
                        ("two_manipulator_bar_push_v2", 100)):
        config = mappo.MappoConfig(task=task)
        assert (config.frames_per_batch, config.minibatch_size) == (4 * steps, steps)
    assert mappo.MappoConfig(max_cycles=30, num_copies=2).frames_per_batch == 60


def test_compare_gives_each_method_its_budget_and_folder(tmp_path):
    budget = Budget(env_steps=20_000, skill_interval=10, evaluations=4, eval_episodes=3)
    for method, config_class in CONFIGS.items():
        config = torchrl_ppo.compare_config(config_class, "two_ant_reach_v0", 1, budget, tmp_path)
        assert type(config) is config_class and config.env_steps == 20_000
        assert (config.eval_freq, config.eval_episodes) == (5_000, 3)
        assert config.run_dir == tmp_path / method / "two_ant_reach_v0_s1"
    assert mappo.METHOD.skip_reason("two_ant_reach_v0") is None  # torchrl is in the test profile


def test_compare_runs_mappo_and_tabulates_it(tmp_path):
    from baselines import compare

    config = compare.CompareConfig(methods=("mappo",), seeds=(0,), env_steps=2000, evaluations=1,
                                   eval_episodes=1, out=tmp_path, table=tmp_path / "results.md",
                                   plot=tmp_path / "results.png")
    [summary] = compare.run(config)[("two_ant_reach_v0", "mappo")]
    assert summary["low_level_steps"] == 2000  # one batch: 4 copies x 500 steps
    assert "| two_ant_reach_v0 | mappo | 1 |" in config.table.read_text()
