"""The two-Jaco bar task: its success rule, its need for two arms and its floors, on a stated subset
of the evaluation seeds (the card's figures are on all 20: ``experiments/jaco_bar_planner.py``).

Subset: the first 3 evaluation seeds for the pair, the first one for each lone arm (at twice the
pair's episode length, retrying), the first 2 for the floors.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from baselines.run.evaluation import eval_seeds
from coopskill_envs import two_jaco_bar_moving_v0
from coopskill_envs.scripted import BarCarrier, constant_actions, run_carrier, run_episode, zero_actions
from coopskill_envs.tasks.two_jaco_bar_moving import HANDLE_WIDTH, MIDDLE_WIDTH

SEEDS = eval_seeds(20)


@pytest.fixture(scope="module")
def env():
    task = two_jaco_bar_moving_v0.parallel_env(terminate_on_success=True)
    yield task
    task.close()


def test_the_pair_lifts_carries_and_puts_down_the_bar(env):
    for seed in SEEDS[:3]:
        result = run_carrier(env, BarCarrier(), seed=seed)
        assert result["success_once"] and result["lifted"], (seed, result)
        shares = result["contact_impulse_shares"]
        assert shares.min() > 0.3, (seed, shares)  # both arms carried it


def test_the_pair_at_the_hierarchys_action_scale(env):
    result = run_carrier(env, BarCarrier(action_scale=0.6), seed=SEEDS[0])
    assert result["success_once"], result


@pytest.mark.parametrize(("index", "grasp"), [(0, "own_end"), (0, "centre"), (1, "own_end")])
def test_one_arm_alone_never_lifts_the_bar(index, grasp):
    lone = two_jaco_bar_moving_v0.parallel_env(max_cycles=400)
    active = tuple(i == index for i in range(2))
    result = run_carrier(lone, BarCarrier(active=active, grasp=grasp), seed=SEEDS[0])
    assert not result["lifted"] and not result["success_once"], result
    assert result["contact_impulse_shares"][index] == 1.0  # it did hold the bar, alone
    lone.close()


@pytest.mark.parametrize("policy", ["zero", "down and close"])
def test_floors_that_look_at_nothing_never_lift_it(env, policy):
    actions = (zero_actions if policy == "zero"
               else constant_actions((0.0, 0.0, -1.0, 0.0, 1.0), (True, True)))
    for seed in SEEDS[:2]:
        result = run_episode(env, seed=seed, actions=actions)
        assert not result["lifted"] and not result["success_once"], (seed, result)


def test_success_needs_the_lift_the_goal_pose_the_table_and_rest(env):
    env.reset(seed=SEEDS[0])
    env._set_bar_pose(env.goal_pose)
    mujoco.mj_forward(env.model, env.data)
    env._measure()
    assert not env._evaluate_success()  # on the goal, at rest, but never lifted
    achieved = env.achieved_goal()
    assert achieved[8] == 0.0 and env.compute_reward(achieved, env.desired_goal(), None) == 0.0
    # A goal relabelled from this state asks for no lift: it is reached (HER's view).
    assert env.compute_reward(achieved, achieved, None) == 1.0
    env._lifted = True
    assert env._evaluate_success()
    assert env.compute_reward(env.achieved_goal(), env.desired_goal(), None) == 1.0
    # Held up over the goal it does not lie on the table.
    env.data.qpos[env._bar_qpos.start + 2] += 0.02
    mujoco.mj_forward(env.model, env.data)
    env._measure()
    assert not env._evaluate_success()
    assert env.achieved_goal()[7] == pytest.approx(0.02)


def test_the_lift_flag_is_set_by_both_ends_up_and_cleared_by_reset(env):
    env.reset(seed=SEEDS[1])
    bar_z = env._bar_qpos.start + 2
    env.data.qpos[bar_z] += env.lift_height + 0.03  # it falls about 1.2 cm in the step
    mujoco.mj_forward(env.model, env.data)
    np.testing.assert_allclose(env.bar_end_heights(), env.lift_height + 0.03, atol=1e-9)
    env.step({agent: np.zeros(5) for agent in env.agents})
    assert env.lifted
    env.reset(seed=SEEDS[1])
    assert not env.lifted


def test_the_arms_keep_dm_controls_torque_limits_and_the_middle_is_too_wide_to_hold(env):
    model = env.model
    for robot in env.robots:
        limits = [model.actuator_forcerange[model.actuator(f"{robot.prefix}joint_{j}").id, 1]
                  for j in range(1, 7)]
        assert limits == [30.5] * 3 + [6.8] * 3
    # The open hand's gap between its fingertips along its closing direction (finger 1 on one side,
    # fingers 2 and 3 on the other), from every vertex of the three fingertips.
    env.reset(seed=0)
    closing = env.data.site_xmat[model.site("jaco_0/jaco_hand/gripsite").id].reshape(3, 3)[:, 0]
    spans = []
    for k in (1, 2, 3):
        geom = model.geom(f"jaco_0/jaco_hand/finger_tip_{k}").id
        mesh = model.geom_dataid[geom]
        first = model.mesh_vertadr[mesh]
        vertices = model.mesh_vert[first:first + model.mesh_vertnum[mesh]]
        world = vertices @ env.data.geom_xmat[geom].reshape(3, 3).T + env.data.geom_xpos[geom]
        spans.append(world @ closing)
    one, others = spans[0], np.concatenate(spans[1:])
    gap = max(one.min() - others.max(), others.min() - one.max())
    assert HANDLE_WIDTH < gap < MIDDLE_WIDTH


def test_the_controllers_float_orientation_error_is_the_numpy_definition():
    """`down_orientation_error` (Python floats, what the controller runs) against
    `_orientation_error` of the same target frame (numpy), bit for bit, on random frames."""
    from coopskill_envs.robots.jaco import _DOWN, _orientation_error, _yaw_matrix, down_orientation_error

    rng = np.random.default_rng(0)
    for _ in range(500):
        quat = rng.normal(size=4)
        frame = np.empty(9)
        mujoco.mju_quat2Mat(frame, quat / np.linalg.norm(quat))
        frame = frame.reshape(3, 3)
        yaw = rng.uniform(-4.0, 4.0)
        plain = _orientation_error(frame, _yaw_matrix(yaw) @ _DOWN)
        assert np.array(down_orientation_error(frame, yaw)).tobytes() == plain.tobytes()
