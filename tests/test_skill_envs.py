"""The single-robot skill envs: Gymnasium's checker, and the layout contract with the tasks."""

from __future__ import annotations

import gymnasium
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import coopskill_envs  # noqa: F401  (registers the skill envs)
from coopskill_envs.core import ActionError, ResetError
from coopskill_envs.robots.ant import AntSkillEnv
from coopskill_envs.skill_envs import SKILL_ENVS
from coopskill_envs.tasks.two_ant_reach import TwoAntReachEnv

pytestmark = pytest.mark.filterwarnings("ignore:.*infinity.*:UserWarning")


@pytest.fixture(params=sorted(SKILL_ENVS))
def env_id(request):
    return request.param


def test_gymnasium_check_env(env_id):
    env = gymnasium.make(env_id)
    # Render modes are checked in test_rgb_array_render; "human" needs a display.
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_time_limit_and_reward_free(env_id):
    env = gymnasium.make(env_id)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert reward == 0.0 and not terminated
        steps += 1
    assert steps == SKILL_ENVS[env_id][1]


def test_seeded_rollouts_are_identical(env_id):
    def run(seed: int) -> np.ndarray:
        env = gymnasium.make(env_id).unwrapped
        rng = np.random.default_rng(1)
        obs, info = env.reset(seed=seed)
        out = [np.concatenate((obs, info["skill_input"]))]
        for _ in range(20):
            obs, _, _, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
            out.append(np.concatenate((obs, info["skill_input"])))
        return np.stack(out)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_skill_input_is_exposed(env_id):
    env = gymnasium.make(env_id).unwrapped
    _, info = env.reset(seed=0)
    assert info["skill_input"].shape == env.skill_input_space.shape
    np.testing.assert_array_equal(info["skill_input"], env.skill_input())
    _, _, _, _, info = env.step(env.action_space.sample())
    np.testing.assert_array_equal(info["skill_input"], env.skill_input())
    assert info["skill_input"] is not env.skill_input(), "skill_input must be a new array"


def test_observation_does_not_share_memory(env_id):
    env = gymnasium.make(env_id).unwrapped
    obs, _ = env.reset(seed=0)
    obs2, *_ = env.step(np.zeros(env.action_space.shape))
    assert not np.shares_memory(obs, obs2)
    assert not np.shares_memory(obs, env.data.qpos) and not np.shares_memory(obs, env.data.qvel)


@pytest.mark.parametrize("action", [np.zeros(7), np.full(8, np.nan)])
def test_bad_action_raises(action):
    env = AntSkillEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="AntSkillEnv: action"):
        env.step(action)


