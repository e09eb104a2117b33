"""The skill envs run on the task loop: a one-robot, reward-free `MultiRobotEnv` (`NullTask`)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import coopskill_envs  # noqa: F401  (registers the skill envs)
from coopskill_envs.core import ActionError, MultiRobotEnv
from coopskill_envs.core.skill_env import NullTask
from coopskill_envs.skill_envs import SKILL_ENVS


@pytest.fixture(params=sorted(SKILL_ENVS))
def env(request):
    env = gymnasium.make(request.param).unwrapped
    yield env
    env.close()


def test_the_skill_env_is_a_one_robot_task(env):
    assert isinstance(env.task, NullTask) and isinstance(env.task, MultiRobotEnv)
    assert env.task.possible_agents == [env.robot.name]
    assert env.model is env.task.model and env.data is env.task.data
    assert env.observation_space is env.task.observation_space(env.robot.name)
    env.reset(seed=4)
    assert env.np_random is env.task.np_random
    assert env.np_random_seed == 4


def test_physics_blow_up_truncates_then_needs_a_reset(env, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to MUJOCO_LOG.TXT in the cwd
    env.reset(seed=0)
    env.data.qvel[:] = 1e12
    with np.errstate(all="ignore"):
        _, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
    assert truncated and not terminated and reward == 0.0 and info["physics_unstable"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape))
    observation, info = env.reset(seed=0)
    assert np.isfinite(observation).all() and not info["physics_unstable"]
    assert set(info) >= {"skill_input", "physics_unstable"} and "is_success" not in info


def test_action_errors_name_the_skill_env(env):
    env.reset(seed=0)
    name = type(env).__name__
    for action in (np.zeros(env.action_space.shape[0] + 1), np.full(env.action_space.shape, np.inf)):
        with pytest.raises(ActionError, match=f"^{name}: action"):
            env.step(action)
