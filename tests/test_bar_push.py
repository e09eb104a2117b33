"""The bar-push tasks: the measured claims of their env cards, the goal view, the contact
bookkeeping and the Fetch robot on its own. (The API contract is in test_env_contract.py.)"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from helpers import command_module

from baselines.run.evaluation import eval_seeds
from coopskill_envs import two_ant_bar_push_v2, two_manipulator_bar_push_v2
from coopskill_envs.arenas import table_arena
from coopskill_envs.robots.fetch import (
    FETCH_ACTION_SCALE,
    FETCH_FRAME_SKIP,
    FETCH_HOME,
    FETCH_TABLE_TOP,
    Fetch,
    fetch_table_layout,
)
from coopskill_envs.scripted import (
    ANT_MAX_PUSH,
    ANT_PUSH_GAIT,
    ant_gait,
    arm_pushers,
    constant_actions,
    open_loop_push,
    push_bar_ends,
    ram_bar,
    run_episode,
    wall_push_force,
    wall_push_scene,
)
from coopskill_envs.tasks.bar import heading_error, heading_features
from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushV0Env, TwoAntBarPushV1Env

GRAVITY = 9.81
#: The current bar tasks and the retired ant v1 (a sled without a hinge), for the shared rules.
BAR_TASKS = [two_ant_bar_push_v2.parallel_env, TwoAntBarPushV1Env, two_manipulator_bar_push_v2.parallel_env]


@pytest.fixture(scope="module")
def ant_env():
    """The retired v1 (a 30 kg sled), whose claims stay true of its task class."""
    env = TwoAntBarPushV1Env()
    yield env
    env.close()


@pytest.fixture(scope="module")
def ant_v0_env():
    """The retired v0 (a free 4 kg bar), whose claims stay true of its task class."""
    env = TwoAntBarPushV0Env()
    yield env
    env.close()


@pytest.fixture(scope="module")
def arm_env():
    env = two_manipulator_bar_push_v2.parallel_env()
    yield env
    env.close()


# --- two ants, v1: the sled, by measurement ----------------------------------------------------
def test_the_sled_slides_only_and_its_friction_is_its_joints(ant_env):
    model = ant_env.model
    joints = [j for j in range(model.njnt) if model.jnt_bodyid[j] == ant_env._bar_body]
    assert [model.jnt_type[j] for j in joints] == [mujoco.mjtJoint.mjJNT_SLIDE] * 2
    friction = ant_env.bar.friction * ant_env.bar.mass * GRAVITY
    np.testing.assert_allclose(model.dof_frictionloss[[model.jnt_dofadr[j] for j in joints]], friction)
    assert friction == pytest.approx(7.5, abs=0.01)


def test_one_ants_push_cannot_slide_the_sled_but_two_can():
    """External pushes of one ant's strongest measured push (ANT_MAX_PUSH) at one end, or at both."""
    env = TwoAntBarPushV1Env(terminate_on_success=False)
    for ends, moves in (((0,), False), ((1,), False), ((0, 1), True)):
        env.reset(seed=0)
        start = env.bar_pose()
        for _ in range(100):
            push_bar_ends(env, ends=ends, max_force=ANT_MAX_PUSH, speed=1.0, stop_distance=0.0)
            env.step({a: np.zeros(8) for a in env.agents})
        env.data.xfrc_applied[:] = 0.0
        moved = float(np.hypot(*(env.bar_pose()[:2] - start[:2])))
        assert (moved > 0.3) if moves else (moved < 0.02), (ends, moved)
        assert env.bar_pose()[2] == start[2]  # a sled does not turn


@pytest.mark.parametrize("speed", [1.0, 3.0])
def test_an_ant_running_into_the_sled_neither_moves_it_far_nor_flips(ant_env, speed):
    for seed in range(2):
        result = ram_bar(ant_env, seed=seed, speed=speed)
        assert result["shift"] < 0.5 * ant_env.position_tolerance, result
        assert not result["flipped"], result


