"""Behaviour specific to two_ant_reach_v0: goals, success, the goal view and its symmetry."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import move_robots_to
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from coopskill_envs import two_ant_reach_v0
from coopskill_envs.tasks.two_ant_reach import assignment_distance


def _zero_actions(env):
    return {agent: np.zeros(8, np.float32) for agent in env.agents}


def test_goals_respect_the_sampling_constraints():
    env = two_ant_reach_v0.parallel_env()
    for seed in range(200):
        env.reset(seed=seed)
        goals = env.goals
        assert np.all(np.linalg.norm(goals, axis=1) <= env.arena_radius + 1e-12)
        assert np.linalg.norm(goals[0] - goals[1]) >= env.min_goal_separation
        starts = env.start_positions
        assert np.all(np.linalg.norm(goals[:, None] - starts[None], axis=-1) >= env.min_start_distance)
    env.close()


@pytest.mark.parametrize("swap", [False, True])
def test_success_when_each_goal_has_its_own_ant(swap):
    env = two_ant_reach_v0.parallel_env()
    goals = np.array([[2.0, 2.0], [-2.0, -2.0]])
    _, infos = env.reset(seed=0, options={"goals": goals})
    assert not infos["ant_0"]["is_success"]
    move_robots_to(env, goals[::-1] if swap else goals)
    _, rewards, terminations, truncations, infos = env.step(_zero_actions(env))
    assert rewards == {"ant_0": 1.0, "ant_1": 1.0}
    assert all(terminations.values()) and not any(truncations.values())
    assert infos["ant_1"]["assignment_distance"] <= env.goal_tolerance
    env.close()


def test_one_ant_on_both_goals_is_not_success():
    """Two goals next to one ant: every goal is near *an* ant, but not each near its own."""
    env = two_ant_reach_v0.parallel_env(min_goal_separation=0.0)
    ant = env.start_positions[0]
    goals = np.stack([ant + [0.1, 0.0], ant - [0.1, 0.0]])
    env.reset(seed=0, options={"goals": goals})
    _, rewards, *_, infos = env.step(_zero_actions(env))
    assert np.all(infos["ant_0"]["goal_distances"] < env.goal_tolerance)
    assert rewards["ant_0"] == 0.0 and not infos["ant_0"]["is_success"]
    env.close()


def test_without_termination_reward_repeats_every_step():
    env = two_ant_reach_v0.parallel_env(terminate_on_success=False, max_cycles=5)
    goals = np.array([[2.0, 2.0], [-2.0, -2.0]])
    env.reset(seed=0, options={"goals": goals})
    move_robots_to(env, goals)
    total = 0.0
    while env.agents:
        _, rewards, terminations, _, _ = env.step(_zero_actions(env))
        assert not any(terminations.values())
        total += rewards["ant_0"]
    assert total == 5.0
    env.close()


_points = arrays(np.float64, (7, 4), elements=st.floats(-6, 6, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(achieved=_points, desired=_points)
def test_compute_reward_is_invariant_to_goal_and_ant_order(achieved, desired):
    env = two_ant_reach_v0.raw_env()
    reward = env.compute_reward(achieved, desired, None)
    swapped_goals = desired[:, [2, 3, 0, 1]]
    swapped_ants = achieved[:, [2, 3, 0, 1]]
    np.testing.assert_array_equal(reward, env.compute_reward(achieved, swapped_goals, None))
    np.testing.assert_array_equal(reward, env.compute_reward(swapped_ants, desired, None))
    for i in range(len(reward)):
        assert env.compute_reward(achieved[i], desired[i], None) == reward[i]
    assert set(np.unique(reward)) <= {0.0, 1.0}


def test_assignment_distance_by_hand():
    ants = np.array([0.0, 0.0, 10.0, 0.0])
    goals = np.array([10.0, 1.0, 0.0, 2.0])
    assert assignment_distance(ants, goals) == pytest.approx(2.0)


def test_flipped_ant_is_flagged_and_episode_goes_on():
    env = two_ant_reach_v0.parallel_env()
    env.reset(seed=0)
    root = env.model.joint("ant_0/root").qposadr[0]
    env.data.qpos[root + 3: root + 7] = [0.0, 1.0, 0.0, 0.0]  # upside down about x
    _, _, terminations, truncations, infos = env.step(_zero_actions(env))
    assert infos["ant_0"]["flipped"] and not infos["ant_1"]["flipped"]
    assert not any(terminations.values()) and not any(truncations.values())
    env.close()


def test_ants_collide_with_each_other():
    """The ants are solid to each other: two torsos placed together are pushed apart."""
    env = two_ant_reach_v0.parallel_env()
    env.reset(seed=0)
    root1 = env.model.joint("ant_1/root").qposadr[0]
    env.data.qpos[root1: root1 + 2] = env.data.qpos[0:2] + [0.3, 0.0]
    env.step(_zero_actions(env))
    gap = np.linalg.norm(env.robots[0].position(env.data) - env.robots[1].position(env.data))
    assert gap > 0.4
    env.close()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"arena_radius": 0.0}, "arena_radius"),
        ({"arena_radius": float("nan")}, "arena_radius"),
        ({"goal_tolerance": -1.0}, "goal_tolerance"),
        ({"min_goal_separation": 20.0}, "min_goal_separation"),
        ({"ant_spacing": 1.0}, "ant_spacing"),
        ({"reset_noise_scale": -0.1}, "reset_noise_scale"),
        ({"min_start_distance": float("inf")}, "min_start_distance"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        two_ant_reach_v0.parallel_env(**kwargs)


def test_infeasible_goal_layout_raises_on_reset():
    env = two_ant_reach_v0.parallel_env(arena_radius=3.0, min_start_distance=5.0)
    with pytest.raises(ValueError, match="could not place the goals"):
        env.reset(seed=0)


def test_bad_goal_option_raises():
    env = two_ant_reach_v0.parallel_env()
    with pytest.raises(ValueError, match=r"options\['goals'\]"):
        env.reset(seed=0, options={"goals": [[0.0, np.nan], [1.0, 1.0]]})


def test_fast_observation_path_matches_its_definition():
    """The gathered observation equals proprioception followed by the documented task slots."""
    env = two_ant_reach_v0.parallel_env()
    observations, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        task = env._task_observations()
        for i, robot in enumerate(env.robots):
            expected = np.concatenate((robot.proprioception(env.data), task[i]))
            np.testing.assert_array_equal(observations[robot.name], expected)
        own, mate = env.robots[0].position(env.data), env.robots[1].position(env.data)
        np.testing.assert_array_equal(observations["ant_0"][27:31], (env.goals - own).ravel())
        np.testing.assert_array_equal(observations["ant_0"][31:33], mate - own)
        np.testing.assert_array_equal(observations["ant_1"][31:33], own - mate)
        actions = {a: rng.uniform(-1, 1, 8) for a in env.agents}
        observations, *_ = env.step(actions)
    env.close()
