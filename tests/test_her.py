"""`baselines.sac.her.UnreachedGoalHerReplayBuffer`: relabels the start does not already reach."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.sac.her import UnreachedGoalHerReplayBuffer

EPISODE = 20


class _StillThenMoved(gymnasium.Env):
    """A goal env whose 1-D achieved goal is 0 until step 15 of 20, then 1 (an object pushed once)."""

    observation_space = gymnasium.spaces.Dict({
        key: gymnasium.spaces.Box(-5, 5, (1,), np.float32)
        for key in ("observation", "achieved_goal", "desired_goal")
    })
    action_space = gymnasium.spaces.Box(-1, 1, (1,), np.float32)

    def compute_reward(self, achieved_goal, desired_goal, info):
        return (np.abs(np.asarray(achieved_goal) - desired_goal)[..., 0] < 0.5).astype(np.float32)


def _filled(buffer_class, **kwargs):
    env = DummyVecEnv([_StillThenMoved])
    buffer = buffer_class(400, env.observation_space, env.action_space, env, n_sampled_goal=4, **kwargs)
    for _ in range(10):
        for t in range(EPISODE):
            achieved = np.float32(t >= 15)
            next_achieved = np.float32(t + 1 >= 15)
            obs = {"observation": [[t]], "achieved_goal": [[achieved]], "desired_goal": [[3.0]]}
            next_obs = {"observation": [[t + 1]], "achieved_goal": [[next_achieved]], "desired_goal": [[3.0]]}
            done = np.array([t == EPISODE - 1])
            buffer.add({k: np.array(v, np.float32) for k, v in obs.items()},
                       {k: np.array(v, np.float32) for k, v in next_obs.items()},
                       np.zeros((1, 1), np.float32), np.zeros(1, np.float32), done, [{}])
    return buffer


def _relabels_reached_at_start(buffer) -> float:
    batch = np.random.randint(0, buffer.pos, 4000)
    goals = buffer._sample_goals(batch, np.zeros_like(batch))
    start = buffer.observations["achieved_goal"][batch, 0]
    return float(np.mean(np.abs(goals - start)[:, 0] < 0.5))


def test_no_redraws_is_sb3s_buffer_draw_for_draw():
    plain, ours = _filled(HerReplayBuffer), _filled(UnreachedGoalHerReplayBuffer, redraws=0)
    np.random.seed(3)
    expected = plain.sample(64).observations["desired_goal"]
    np.random.seed(3)
    assert np.array_equal(ours.sample(64).observations["desired_goal"], expected)


def test_redraws_make_relabels_mostly_goals_the_start_does_not_reach():
    np.random.seed(0)
    plain = _relabels_reached_at_start(_filled(HerReplayBuffer))
    redrawn = _relabels_reached_at_start(_filled(UnreachedGoalHerReplayBuffer, redraws=4))
    # Future goals from the still part of an episode equal its start: about 3/4 of plain draws.
    assert plain > 0.6
    assert redrawn < plain / 2
    # The rewards stay the env's: a relabelled goal the next state reaches still pays 1.
    buffer = _filled(UnreachedGoalHerReplayBuffer, redraws=4)
    samples = buffer.sample(256)
    achieved = samples.next_observations["achieved_goal"].numpy()
    desired = samples.observations["desired_goal"].numpy()
    expected = _StillThenMoved().compute_reward(achieved, desired, {})
    assert np.array_equal(samples.rewards.numpy()[:, 0], expected)


def test_negative_redraws_are_refused():
    with pytest.raises(ValueError, match="redraws must be >= 0, got -1"):
        _filled(UnreachedGoalHerReplayBuffer, redraws=-1)