# --- two ants, the retired v0 --------------------------------------------------------------------
def test_stored_gait_still_pushes_as_hard_as_measured(ant_v0_env):
    mean, _, flipped = wall_push_force(*wall_push_scene(0.4, ant_v0_env.bar.friction), ANT_PUSH_GAIT)
    assert mean == pytest.approx(ANT_MAX_PUSH, abs=0.1) and not flipped


def test_one_ant_cannot_slide_the_v0_bar_but_two_can(ant_v0_env):
    friction = ant_v0_env.bar.friction * ant_v0_env.bar.mass * GRAVITY
    ant_weight = 0.911 * GRAVITY  # a horizontal push beyond this makes the feet slip (friction 1)
    assert ANT_MAX_PUSH < ant_weight < friction < 2 * ANT_MAX_PUSH


@pytest.mark.parametrize("speed", [1.0, 3.0])
def test_an_ant_running_into_the_v0_bar_neither_launches_it_nor_flips(ant_v0_env, speed):
    for seed in range(2):
        result = ram_bar(ant_v0_env, seed=seed, speed=speed)
        assert result["shift"] < ant_v0_env.position_tolerance, result
        assert result["speed"] < 1.0, result
        assert not result["flipped"], result


def test_the_same_run_launches_a_light_bar():
    env = TwoAntBarPushV0Env(bar_mass=0.1, terminate_on_success=False)
    assert ram_bar(env, seed=0, speed=3.0)["shift"] > 1.0


def test_pushing_both_ends_of_the_v0_bar_succeeds_and_one_end_alone_does_not(ant_v0_env):
    def both(env):
        return push_bar_ends(env, ends=(0, 1), max_force=ANT_MAX_PUSH)

    for seed in range(6):
        assert run_episode(ant_v0_env, seed=seed, before_step=both)["is_success"], seed
    for seed, end in [(0, 0), (1, 1), (2, 0)]:
        def one(env, end=end):
            return push_bar_ends(env, ends=(end,), max_force=ANT_MAX_PUSH)

        result = run_episode(ant_v0_env, seed=seed, before_step=one)
        assert not result["is_success"] and result["steps"] == ant_v0_env.max_cycles, (seed, end)
        # The pushed end got where it was going; the bar turned instead of translating.
        assert result["heading_error"] > ant_v0_env.heading_tolerance


# --- two arms: scripted pushers ---------------------------------------------------------------
def test_two_scripted_arms_succeed_and_one_alone_does_not(arm_env):
    seeds = range(20)
    both = [run_episode(arm_env, seed=s, actions=arm_pushers((True, True))) for s in seeds]
    assert sum(r["is_success"] for r in both) >= 0.8 * len(seeds)
    for active in [(True, False), (False, True)]:
        alone = [run_episode(arm_env, seed=s, actions=arm_pushers(active)) for s in range(10)]
        assert sum(r["is_success"] for r in alone) <= 0.1 * len(alone), active
        pusher = active.index(True)
        assert all(r["contact_impulse_share"] == (1.0 if pusher == 0 else 0.0) for r in alone)
    shares = [r["contact_impulse_share"] for r in both]
    assert 0.3 < np.mean(shares) < 0.7


# --- two arms, v2: success must be earned ------------------------------------------------------
#: Floors of the card's table that look at nothing (a few of `experiments/bar_floors.py`'s): one
#: constant action for both arms and for each alone, and the issue's open-loop schedules.
ARM_FLOORS = {
    "both at 0.2": constant_actions((0.2, 0.0, 0.0), (True, True)),
    "arm_0 alone at 0.2": constant_actions((0.2, 0.0, 0.0), (True, False)),
    "arm_1 alone at 1.0": constant_actions((1.0, 0.0, 0.0), (False, True)),
    "both at 0.2 for 40 steps": open_loop_push((0.2, 0.0, 0.0), (40, 40)),
    "both at 0.5 for 15 steps": open_loop_push((0.5, 0.0, 0.0), (15, 15)),
}


