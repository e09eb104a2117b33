"""Every fast path agrees with the plain definition it is marked as (`coopskill_envs.core.fast_paths`),
on random states of every task, skill env and robot."""

from __future__ import annotations

import gymnasium
import mujoco
import numpy as np
import pytest
from helpers import move_robots_to

import coopskill_envs
from coopskill_envs.core.fast_paths import fast_path_mismatches, fast_paths
from coopskill_envs.cross_cpu import random_actions
from coopskill_envs.skill_envs import SKILL_ENVS
from coopskill_envs.tasks.bar import BarPushEnv

#: Marked methods each task must have: the fast ones its per-step work goes through.
_BAR = {"_bar_features", "_evaluate_success", "_goal_errors", "_infos", "_observations", "_task_observations"}
EXPECTED = {
    "two_ant_reach_v0": {"_evaluate_success", "_infos", "_observations", "_task_info"},
    "two_ant_bar_push_v2": _BAR,
    "two_manipulator_bar_push_v2": _BAR,
    "two_jaco_bar_moving_v0": _BAR,
}


def mismatches(env, rng: np.random.Generator | None = None) -> list[str]:
    """Of the env and of each robot, on its state and a random valid action."""
    rng = rng or np.random.default_rng(0)
    return fast_path_mismatches(env) + [
        problem for robot in env.robots for problem in fast_path_mismatches(
            robot, data=env.data, action=rng.uniform(-1, 1, robot.action_size)
        )
    ]