def test_rgb_array_render(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.std() > 1.0
    env.close()


# --- the ant: observation layout equals its per-agent observation in the two-ant tasks ---------
def test_ant_observation_is_the_task_proprioception():
    """Put the lone ant in the exact joint state of ant_0 of two_ant_reach: the skill env's
    observation must equal the first 27 entries of ant_0's per-agent task observation."""
    task = TwoAntReachEnv()
    skill = AntSkillEnv()
    assert skill.observation_space.shape == (skill.robot.proprioception_size,)
    task_obs, _ = task.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(30):
        actions = {a: rng.uniform(-1, 1, 8) for a in task.agents}
        task_obs, *_ = task.step(actions)
    skill.reset(seed=0)
    for i, agent in enumerate(task.possible_agents):
        ant = task.robots[i]
        skill.data.qpos[skill.robot.qpos_index] = task.data.qpos[ant.qpos_index]
        skill.data.qvel[skill.robot.qvel_index] = task.data.qvel[ant.qvel_index]
        mujoco.mj_forward(skill.model, skill.data)
        np.testing.assert_array_equal(skill.robot.proprioception(skill.data), task_obs[agent][:27])
        np.testing.assert_array_equal(skill.skill_input(), ant.position(task.data))


def test_ant_full_skill_input():
    env = AntSkillEnv(skill_input="full")
    obs, info = env.reset(seed=0)
    assert info["skill_input"].shape == (29,)
    np.testing.assert_array_equal(info["skill_input"][2:], obs)
    np.testing.assert_array_equal(info["skill_input"][:2], info["torso_xy"])


def test_ant_bad_skill_input():
    with pytest.raises(ValueError, match="skill_input must be one of"):
        AntSkillEnv(skill_input="joints")


# --- the arm ------------------------------------------------------------------------------------
def test_arm_observation_is_the_fetch_proprioception():
    from coopskill_envs.robots.fetch import ArmSkillEnv

    env = ArmSkillEnv()
    obs, info = env.reset(seed=0)
    assert obs.shape == (env.robot.proprioception_size,) == (6,)
    np.testing.assert_array_equal(obs, env.robot.proprioception(env.data))
    np.testing.assert_array_equal(info["skill_input"], info["box_pos"][:2])  # default: "box"
    objects = ArmSkillEnv(skill_input="objects")
    _, info = objects.reset(seed=0)
    np.testing.assert_array_equal(info["skill_input"][:3], info["box_pos"])
    np.testing.assert_array_equal(info["skill_input"][3:], info["grip_pos"])


def test_arm_start_heights_and_a_push_moves_the_box():
    from coopskill_envs.robots.fetch import ArmSkillEnv

    env = ArmSkillEnv(start_height=(0.46, 0.46), box_noise=0.0)
    _, info = env.reset(seed=0)
    start = info["box_xy"].copy()
    for _ in range(15):
        *_, info = env.step(np.array([1.0, 0.0, 0.0]))
    assert info["box_xy"][0] - start[0] > 0.05, "pushing +x from a low start must move the box"
    with pytest.raises(ValueError, match="start_height"):
        ArmSkillEnv(start_height=(0.3, 0.5))


def test_arm_observation_is_the_task_proprioception():
    """The lone arm in the joint state of each arm of two_manipulator_bar_push reads the same
    6 numbers as the first 6 entries of that arm's per-agent task observation."""
    from coopskill_envs import two_manipulator_bar_push_v2
    from coopskill_envs.robots.fetch import ArmSkillEnv

    task = two_manipulator_bar_push_v2.parallel_env()
    skill = ArmSkillEnv()
    task_obs, _ = task.reset(seed=3)
    skill.reset(seed=0)
    for i, agent in enumerate(task.possible_agents):
        arm = task.robots[i]
        skill.data.qpos[skill.robot.qpos_index] = task.data.qpos[arm.qpos_index]
        skill.data.qvel[skill.robot.qvel_index] = task.data.qvel[arm.qvel_index]
        mujoco.mj_forward(skill.model, skill.data)
        np.testing.assert_allclose(skill.robot.proprioception(skill.data), task_obs[agent][:6],
                                   atol=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(10):
        task_obs, *_ = task.step({a: rng.uniform(-1, 1, 3) for a in task.agents})
    for i, agent in enumerate(task.possible_agents):
        np.testing.assert_array_equal(task_obs[agent][:6], task.robots[i].proprioception(task.data))


@pytest.mark.parametrize(("seed", "options"), [
    (-1, None), (True, None), (1.5, None), ("0", None), (3, "options"), (3, [1]), (None, 5),
])
def test_bad_reset_is_refused_before_anything_changes(env_id, seed, options):
    env = gymnasium.make(env_id).unwrapped
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    before = (env.data.qpos.tobytes(), env.data.qvel.tobytes(), env.data.time,
              repr(env.np_random.bit_generator.state))
    with pytest.raises(ResetError, match="seed" if options is None else "options"):
        env.reset(seed=seed, options=options)
    assert (env.data.qpos.tobytes(), env.data.qvel.tobytes(), env.data.time,
            repr(env.np_random.bit_generator.state)) == before
    # An unknown option key is refused too, before anything changes.
    with pytest.raises(ResetError, match="unknown key 'goals'"):
        env.reset(seed=2, options={"goals": "a typo"})
    assert (env.data.qpos.tobytes(), env.data.qvel.tobytes(), env.data.time,
            repr(env.np_random.bit_generator.state)) == before
    first, _ = env.reset(seed=2)
    again, _ = env.reset(seed=np.int64(2), options={})
    np.testing.assert_array_equal(first, again)


@pytest.mark.parametrize("action", [[[0.0] * 4, [0.0] * 5], "action", None, {"a": 0.0},
                                    np.zeros(8, dtype=complex), np.zeros(8, dtype=object)])
def test_non_array_action_raises_action_error(action):
    env = AntSkillEnv()
    env.reset(seed=0)
    with pytest.raises(ActionError, match="AntSkillEnv: action"):
        env.step(action)


def test_torch_action_steps_as_its_values():
    torch = pytest.importorskip("torch")
    envs = [AntSkillEnv(), AntSkillEnv()]
    for env in envs:
        env.reset(seed=0)
    action = torch.linspace(-1, 1, 8, requires_grad=True) * 0.5
    obs, *_ = envs[0].step(action)
    expected, *_ = envs[1].step(action.detach().numpy())
    np.testing.assert_array_equal(obs, expected)
    obs, *_ = envs[0].step(action.to(torch.bfloat16))
    expected, *_ = envs[1].step(action.detach().to(torch.bfloat16).float().numpy())
    np.testing.assert_array_equal(obs, expected)


def test_arm_object_observation_layout():
    """With observe_object the observation is the proprioception, then the box's point nearest
    to the grip site minus the grip site, then that point's velocity (base frame = world here)."""
    from coopskill_envs.robots.fetch import ArmSkillEnv

    env = ArmSkillEnv(observe_object=True)
    assert env.observation_space.shape == (12,)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[:6], env.robot.proprioception(env.data))
    box, grip = info["box_pos"], info["grip_pos"]
    nearest = np.clip(grip, box - 0.025, box + 0.025)  # the box starts axis-aligned
    np.testing.assert_allclose(obs[6:9], nearest - grip, atol=1e-6)
    np.testing.assert_allclose(obs[9:], 0.0, atol=1e-9)  # at rest
    for _ in range(8):
        obs, *_ = env.step(np.array([1.0, 0.0, 0.0]))
    assert obs[9] > 0.1, f"pushing +x: the box's nearest point must move +x, got {obs[9:]}"
    # The fingers (about 2 cm thick) touch the box: its nearest point is that close to the grip site.
    assert np.linalg.norm(obs[6:9]) < 0.04, f"pushing, the gripper touches the box: {obs[6:9]}"


def test_ant_object_observation_layout_and_its_sled():
    """With observe_object the ant's observation is its proprioception, then the sled's point
    nearest the torso centre minus that centre, then that point's velocity (world frame); the
    sled starts on a circle around the ant, and an ant walking into it moves it."""
    from coopskill_envs.robots.ant import AntSkillEnv

    env = AntSkillEnv(observe_object=True)
    assert env.observation_space.shape == (33,) and env.skill_input_space.shape == (2,)
    starts = []
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        np.testing.assert_array_equal(obs[:27], env.robot.proprioception(env.data))
        torso = env.data.xpos[env.robot.torso_body]
        center = np.array([*info["object_xy"], 0.2 + 0.002])
        nearest = np.clip(torso, center - [0.3, 0.3, 0.2], center + [0.3, 0.3, 0.2])
        np.testing.assert_allclose(obs[27:30], nearest - torso, atol=1e-9)
        np.testing.assert_allclose(obs[30:], 0.0, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(info["object_xy"]), 1.5)
        assert abs(np.arctan2(info["object_xy"][1], info["object_xy"][0])) <= 0.5
        np.testing.assert_array_equal(info["skill_input"], [0.0, 0.0])  # the travel, from the start
        starts.append(info["object_xy"])
    assert len({tuple(np.round(s, 3)) for s in starts}) == 4
    # Kick the sled directly: it slides on its joints, its travel is the skill input.
    env.reset(seed=0)
    env.data.qvel[env._object_qvel] = [1.0, 0.0]
    obs, _, _, _, info = env.step(np.zeros(8))
    assert info["object_travel"][0] > 0.01 and obs[30] > 0.1
    np.testing.assert_array_equal(info["skill_input"], info["object_travel"])
    both = AntSkillEnv(observe_object=True, skill_input="xy+object")
    _, info = both.reset(seed=0)
    np.testing.assert_array_equal(info["skill_input"], [*info["torso_xy"], 0.0, 0.0])
    with pytest.raises(ValueError, match="needs observe_object"):
        AntSkillEnv(skill_input="object")
    with pytest.raises(ValueError, match="object_distance must be >="):
        AntSkillEnv(observe_object=True, object_distance=0.5)
    plain_obs, _ = AntSkillEnv().reset(seed=0)
    assert plain_obs.shape == (27,)


def test_nearest_point_on_a_turned_box():
    from coopskill_envs.robots.object_features import nearest_point_on_box

    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 degrees about z
    center, half = np.array([1.0, 2.0, 0.5]), np.array([0.4, 0.025, 0.025])  # long along world y
    np.testing.assert_allclose(nearest_point_on_box(center, turn, half, [1.3, 2.1, 0.6]),
                               [1.025, 2.1, 0.525])
    np.testing.assert_allclose(nearest_point_on_box(center, turn, half, [0.9, 3.0, 0.5]),
                               [0.975, 2.4, 0.5])
    inside = np.array([1.01, 1.9, 0.49])
    np.testing.assert_allclose(nearest_point_on_box(center, turn, half, inside), inside)


def test_bar_object_features_match_the_definition():
    """two_manipulator_bar_push gives each arm the bar's nearest point and velocity as the skill
    env defines them, checked on a constructed bar pose and velocity by hand."""
    from coopskill_envs import two_manipulator_bar_push_v2
    from coopskill_envs.robots.object_features import task_object_features

    task = two_manipulator_bar_push_v2.parallel_env()
    task.reset(seed=0, options={"bar": (0.6, 0.05, np.pi / 2)})  # long axis along world y
    bar = task.data.qpos[task._bar_qpos][:3].copy()
    v, w = np.array([0.2, -0.1, 0.0]), 0.5
    task.data.qvel[task._bar_qvel] = [*v, 0.0, 0.0, w]  # the bar's own z is the world's z
    mujoco.mj_forward(task.model, task.data)
    half = np.array([0.025, 0.4, 0.025])  # world axes
    for robot in task.robots:
        grip = robot.grip_position(task.data).copy()
        nearest = np.clip(grip, bar - half, bar + half)
        r = nearest - bar
        features = task_object_features(task, robot)
        np.testing.assert_allclose(features[:3], nearest - grip, atol=1e-9)  # base yaw 0
        np.testing.assert_allclose(features[3:], v + np.array([-w * r[1], w * r[0], 0.0]), atol=1e-9)
    assert abs(task_object_features(task, task.robots[0])[1]) > 0.0  # arm_0 is past the bar's end