@pytest.mark.parametrize("name", sorted(ARM_FLOORS))
def test_arm_floors_fail_on_the_evaluation_seeds(name):
    """Each succeeds in at most 1 of the 20 evaluation episodes, once or at the end (termination
    off): a push that is the same for both ends cannot turn the bar as every v2 goal asks."""
    env = two_manipulator_bar_push_v2.parallel_env(terminate_on_success=False)
    runs = [run_episode(env, seed=s, actions=ARM_FLOORS[name]) for s in eval_seeds(20)]
    assert sum(r["success_once"] for r in runs) <= 1, name
    assert sum(r["is_success"] for r in runs) <= 1, name
    env.close()


@pytest.mark.parametrize("make", [two_manipulator_bar_push_v2.parallel_env, two_ant_bar_push_v2.parallel_env])
def test_the_rest_rule_is_in_compute_reward(make):
    """On the goal pose and moving: reward 0; on it at rest: 1; the env's reward is compute_reward's."""
    env = make(terminate_on_success=False)
    env.reset(seed=0)
    agent = env.possible_agents[0]
    zero = {a: np.zeros(env.action_space(a).shape) for a in env.agents}
    for speed, expected in ((0.3, 0.0), (0.0, 1.0)):
        env._set_bar_pose(env.goal_pose)
        env.data.qvel[env._bar_qvel.start] = speed  # m/s along x: the bar slides on through the goal
        _, rewards, _, _, infos = env.step(zero)
        info = infos[agent]
        assert info["bar_distance"] < env.position_tolerance  # the pose holds either way
        assert rewards[agent] == expected == float(info["is_success"])
        assert env.compute_reward(env.achieved_goal(), env.desired_goal(), info) == expected
    moving = env.achieved_goal()
    moving[4] = 2.0 * env.rest.max_speed
    turning = env.achieved_goal()
    turning[6] = -2.0 * env.rest.max_yaw_rate
    batch = np.stack((env.achieved_goal(), moving, turning))
    assert env.compute_reward(batch, env.desired_goal(), None).tolist() == [1.0, 0.0, 0.0]
    np.testing.assert_array_equal(env.desired_goal()[4:], 0.0)
    env.close()


# --- two ants, v2: a gate on a turning sled ---------------------------------------------------
@pytest.fixture(scope="module")
def gate_env():
    env = two_ant_bar_push_v2.parallel_env(terminate_on_success=False)
    yield env
    env.close()


def test_the_gate_turns_about_its_centre_and_a_push_at_one_post_mostly_turns_it(gate_env):
    """External pushes (ANT_MAX_PUSH toward each end's goal) at one post turn the gate far more
    than they move its centre; at both posts they move it."""
    model = gate_env.model
    joints = [model.joint(j).name for j in range(model.njnt) if model.jnt_bodyid[j] == gate_env._bar_body]
    assert joints == ["bar_x", "bar_y", "bar_yaw"]
    assert model.body_inertia[gate_env._bar_body][2] == pytest.approx(gate_env.bar.yaw_inertia)
    moved = {}
    for ends in ((0,), (0, 1)):
        gate_env.reset(seed=0)
        start = gate_env.bar_pose()
        for _ in range(40):
            push_bar_ends(gate_env, ends=ends, max_force=ANT_MAX_PUSH, speed=1.0, stop_distance=0.0)
            gate_env.step({a: np.zeros(8) for a in gate_env.agents})
        gate_env.data.xfrc_applied[:] = 0.0
        pose = gate_env.bar_pose()
        moved[ends] = (float(np.hypot(*(pose[:2] - start[:2]))), abs(float(pose[2] - start[2])))
    (one_shift, one_turn), (two_shift, _) = moved[(0,)], moved[(0, 1)]
    assert one_turn > 0.3 and one_shift < 0.1 * gate_env.bar.length / 2 * one_turn, moved
    assert two_shift > 0.3 and two_shift > 3 * one_shift, moved