def test_every_task_is_listed():
    assert set(coopskill_envs.list_envs()) <= set(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_task_fast_paths_match_their_definitions(name):
    env = coopskill_envs.load_env_module(name).parallel_env()
    assert EXPECTED[name] <= {path.name for path in fast_paths(type(env))}
    rng = np.random.default_rng(7)
    env.reset(seed=11)
    assert mismatches(env) == []
    for t in range(60):
        if not env.agents:
            env.reset(seed=100 + t)
        env.step(random_actions(env, rng))
        assert mismatches(env, rng) == [], f"step {t}"
    # The success test on a solved state too: the team on its goals, the bar on its goal pose.
    env.reset(seed=12)
    if isinstance(env, BarPushEnv):
        env._set_bar_pose(env.goal_pose)
        mujoco.mj_forward(env.model, env.data)
        if getattr(env, "lifted", None) is False:
            env._lifted = True  # the Jaco task's success also asks for the lift on the way
        env._measure()
    else:
        move_robots_to(env, env.goals)
    assert env._plain_success()
    assert mismatches(env) == []


def test_the_retired_ant_v1s_fast_paths_match_their_definitions():
    """The sled without a hinge: its branch of the bar features (no public task has it now)."""
    from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushV1Env

    env = TwoAntBarPushV1Env()
    assert _BAR <= {path.name for path in fast_paths(type(env))}
    rng = np.random.default_rng(7)
    env.reset(seed=11)
    for t in range(60):
        if not env.agents:
            env.reset(seed=100 + t)
        env.step(random_actions(env, rng))
        assert mismatches(env, rng) == [], f"step {t}"
    env.reset(seed=12)
    env._set_bar_pose(env.goal_pose)
    mujoco.mj_forward(env.model, env.data)
    env._measure()
    assert env._plain_success()
    assert mismatches(env) == []


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_the_batched_robot_readers_read_what_each_robot_does(name):
    """`Robot.sensing_reader`, `info_reader` and `sensing_gather` against each robot's own
    `position`, `proprioception` and `info`, on random states of every task."""
    env = coopskill_envs.load_env_module(name).parallel_env()
    robots, robot_class = env.robots, type(env.robots[0])
    read_sensing, read_infos = robot_class.sensing_reader(robots), robot_class.info_reader(robots)
    gather = robot_class.sensing_gather(robots, env.model)
    assert gather is not None  # every registered task's robots have one
    rng = np.random.default_rng(5)
    env.reset(seed=3)
    for _ in range(20):
        env.step(random_actions(env, rng))
        data = env.data
        positions = [v for robot in robots for v in robot.position(data).tolist()]
        proprioception = np.stack([robot.proprioception(data) for robot in robots])
        np.testing.assert_allclose(read_sensing(data), positions + proprioception.ravel().tolist(),
                                   rtol=1e-12, atol=1e-12)
        infos = read_infos(data)
        assert [list(info) for info in infos] == [list(robot.info(data)) for robot in robots]
        for info, robot in zip(infos, robots):
            for key, value in robot.info(data).items():
                np.testing.assert_array_equal(info[key], value)
        source = np.concatenate((data.qpos, data.qvel, data.sensordata, gather.constants))
        gathered = source[gather.proprioception_plus] - source[gather.proprioception_minus]
        np.testing.assert_array_equal(gathered, proprioception)
        np.testing.assert_array_equal(source[gather.positions].ravel(), positions)


def test_a_bar_task_without_a_sensing_gather_observes_the_same():
    """The bar tasks' other source (`Robot.sensing_reader`), for robots that have no gather (an
    arm turned from +x, say): the same observations as the plain definition."""
    for name in ("two_ant_bar_push_v2", "two_manipulator_bar_push_v2"):
        env = coopskill_envs.load_env_module(name).parallel_env()
        env._build_observation_gather(None)
        rng = np.random.default_rng(2)
        env.reset(seed=4)
        for _ in range(10):
            env.step(random_actions(env, rng))
            fast, plain = env._observations(), env._plain_observations()
            assert all(np.array_equal(fast[a], plain[a]) for a in env.possible_agents), name


def test_an_arm_turned_from_x_has_no_sensing_gather():
    from coopskill_envs.robots.fetch import Fetch

    env = coopskill_envs.load_env_module("two_manipulator_bar_push_v2").parallel_env()
    arm = env.robots[0]
    turned = Fetch(arm.name, index=0, base_pos=arm.base_pos, base_yaw=0.5)
    assert Fetch.sensing_gather([turned], env.model) is None


def test_the_robots_infos_are_new_arrays():
    """A stored info keeps its value: the robots' arrays in it are not views into the state."""
    for name in sorted(EXPECTED):
        env = coopskill_envs.load_env_module(name).parallel_env()
        env.reset(seed=0)
        _, _, _, _, infos = env.step(random_actions(env, np.random.default_rng(0)))
        kept = {agent: {k: np.copy(v) for k, v in info.items() if isinstance(v, np.ndarray)}
                for agent, info in infos.items()}
        for _ in range(5):
            env.step(random_actions(env, np.random.default_rng(1)))
        for agent, arrays in kept.items():
            for key, value in arrays.items():
                np.testing.assert_array_equal(infos[agent][key], value, err_msg=f"{name} {agent} {key}")
                assert not np.shares_memory(infos[agent][key], env.data.qpos)
                assert not np.shares_memory(infos[agent][key], env.data.sensordata)


def test_fetch_proprioception_and_action_writer_are_checked():
    env = coopskill_envs.load_env_module("two_manipulator_bar_push_v2").parallel_env()
    assert {path.name for path in fast_paths(type(env.robots[0]))} == {
        "_written_mocap_target", "proprioception"
    }


@pytest.mark.parametrize("env_id", sorted(SKILL_ENVS))
def test_skill_env_fast_paths_match_their_definitions(env_id):
    env = gymnasium.make(env_id).unwrapped
    rng = np.random.default_rng(3)
    env.reset(seed=5)
    for _ in range(20):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert mismatches(env.task) == []


def test_a_drifted_fast_path_is_reported(monkeypatch):
    env = coopskill_envs.load_env_module("two_ant_reach_v0").parallel_env()
    env.reset(seed=0)
    plain = env._plain_observations
    monkeypatch.setattr(env, "_observations", lambda: {a: o + 1e-9 for a, o in plain().items()})
    assert [p.split(":")[0] for p in mismatches(env)] == [
        "TwoAntReachEnv._observations differs from _plain_observations"
    ]


@pytest.mark.parametrize("name", ["ant", "arm", "arm_object", "ant_diayn"])
def test_a_primitives_unchecked_act_is_its_network(name):
    """`SkillPolicy.act`, the skill hierarchy's per-step call, on the network's frozen tensors."""
    import primitives

    policy = primitives.load(name)
    rng = np.random.default_rng(4)
    for n in (1, 2, 5):
        observations = rng.normal(size=(n, policy.obs_size)).astype(np.float32)
        skills = rng.normal(size=(n, policy.skill_dim)).astype(np.float32)
        assert fast_path_mismatches(policy, observations=observations, skills=skills) == []
        assert policy(observations, skills).tobytes() == policy.act(observations, skills).tobytes()


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_one_agents_info_is_what_every_agents_infos_hold_for_it(name):
    """`MultiRobotEnv.info` builds one agent's info alone (what the goal envs keep), the same
    keys in the same order and the same bits as `infos`."""
    from helpers import info_fingerprint

    env = coopskill_envs.load_env_module(name).parallel_env()
    rng = np.random.default_rng(3)
    env.reset(seed=5)
    for _ in range(15):
        env.step(random_actions(env, rng))
        infos = env.infos()
        for agent in env.possible_agents:
            one = env.info(agent)
            assert list(one) == list(infos[agent])
            assert info_fingerprint(one) == info_fingerprint(infos[agent])
