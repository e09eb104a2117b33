"""The hierarchical skill env's contract, with stand-in primitives (no trained weights needed)."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from helpers import LinearPrimitive, move_robots_to
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import coopskill_envs
from baselines.envs.hierarchy import PrimitiveMismatchError, SkillHierarchyEnv
from coopskill_envs.core import ActionError
from coopskill_envs.robots import robot_spec

# Tasks whose robots the stand-in fits; every task with ants joins through its robots' kind.
ANT_TASKS = ["two_ant_reach_v0"]


def make(task="two_ant_reach_v0", **kwargs):
    kwargs.setdefault("primitives", LinearPrimitive())
    kwargs.setdefault("skill_interval", 5)
    return SkillHierarchyEnv(task, **kwargs)


@pytest.mark.parametrize("task", ANT_TASKS)
def test_passes_gymnasium_and_sb3_checkers(task):
    env = make(task)
    gymnasium_check_env(env, skip_render_check=True)
    sb3_check_env(make(task), warn=True)
    env.close()


def test_spaces():
    env = make()
    assert env.action_space.shape == (4,)
    assert set(env.observation_space.spaces) == {"observation", "achieved_goal", "desired_goal"}
    observation, info = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    assert observation["observation"].shape == env.task.physical_state_space.shape
    assert info["low_level_steps"] == 0


def test_observation_part_carries_no_copy_of_the_goal():
    # HER relabels desired_goal; a stale goal inside "observation" would contradict it.
    env = make()
    first, _ = env.reset(seed=0, options={"goals": np.array([[2.0, 2.0], [-2.0, -2.0]])})
    second, _ = env.reset(seed=0, options={"goals": np.array([[3.0, -1.0], [-1.0, 3.0]])})
    assert not np.array_equal(first["desired_goal"], second["desired_goal"])
    np.testing.assert_array_equal(first["observation"], second["observation"])
    env.close()


def test_one_step_is_skill_interval_low_level_steps():
    env = make(skill_interval=7)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert info["low_level_steps"] == 7
    _, _, _, _, info = env.step(np.ones(4, np.float32))
    assert info["low_level_steps"] == 14


def test_reward_equals_compute_reward_and_truncates_at_task_limit():
    env = make(task_kwargs={"max_cycles": 23}, skill_interval=5)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    steps = 0
    while True:
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        assert reward == env.compute_reward(observation["achieved_goal"], observation["desired_goal"], info)
        assert info["is_success"] == (reward == 1.0)
        if terminated or truncated:
            break
    assert truncated and not terminated
    assert steps == 5 and info["low_level_steps"] == 23
    del rng


def test_success_gives_reward_and_optionally_terminates():
    for terminate in (False, True):
        env = make(terminate_on_success=terminate)
        goals = np.array([[2.0, 2.0], [-2.0, -2.0]])
        env.reset(seed=0, options={"goals": goals})
        move_robots_to(env.task, goals)
        _, reward, terminated, truncated, info = env.step(np.zeros(4, np.float32))
        assert info["success_during_interval"]
        if terminate:
            assert terminated and reward == 1.0 and info["low_level_steps"] == 1
        else:
            assert not terminated and info["low_level_steps"] == 5
            assert reward == float(info["is_success"])


def test_same_seed_same_trajectory():
    def run():
        env = make()
        env.reset(seed=3)
        env.action_space.seed(3)
        out = []
        for _ in range(10):
            observation, reward, *_ = env.step(env.action_space.sample())
            out.append(observation["observation"].tobytes() + np.float64(reward).tobytes())
        return out

    assert run() == run()


def test_skills_are_normalised_per_robot():
    env = make()
    env.reset(seed=0)
    # One primitive for both ants: one group, its skills stacked in agent order.
    (skills,) = env._prepare_action(np.array([0.5, 0.0, 0.0, -0.2], np.float32))
    np.testing.assert_allclose(skills, [[1.0, 0.0], [0.0, -1.0]])
    (raw,) = make(normalize_skills=False)._prepare_action(np.array([0.5, 0.0, 0.0, -0.2], np.float32))
    np.testing.assert_allclose(raw, [[0.5, 0.0], [0.0, -0.2]])


def ball_primitive(seed: int = 0) -> LinearPrimitive:
    """A stand-in primitive whose skills lie in the unit ball (a ``metra_speed`` one's record)."""
    primitive = LinearPrimitive(seed=seed)
    primitive.skill_space = "ball"
    return primitive


def test_a_ball_primitive_keeps_each_robots_speed_and_a_sphere_one_is_projected():
    env = make(primitives=ball_primitive())
    env.reset(seed=0)
    # Inside the ball: as given; outside (the action box's corner): onto the sphere; 0 stays 0.
    (skills,) = env._prepare_action(np.array([0.3, 0.4, 1.0, 1.0], np.float32))
    np.testing.assert_allclose(skills, [[0.3, 0.4], [2**-0.5, 2**-0.5]], rtol=1e-6)
    (still,) = env._prepare_action(np.zeros(4, np.float32))
    assert not still.any()
    mixed = make(primitives={"ant_0": ball_primitive(), "ant_1": LinearPrimitive(seed=1)})
    mixed.reset(seed=0)
    ball_part, sphere_part = mixed._prepare_action(np.array([0.3, 0.4, 0.3, 0.4], np.float32))
    np.testing.assert_allclose(ball_part, [[0.3, 0.4]], rtol=1e-6)
    np.testing.assert_allclose(sphere_part, [[0.6, 0.8]], rtol=1e-6)
    odd = LinearPrimitive()
    odd.skill_space = "cube"
    with pytest.raises(ValueError, match="ant_0.*skill_space must be one of.*got 'cube'"):
        make(primitives=odd)


@pytest.mark.parametrize("space", ["sphere", "ball"])
def test_only_a_ball_primitive_acts_differently_at_half_speed(space):
    def run(length: float) -> bytes:
        primitive = LinearPrimitive()
        primitive.skill_space = space
        env = make(primitives=primitive)
        env.reset(seed=0)
        observation, *_ = env.step(np.array([length, 0.0, 0.0, -length], np.float32))
        return observation["observation"].tobytes()

    assert (run(0.5) != run(1.0)) == (space == "ball")


@pytest.mark.parametrize(
    "action", [np.zeros(3), np.zeros((2, 2)), np.array([0, np.nan, 0, 0]), np.array(["a"] * 4)]
)
def test_bad_skill_actions_raise(action):
    env = make()
    env.reset(seed=0)
    with pytest.raises(ActionError, match="skill action"):
        env.step(action)


def test_primitive_that_does_not_fit_raises():
    with pytest.raises(PrimitiveMismatchError, match="ant_0.*size 30.*proprioception has size 27"):
        make(primitives=LinearPrimitive(obs_size=30))
    with pytest.raises(PrimitiveMismatchError, match="actions of size 6"):
        make(primitives=LinearPrimitive(action_size=6))
    with pytest.raises(PrimitiveMismatchError, match="exactly the agents"):
        make(primitives={"ant_0": LinearPrimitive()})


def test_per_agent_primitives_with_different_skill_sizes():
    env = make(
        primitives={"ant_0": LinearPrimitive(skill_dim=2), "ant_1": LinearPrimitive(skill_dim=3, seed=1)}
    )
    assert env.action_space.shape == (5,)
    env.reset(seed=0)
    env.step(np.zeros(5, np.float32))


def test_task_with_termination_is_refused():
    from coopskill_envs import two_ant_reach_v0

    with pytest.raises(ValueError, match="terminate_on_success=False"):
        SkillHierarchyEnv(two_ant_reach_v0.parallel_env(), primitives=LinearPrimitive())


def test_unknown_skill_interval_raises():
    with pytest.raises(ValueError, match="skill_interval"):
        make(skill_interval=0)


@pytest.mark.parametrize("scale", [0.0, -0.5, 1.5, float("nan")])
def test_bad_action_scale_raises(scale):
    with pytest.raises(ValueError, match="action_scale"):
        make(action_scale=scale)


def test_action_scale_multiplies_every_primitive_action():
    full, scaled = make(action_scale=1.0), make(action_scale=0.6)
    skills = np.array([0.6, -0.8, 1.0, 0.0])
    for env in (full, scaled):
        env.reset(seed=2)
    parts = full._prepare_action(skills)
    unscaled, reduced = full._act_one_step(parts), scaled._act_one_step(parts)
    assert unscaled.shape == (len(full.task.possible_agents), full.task.robots[0].action_size)
    assert (np.abs(unscaled).max(axis=1) > 0.1).all()  # a row per agent
    np.testing.assert_allclose(reduced, unscaled * 0.6, rtol=1e-6)
    full.close()
    scaled.close()


def test_default_action_scale_is_the_robot_kinds():
    from coopskill_envs.robots.ant import Ant

    env = make()
    assert Ant.spec.action_scale == 0.6
    assert env.action_scales == dict.fromkeys(env.task.possible_agents, Ant.spec.action_scale)
    env.close()


def test_registered_with_gymnasium():
    env = gymnasium.make("coopskill/TwoAntReachSkills-v0", primitives=LinearPrimitive())
    assert isinstance(env.unwrapped, SkillHierarchyEnv)
    env.close()


def test_default_primitives_are_the_shipped_ones():
    import primitives

    env = SkillHierarchyEnv("two_ant_reach_v0", skill_interval=2)
    shipped = primitives.load("ant")
    assert env.policies["ant_0"].robot == "ant" and env.policies["ant_0"] is env.policies["ant_1"]
    assert env.skill_dims == [shipped.skill_dim] * 2
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["low_level_steps"] == 2


def _robot_kinds(task: str) -> set[str]:
    return {robot.kind for robot in coopskill_envs.load_env_module(task).raw_env().robots}


#: Tasks whose robots ship no primitive yet (the Jaco's is issue 42's item 3): no hierarchy.
WITHOUT_PRIMITIVES = {"two_jaco_bar_moving_v0"}


@pytest.mark.parametrize("task", sorted(WITHOUT_PRIMITIVES))
def test_a_task_without_shipped_primitives_says_so(task):
    assert all(not robot_spec(kind).primitives for kind in _robot_kinds(task))
    with pytest.raises(PrimitiveMismatchError, match="no primitive is shipped for robot kind"):
        SkillHierarchyEnv(task, skill_interval=2)


@pytest.mark.parametrize("task", sorted(set(coopskill_envs.list_envs()) - WITHOUT_PRIMITIVES))
def test_every_task_builds_with_its_robots_shipped_primitives(task):
    import primitives

    env = SkillHierarchyEnv(task, skill_interval=2)
    for robot in env.task.robots:
        shipped = primitives.load(robot.kind)
        assert env.policies[robot.name].robot == shipped.robot
    gymnasium_check_env(env, skip_render_check=True)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert info["low_level_steps"] == 2 and reward in (0.0, 1.0)
    env.close()


class _RecordingObjectPrimitive(LinearPrimitive):
    """A linear primitive that declares the object observation and keeps what it is given."""

    def __init__(self, **kwargs) -> None:
        from coopskill_envs.robots.object_features import OBJECT_OBSERVATION

        super().__init__(**kwargs)
        self.observation = OBJECT_OBSERVATION
        self.seen: list[np.ndarray] = []

    def __call__(self, observation, z):
        self.seen.append(np.array(observation))
        return super().__call__(observation, z)


def _first_observations_seen(task_name: str, primitive: _RecordingObjectPrimitive):
    """The observations an object-aware primitive gets at the first step, and the expected ones
    (proprioception, then task_object_features, the skill env's definition)."""
    from coopskill_envs.robots.object_features import task_object_features

    env = make(task_name, skill_interval=1, primitives=primitive)
    env.reset(seed=0)
    task = env.task
    expected = np.stack([np.concatenate((r.proprioception(task.data), task_object_features(task, r)))
                         for r in task.robots])
    env.step(env.action_space.sample())
    return primitive.seen[0], expected


def test_object_aware_primitive_gets_the_bars_features():
    """A primitive that declares the object observation gets proprioception + the bar's 6
    features (task_object_features, the skill env's definition); a plain one, 6 numbers."""
    seen, expected = _first_observations_seen(
        "two_manipulator_bar_push_v2", _RecordingObjectPrimitive(robot="arm", obs_size=12, action_size=3))
    np.testing.assert_array_equal(seen, expected)
    with pytest.raises(PrimitiveMismatchError, match="size 12.*with the object's 6 features"):
        make("two_manipulator_bar_push_v2",
             primitives=_RecordingObjectPrimitive(robot="arm", obs_size=12 - 1, action_size=3))
    with pytest.raises(PrimitiveMismatchError, match="observes an object, and task .* has none"):
        make(primitives=_RecordingObjectPrimitive(robot="ant", obs_size=33))  # reach: no object


def test_object_aware_ant_primitive_gets_the_sleds_features():
    """On two_ant_bar_push_v2 an ant primitive that observes an object gets the gate's 6 features
    from the torso (world frame), the definition of the ant's skill env."""
    seen, expected = _first_observations_seen(
        "two_ant_bar_push_v2", _RecordingObjectPrimitive(robot="ant", obs_size=33, action_size=8))
    np.testing.assert_array_equal(seen, expected)
    # The gate's posts lie ahead of the ants (+y), each post's near face about 2.25 m from the
    # torso behind it (2.4 m behind the centre line, less half the gate's depth), give or take the
    # start noise (0.1 m of the gate's x-y; its 0.1 rad of heading moves a post by up to 0.13 m,
    # and the nearest point off straight ahead by up to 0.23 m).
    for features in expected[:, 27:]:
        assert 1.9 < features[1] < 2.6 and abs(features[0]) < 0.25


def test_shipped_object_aware_arm_primitive_drives_the_arm_bar_push():
    env = SkillHierarchyEnv("two_manipulator_bar_push_v2", primitives="arm_object", skill_interval=2)
    assert all(policy.observes_object for policy in env.policies.values())
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert info["low_level_steps"] == 2 and reward in (0.0, 1.0)
    env.close()