def test_an_ant_walks_under_the_gates_beam(gate_env):
    """The beam's underside is above a walking ant's torso: no ant can push the gate between
    its posts."""
    from coopskill_envs.scripted import ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, gait_action

    beam = gate_env.model.geom("bar_2").id
    torso_radius = float(gate_env.model.geom_size[gate_env.model.geom("ant_0/torso_geom").id][0])
    gate_env.reset(seed=0, options={"bar": (0.0, 0.0, 0.0), "goal": (0.0, 2.0, 0.3)})
    # ant_0 starts behind the -x post; turned a quarter, the gait walks it along the bar's axis.
    highest = 0.0
    for _ in range(200):
        action = gait_action((ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, False), gate_env._cycle * gate_env.dt)
        gate_env.step({"ant_0": action, "ant_1": np.zeros(8)})
        data = gate_env.data
        assert not any(beam in (c.geom1, c.geom2) for c in data.contact[:data.ncon])
        highest = max(highest, float(data.xpos[gate_env.model.body("ant_0/torso").id][2]))
    assert highest + torso_radius < gate_env.bar.span_clearance


def test_the_posts_stand_farther_apart_than_an_ants_legs_reach(gate_env):
    """The posts' inner faces are farther apart than an ant's span from foot to foot, so that a lone
    ant between them cannot strike both at once: with 0.5 m posts (inner faces 2.0 m apart) a lone
    ant under the beam struck both and walked the gate to 2 of 20 goals (docs/history.md)."""
    from coopskill_envs.robots.ant import ANT_LEG_REACH

    model = gate_env.model
    posts = [model.geom(name).id for name in ("bar", "bar_1")]
    assert all(model.geom_bodyid[g] == gate_env._bar_body for g in posts)
    inner = sorted(float(model.geom_pos[g][0]) + (1 if model.geom_pos[g][0] < 0 else -1)
                   * float(model.geom_size[g][0]) for g in posts)
    assert inner[1] - inner[0] == pytest.approx(gate_env.bar.length - 2 * gate_env.bar.post_length)
    assert inner[1] - inner[0] > 2 * ANT_LEG_REACH + 0.2


def test_the_stored_gate_gait_pushes_the_gate_as_far_as_searched(monkeypatch):
    """Both ants playing `ANT_GATE_GAIT` at the hierarchy's scale 0.6, open loop from 1.35 m behind
    the posts, move the gate 6.10 m in 10 s on the search's two episodes (`python
    experiments/bar_push_calibration.py ant-gate`; the other search seed found 5.07 m). The bound
    leaves room for another CPU's contacts, not for another gate or gait."""
    from coopskill_envs.scripted import ANT_GATE_GAIT, ANT_GATE_GAIT_TURNS
    from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushEnv

    calibration = command_module("experiments/bar_push_calibration.py", monkeypatch)
    env = TwoAntBarPushEnv(terminate_on_success=False, ant_start_offsets=calibration.GATE_SEARCH_OFFSETS)
    moved = calibration._sled_push(env, ANT_GATE_GAIT, ANT_GATE_GAIT_TURNS, (0, 1), steps=200, scale=0.6)
    env.close()
    assert moved > 4.5, moved


#: The ants' floors (a few of `experiments/bar_floors.py`'s): constant actions for both ants and
#: one alone, and the push gait played open loop by both ants, for a fixed time then still, or
#: throughout.
def _ant_floors():
    from coopskill_envs.scripted import ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, open_loop_gait

    gait = (ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, False)
    return {
        "both, every joint at 0.5": constant_actions(np.full(8, 0.5), (True, True)),
        "both play the gait for 120 steps": open_loop_gait(gait, 120),
        "both play the gait throughout at 0.6": open_loop_gait(gait, None, scale=0.6),
    }


@pytest.mark.parametrize("name", sorted(_ant_floors()))
def test_ant_floors_fail_on_the_evaluation_seeds(name, gate_env):
    """Each succeeds in at most 1 of the 20 evaluation episodes, once or at the end (termination
    off): the issue's floor is 0.05. The two schedules are those that landed 0.15 and 0.10 of the
    narrower goals of the candidate before v2 (docs/history.md)."""
    runs = [run_episode(gate_env, seed=s, actions=_ant_floors()[name]) for s in eval_seeds(20)]
    assert sum(r["success_once"] for r in runs) <= 1, name
    assert sum(r["is_success"] for r in runs) <= 1, name


