"""Ray RLlib: PPO with a shared policy builds and trains one iteration locally (CI runs this).

The ``rllib`` extra is part of the ``test`` profile of scripts/bootstrap.sh, so this is not
skipped in CI; a missing Ray is an error, not a skip.
"""

from __future__ import annotations

import csv
import json

import pytest

from baselines import rllib_ppo


@pytest.fixture(scope="module")
def local_ray():
    import ray

    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_one_training_iteration_on_two_ant_reach(local_ray, tmp_path):
    config = rllib_ppo.RllibPpoConfig(
        task="two_ant_reach_v0", env_steps=200, train_batch_size=200, minibatch_size=100,
        n_epochs=1, hidden_size=32, max_cycles=50, eval_freq=200, eval_episodes=1, out=tmp_path,
    )
    summary = rllib_ppo.train(config)
    assert summary["low_level_steps"] >= 200
    with open(config.run_dir / "curve.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["low_level_steps"]) for r in rows] == [0, summary["low_level_steps"]]
    assert 0.0 <= float(rows[-1]["success_rate"]) <= 1.0
    assert json.loads((config.run_dir / "summary.json").read_text())["method"] == "rllib_ppo"
    assert (config.run_dir / "checkpoint").is_dir()


def test_rllib_env_is_the_task_and_shares_one_policy():
    env = rllib_ppo.make_rllib_env({"task": "two_ant_reach_v0", "max_cycles": 5})
    observations, _ = env.reset(seed=0)
    assert set(observations) == {"ant_0", "ant_1"}
    assert {rllib_ppo._shared_policy(agent, None) for agent in observations} == {rllib_ppo.SHARED_POLICY}
    env.close()


def test_bad_config_raises():
    with pytest.raises(ValueError, match="task must be one of"):
        rllib_ppo.RllibPpoConfig(task="three_ant_dance_v0")
    with pytest.raises(ValueError, match="minibatch_size"):
        rllib_ppo.RllibPpoConfig(train_batch_size=100, minibatch_size=200)
    with pytest.raises(ValueError, match="num_env_runners"):
        rllib_ppo.RllibPpoConfig(num_env_runners=-1)
