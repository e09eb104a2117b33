"""Flat MARL (PettingZoo -> SuperSuit -> SB3, one shared policy): smoke runs on every task."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from baselines import flat_marl
from baselines.play import load_sb3_model
from baselines.run.evaluation import StackedAgentsEnv


def _smoke_config(task: str, tmp_path, **overrides) -> flat_marl.FlatMarlConfig:
    settings = dict(
        task=task, env_steps=300, num_copies=2, n_steps=50, batch_size=100, n_epochs=1,
        eval_freq=150, eval_episodes=2, max_cycles=50, hidden_size=32, out=tmp_path,
        progress=False,
    )
    settings.update(overrides)
    return flat_marl.FlatMarlConfig(**settings)


def test_supersuit_ppo_smoke_on_every_task(env_module, tmp_path):
    task = env_module.__name__.rpartition(".")[2]
    config = _smoke_config(task, tmp_path)
    summary = flat_marl.train(config)
    run = config.run_dir
    for name in ("model.zip", "curve.csv", "curve.png", "summary.json"):
        assert (run / name).is_file(), name
    with open(run / "curve.csv") as f:
        rows = list(csv.DictReader(f))
    assert int(rows[0]["low_level_steps"]) == 0
    assert int(rows[-1]["low_level_steps"]) >= 300
    assert summary["low_level_steps"] >= 300
    assert 0.0 <= summary["final_eval"]["success_rate"] <= 1.0
    # two copies x two robots = 4 sub-envs: a rollout of 200 transitions, 2 minibatches of 100
    rollouts = summary["agent_transitions"] // (config.n_steps * 4)
    assert summary["gradient_steps"] == rollouts * config.n_epochs * 2
    assert json.loads((run / "summary.json").read_text())["method"] == "flat_marl"


def test_batched_sac_smoke_and_saved_model_evaluation(tmp_path):
    config = _smoke_config("two_ant_reach_v0", tmp_path, algo="sac", vectorization="batched",
                           step_threads=2, env_steps=200, learning_starts=100, batch_size=32)
    flat_marl.train(config)
    video = tmp_path / "rollout.gif"
    evaluated = flat_marl.evaluate_saved(
        flat_marl.FlatMarlConfig(model=config.run_dir / "model.zip", video=video, eval_episodes=2,
                                 max_cycles=20, render_preset="fast")
    )
    assert set(evaluated) >= {"success_rate", "final_success_rate", "episodes"}
    assert video.stat().st_size > 1000


def test_seeded_supersuit_env_is_the_same_in_worker_processes():
    here = flat_marl.make_vec_env(flat_marl.FlatMarlConfig(num_copies=2, max_cycles=5))
    workers = flat_marl.make_vec_env(flat_marl.FlatMarlConfig(num_copies=2, max_cycles=5, num_workers=1))
    for venv in (here, workers):
        venv.seed(3)
    assert here.reset().tobytes() == workers.reset().tobytes()
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 8)).astype(np.float32)
    for _ in range(5):
        observations, _, dones, infos = here.step(actions)
        assert observations.tobytes() == workers.step(actions)[0].tobytes()
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)
    here.close()
    workers.close()


def test_stacked_agents_env_checks_its_actions():
    from coopskill_envs import two_ant_reach_v0

    env = StackedAgentsEnv(two_ant_reach_v0.parallel_env(max_cycles=3))
    observation, info = env.reset(seed=0)
    assert observation.shape == (2, 35) and "is_success" in info
    with pytest.raises(ValueError, match="one row per agent"):
        env.step(np.zeros((3, 8)))
    for _ in range(3):
        _, reward, terminated, truncated, _ = env.step(np.zeros((2, 8)))
    assert truncated and not terminated and reward == 0.0


def test_bad_config_and_bad_model(tmp_path):
    with pytest.raises(ValueError, match="task must be one of"):
        flat_marl.FlatMarlConfig(task="three_ant_dance_v0")
    with pytest.raises(ValueError, match="num_copies must be a positive integer"):
        flat_marl.FlatMarlConfig(num_copies=0)
    with pytest.raises(ValueError, match="--video needs --model"):
        flat_marl.FlatMarlConfig(video=tmp_path / "v.mp4")
    with pytest.raises(ValueError, match="no saved model"):
        load_sb3_model(tmp_path / "missing.zip")
    corrupt = tmp_path / "corrupt.zip"
    corrupt.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable SB3"):
        load_sb3_model(corrupt)