# --- goal view: headings modulo pi --------------------------------------------------------------
@pytest.mark.parametrize("make", BAR_TASKS)
def test_heading_is_defined_modulo_pi(make):
    env = make()
    env.reset(seed=0)
    x, y, h = env.bar_pose()
    # A goal on the start itself is refused (the episode would start solved), so the goal turned
    # by pi lies ahead of the bar; the heading is what is under test.
    ahead = h + env.push_direction
    distance = env.goal_distance[0] if env.goals is None else env.goals.end_advance[1]
    goal = (x + distance * math.cos(ahead), y + distance * math.sin(ahead), h + math.pi)
    _, infos = env.reset(seed=0, options={"goal": goal})
    assert infos[env.possible_agents[0]]["heading_error"] == pytest.approx(0.0, abs=1e-6)
    assert np.allclose(env.desired_goal()[2:], env.achieved_goal()[2:], atol=1e-6)
    achieved = np.concatenate((env.desired_goal()[:2], env.achieved_goal()[2:]))
    assert env.compute_reward(achieved, env.desired_goal(), None) == 1.0
    env.close()


def test_heading_features_and_error():
    headings = np.array([0.0, 0.3, -1.2, 1.5])
    assert np.allclose(heading_features(headings), heading_features(headings + math.pi))
    views = np.column_stack((np.zeros((4, 2)), heading_features(headings)))
    turned = np.column_stack((np.zeros((4, 2)), heading_features(headings + 0.2 + math.pi)))
    assert np.allclose(heading_error(views, turned), 0.2)
    # The error is at most pi/2: a bar a quarter turn off is the farthest it can be.
    quarter = np.column_stack((np.zeros((4, 2)), heading_features(headings + 0.5 * math.pi + 0.1)))
    assert np.allclose(heading_error(views, quarter), 0.5 * math.pi - 0.1)


def test_compute_reward_is_vectorised_and_uses_both_tolerances(ant_env):
    ant_env.reset(seed=1)
    desired = ant_env.desired_goal()
    x, y, h = ant_env.goal_pose
    tol_p, tol_h = ant_env.position_tolerance, ant_env.heading_tolerance
    cases = [
        ((x, y, h), 1.0),
        ((x + 0.9 * tol_p, y, h + 0.9 * tol_h), 1.0),
        ((x + 1.1 * tol_p, y, h), 0.0),
        ((x, y, h + 1.1 * tol_h), 0.0),
        ((x, y - 0.5 * tol_p, h - 0.9 * tol_h + math.pi), 1.0),
    ]
    achieved = np.array([[px, py, *heading_features(ph)] for (px, py, ph), _ in cases])
    rewards = ant_env.compute_reward(achieved, np.broadcast_to(desired, achieved.shape), None)
    assert rewards.shape == (len(cases),)
    assert rewards.tolist() == [expected for _, expected in cases]
    batch = ant_env.compute_reward(achieved.reshape(1, -1, 4), desired, None)
    assert batch.shape == (1, len(cases))


# --- observations, options and arguments ------------------------------------------------------
@pytest.mark.parametrize("make", BAR_TASKS)
def test_task_observation_layout(make):
    env = make()
    observations, _ = env.reset(seed=4)
    env.step({a: env.action_space(a).sample() for a in env.agents})
    observations, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
    ends, (x, y, h) = env.bar_ends(), env.bar_pose()
    goal_x, goal_y, _ = env.goal_pose
    for i, robot in enumerate(env.robots):
        own = robot.position(env.data)
        mate = env.robots[1 - i].position(env.data)
        obs = observations[robot.name]
        p = robot.proprioception_size
        assert np.allclose(obs[:p], robot.proprioception(env.data))
        task = obs[p:]
        assert np.allclose(task[0:2], [x - own[0], y - own[1]])
        assert np.allclose(task[2:4], heading_features(h))
        assert np.allclose(task[4:8], (ends - own).ravel())
        assert np.allclose(task[8:10], [goal_x - own[0], goal_y - own[1]])
        assert np.allclose(task[10:12], env.desired_goal()[2:4])
        assert np.allclose(task[12:14], env.data.qvel[env._bar_qvel][:2])
        assert np.allclose(task[15:17], mate - own)
    env.close()


def test_fixed_layout_options(ant_env):
    ant_env.reset(seed=0, options={"bar": (0.5, -0.2, 0.1), "goal": (0.5, 1.5, -0.2)})
    assert np.allclose(ant_env.bar_pose(), (0.5, -0.2, 0.1))
    assert np.allclose(ant_env.goal_pose, (0.5, 1.5, -0.2))
    with pytest.raises(ValueError, match="options\\['goal'\\]"):
        ant_env.reset(seed=0, options={"goal": (1.0, 2.0)})


@pytest.mark.parametrize(("argument", "value"), [
    ("bar_length", 0.0), ("bar_mass", -1.0), ("bar_friction", float("nan")),
    ("goal_distance", (2.0, 1.0)), ("goal_heading_range", -0.1), ("position_tolerance", 0.0),
    ("heading_tolerance", 2.0), ("bar_start_noise", (-0.1, 0.0)),
])
def test_bad_v1_task_arguments_raise(argument, value):
    with pytest.raises(ValueError, match=argument):
        TwoAntBarPushV1Env(**{argument: value})


@pytest.mark.parametrize(("argument", "value"), [
    ("bar_length", 0.0), ("bar_mass", -1.0), ("bar_friction", float("nan")),
    ("goal_heading_change", (0.3, 0.1)), ("goal_heading_change", (0.1, 2.0)),
    ("goal_end_advance", (-0.1, 0.3)), ("goal_end_advance", (0.08, 0.2)),
    ("position_tolerance", 0.0), ("heading_tolerance", 2.0), ("bar_start_noise", (-0.1, 0.0)),
    ("rest_speed", 0.0), ("rest_yaw_rate", float("inf")),
])
def test_bad_arm_task_arguments_raise(argument, value):
    """v2's arguments, each refused with its name (goal_end_advance (0.08, 0.2): too narrow for
    the largest heading change, 0.3 rad on the 0.8 m bar)."""
    with pytest.raises(ValueError, match=argument):
        two_manipulator_bar_push_v2.parallel_env(**{argument: value})


@pytest.mark.parametrize(("argument", "value"), [
    ("bar_length", 0.0), ("bar_mass", -1.0), ("bar_friction", float("nan")), ("turn_friction", -0.1),
    ("goal_heading_change", (0.6, 0.3)), ("goal_heading_change", (0.1, 2.0)),
    ("goal_end_advance", (-0.1, 3.0)), ("goal_end_advance", (0.8, 2.0)),
    ("position_tolerance", 0.0), ("heading_tolerance", 2.0), ("bar_start_noise", (-0.1, 0.0)),
    ("rest_speed", 0.0), ("rest_yaw_rate", float("inf")),
])
def test_bad_ant_task_arguments_raise(argument, value):
    """v2's arguments, each refused with its name (goal_end_advance (0.8, 2.0): too narrow for the
    largest heading change, 0.6 rad on the 3 m gate)."""
    with pytest.raises(ValueError, match=argument):
        two_ant_bar_push_v2.parallel_env(**{argument: value})


def test_bad_layout_arguments_raise():
    with pytest.raises(ValueError, match="ant_start_offsets"):
        two_ant_bar_push_v2.parallel_env(ant_start_offsets=((0.0, 1.4), (0.5, 1.4)))
    with pytest.raises(ValueError, match="arm_spacing"):
        two_manipulator_bar_push_v2.parallel_env(arm_spacing=0.3)
    with pytest.raises(ValueError, match="arm_workspace"):
        two_manipulator_bar_push_v2.parallel_env(arm_workspace=((0.45, -0.2, 0.5), (0.85, 0.2, 0.48)))
    with pytest.raises(ValueError, match="arm_home"):
        two_manipulator_bar_push_v2.parallel_env(arm_home=(0.3, 0.0, 0.47))
    with pytest.raises(ValueError, match="bar_start_x"):
        two_manipulator_bar_push_v2.parallel_env(bar_start_x=float("nan"))


# --- contact impulse --------------------------------------------------------------------------
def test_contact_impulse_counts_every_physics_step(ant_env):
    """The history-buffer sum equals a per-substep sum of the contact sensor."""
    ram_bar(ant_env, seed=0, speed=3.0, duration=0.2)  # the ant is at the bar, pushing
    model, data = ant_env.model, ant_env.data
    shadow = mujoco.MjData(model)
    mujoco.mj_copyData(shadow, model, data)
    sensors = [model.sensor(f"bar_contact_{i}") for i in range(2)]
    expected = np.zeros(2)
    before = ant_env._impulse.copy()
    for k in range(40):
        ant_env.step({"ant_0": ant_gait(ANT_PUSH_GAIT, 0.2 + k * ant_env.dt), "ant_1": np.zeros(8)})
        shadow.ctrl[:] = data.ctrl
        for _ in range(ant_env.frame_skip):
            mujoco.mj_step(model, shadow)
            for i, sensor in enumerate(sensors):
                force = shadow.sensordata[sensor.adr[0]:sensor.adr[0] + 3]
                expected[i] += np.linalg.norm(force) * model.opt.timestep
    assert expected[0] > 0.0 and expected[1] == 0.0
    assert np.allclose(ant_env._impulse - before, expected, rtol=1e-9, atol=1e-12)


def test_impulse_share_shows_who_pushed(ant_env):
    ram_bar(ant_env, seed=1, speed=2.0)
    infos = ant_env.infos()
    assert infos["ant_0"]["contact_impulse"] > 0.0
    assert infos["ant_0"]["contact_impulse_share"] == 1.0
    assert infos["ant_1"]["contact_impulse_share"] == 0.0
    # Every info carries the team's shares: the evaluation's cooperation figure is their minimum.
    for info in infos.values():
        np.testing.assert_array_equal(info["contact_impulse_shares"], [1.0, 0.0])
    from baselines.run.evaluation import _cooperation_share

    assert _cooperation_share(infos["ant_0"]) == 0.0
    assert _cooperation_share({"task_info": infos["ant_1"]}) == 0.0


# --- the Fetch robot on its own ---------------------------------------------------------------
def _single_fetch(base_pos, base_yaw):
    centre, _ = fetch_table_layout(base_pos, base_yaw)
    scene = table_arena(table_center=centre, table_half_size=(0.3, 0.5, FETCH_TABLE_TOP / 2),
                        view_distance=2.0)
    robot = Fetch("arm_0", index=0, base_pos=base_pos, base_yaw=base_yaw)
    robot.attach(scene)
    model = scene.compile()
    data = mujoco.MjData(model)
    robot.bind(model)
    robot.reset(model, data, np.random.default_rng(0))
    mujoco.mj_forward(model, data)
    return robot, model, data


def test_fetch_alone_moves_in_its_base_frame_wherever_it_stands():
    runs = []
    for base_pos, base_yaw in [((0.0, 0.0), 0.0), ((1.0, -2.0), 0.5 * math.pi)]:
        robot, model, data = _single_fetch(base_pos, base_yaw)
        start = robot.proprioception(data)
        assert np.allclose(start[:3], np.asarray(FETCH_HOME) - (0.0, 0.0, 0.02), atol=2e-3)
        trace = []
        for action in [(1.0, 0.0, 0.0)] * 3 + [(0.0, 1.0, -1.0)] * 3:
            robot.apply_action(data, np.asarray(action))
            mujoco.mj_step(model, data, nstep=FETCH_FRAME_SKIP)
            trace.append(robot.proprioception(data))
        runs.append(np.array(trace))
        moved = trace[2][:3] - start[:3]
        assert moved[0] > 1.5 * FETCH_ACTION_SCALE and abs(moved[1]) < 0.01
    assert np.allclose(runs[0], runs[1], atol=1e-6)


def test_fetch_workspace_clips_the_target():
    robot, model, data = _single_fetch((0.0, 0.0), 0.0)
    for _ in range(40):
        robot.apply_action(data, np.array([0.0, 1.0, -1.0]))
        mujoco.mj_step(model, data, nstep=FETCH_FRAME_SKIP)
    target = data.mocap_pos[0]
    assert target[1] == pytest.approx(robot.workspace_high[1])
    assert target[2] == pytest.approx(robot.workspace_low[2])
