"""`baselines.envs.goal_curriculum`: training goals pulled towards the bar's start, raised as they succeed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import coopskill_envs
from baselines import flat_her, hier_her
from baselines.envs.goal_curriculum import MARGIN, GoalCurriculum, pulled_goal
from baselines.envs.goal_env import JointActionGoalEnv
from baselines.run import checkpoints, episodes
from baselines.sac.sac_her import SacHerConfig
from coopskill_envs.tasks.bar import heading_offset

BAR_TASKS = [name for name in coopskill_envs.list_envs() if "bar_push" in name]


@pytest.mark.parametrize("field, value", [
    ("start", -0.1), ("start", 1.5), ("step", -0.1), ("step", 0.0), ("promote_at", 0.0),
    ("promote_at", float("nan")), ("window", 0), ("heading_lead", -0.5), ("heading_lead", 1.5),
])
def test_bad_curriculum_values_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=field):
        GoalCurriculum(**{field: value})


def test_the_config_checks_its_curriculum_fields_and_builds_none_without_the_flag():
    bar = "two_manipulator_bar_push_v2"
    with pytest.raises(ValueError, match="start"):
        SacHerConfig(task=bar, goal_curriculum=True, curriculum_start=2.0)
    assert SacHerConfig(task=bar).curriculum() is None
    curriculum = SacHerConfig(task=bar, goal_curriculum=True, curriculum_start=0.3, curriculum_window=4,
                              curriculum_heading_lead=0.5).curriculum()
    assert curriculum.fraction == 0.3 and curriculum.window == 4 and curriculum.heading_lead == 0.5


def test_the_fraction_rises_after_a_window_with_enough_successes_and_stops_at_one():
    curriculum = GoalCurriculum(start=0.5, step=0.3, promote_at=0.5, window=4)
    for outcome in (True, False, False, False):  # 1 of 4: no raise, the window starts again
        curriculum.episode_ended(outcome)
    assert curriculum.fraction == 0.5 and curriculum.outcomes == []
    for outcome in (True, False, True, False):
        curriculum.episode_ended(outcome)
    assert curriculum.fraction == pytest.approx(0.8)
    for _ in range(4):
        curriculum.episode_ended(True)
    assert curriculum.fraction == 1.0 and curriculum.done
    curriculum.episode_ended(False)
    assert curriculum.outcomes == []  # done: nothing more is counted


def test_the_pulled_goal_is_the_fraction_of_the_offset_and_the_whole_goal_at_one():
    start, goal = np.array([1.0, 2.0, 0.1]), np.array([1.0, 4.0, 0.5])
    pulled = pulled_goal(start, goal, fraction=0.25, position_tolerance=0.1, heading_tolerance=0.05)
    np.testing.assert_allclose(pulled, [1.0, 2.5, 0.2])
    np.testing.assert_allclose(
        pulled_goal(start, goal, fraction=1.0, position_tolerance=0.1, heading_tolerance=0.05), goal)


def test_the_pulled_goal_goes_out_until_the_start_no_longer_reaches_it():
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([0.0, 2.0, 0.1])
    # 0.1 of the way is 0.2 m and 0.01 rad, within the tolerances: the centre's margin is cheaper
    # (0.45 m, 0.225 of the way) than the heading's (0.15 rad, beyond the whole turn).
    pulled = pulled_goal(start, goal, fraction=0.1, position_tolerance=0.3, heading_tolerance=0.1)
    assert math.hypot(*pulled[:2]) == pytest.approx(MARGIN * 0.3)
    assert pulled[2] == pytest.approx(0.01)
    # With a wide centre tolerance the heading's margin is the cheaper raise.
    pulled = pulled_goal(start, goal, fraction=0.1, position_tolerance=1.0, heading_tolerance=0.02)
    np.testing.assert_allclose(pulled, [0.0, 0.2, MARGIN * 0.02])


def test_a_heading_lead_turns_the_goal_ahead_of_its_travel():
    start, goal = np.array([1.0, 0.0, 0.2]), np.array([1.0, 3.0, 0.7])
    in_place = GoalCurriculum(start=0.0, heading_lead=1.0)
    np.testing.assert_allclose(in_place.goal(start, goal, position_tolerance=0.3, heading_tolerance=0.1),
                               [1.0, 0.0, 0.7])
    ahead = GoalCurriculum(start=0.4, heading_lead=0.2)
    np.testing.assert_allclose(ahead.goal(start, goal, position_tolerance=0.3, heading_tolerance=0.1),
                               [1.0, 1.2, 0.2 + 0.6 * 0.5])
    for _ in range(10):
        ahead.episode_ended(True)
    np.testing.assert_allclose(ahead.goal(start, goal, position_tolerance=0.3, heading_tolerance=0.1),
                               [1.0, 1.8, 0.2 + 0.8 * 0.5])


def test_headings_are_pulled_modulo_pi():
    assert heading_offset(0.1, 0.1 + math.pi - 0.2) == pytest.approx(-0.2)
    start, goal = np.array([0.0, 0.0, math.pi - 0.05]), np.array([0.0, 1.0, 0.15])
    pulled = pulled_goal(start, goal, fraction=0.5, position_tolerance=0.1, heading_tolerance=0.05)
    assert pulled[2] == pytest.approx(math.pi - 0.05 + 0.1)


@pytest.mark.parametrize("task", BAR_TASKS)
def test_a_curriculum_env_starts_every_episode_from_the_drawn_start_on_the_pulled_goal(task):
    curriculum = GoalCurriculum(start=0.3)
    env = JointActionGoalEnv(task, goal_curriculum=curriculum)
    plain = JointActionGoalEnv(task)
    for seed in range(25):
        observation, info = env.reset(seed=seed)
        plain.reset(seed=seed)
        bar = plain.task
        expected = pulled_goal(bar.bar_pose(), bar.goal_pose, fraction=0.3,
                               position_tolerance=bar.position_tolerance,
                               heading_tolerance=bar.heading_tolerance)
        np.testing.assert_allclose(env.task.goal_pose, expected, atol=1e-12)
        np.testing.assert_allclose(env.task.bar_pose(), bar.bar_pose(), atol=1e-12)
        assert not info["is_success"]
        np.testing.assert_allclose(observation["desired_goal"][:2], expected[:2], atol=1e-12)
    # A reset given its own goal keeps it.
    goal = plain.task.goal_pose
    env.reset(seed=3, options={"goal": goal})
    np.testing.assert_array_equal(env.task.goal_pose, goal)
    env.close()
    plain.close()


def test_a_curriculum_is_refused_on_a_task_without_a_bar_goal():
    with pytest.raises(ValueError, match="bar pose goal.*two_ant_reach_v0"):
        JointActionGoalEnv("two_ant_reach_v0", goal_curriculum=GoalCurriculum())
    with pytest.raises(ValueError, match="bar pose goal.*two_ant_reach_v0"):
        hier_her.HierHerConfig(task="two_ant_reach_v0", goal_curriculum=True)


class _CountingCurriculum(GoalCurriculum):
    def __post_init__(self) -> None:
        super().__post_init__()
        self.ended: list[bool] = []

    def episode_ended(self, success: bool) -> None:
        self.ended.append(success)
        super().episode_ended(success)


def test_each_training_episode_reports_once_whether_some_step_succeeded():
    curriculum = _CountingCurriculum(start=0.2, window=100)
    env = JointActionGoalEnv("two_manipulator_bar_push_v2", task_kwargs={"max_cycles": 7},
                             steps_per_action=3, goal_curriculum=curriculum)
    rng = np.random.default_rng(0)
    for episode in range(3):
        env.reset(seed=episode)
        succeeded, done = False, False
        while not done:
            action = rng.uniform(env.action_space.low, env.action_space.high)
            _, reward, terminated, truncated, info = env.step(action)
            assert info["goal_fraction"] == 0.2
            succeeded |= reward > 0
            done = terminated or truncated
        assert curriculum.ended[-1] == succeeded
    assert len(curriculum.ended) == 3
    env.close()


def test_the_recorded_episode_replays_with_the_curriculum_state_of_its_start():
    def make(start):
        task = JointActionGoalEnv("two_ant_bar_push_v2", task_kwargs={"max_cycles": 30},
                                  goal_curriculum=GoalCurriculum(start=start))
        return episodes.EpisodeRecorder(task)

    env = make(0.2)
    env.unwrapped.goal_curriculum.restore({"fraction": 0.6, "outcomes": [True, False]})
    env.reset(seed=11)
    rng = np.random.default_rng(1)
    for _ in range(4):
        last, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
    fresh = make(0.2)
    replayed = fresh.replay(env.record)
    assert fresh.unwrapped.goal_curriculum.state() == {"fraction": 0.6, "outcomes": [True, False]}
    for key in last:
        np.testing.assert_array_equal(replayed[key], last[key])
    np.testing.assert_array_equal(fresh.unwrapped.task.goal_pose, env.unwrapped.task.goal_pose)


def test_only_the_trainers_training_env_gets_the_curriculum():
    config = hier_her.HierHerConfig(task="two_ant_bar_push_v2", goal_curriculum=True,
                                    curriculum_start=0.4)
    assert hier_her.make_env(config).goal_curriculum is None
    assert hier_her.make_env(config, training=True).goal_curriculum.fraction == 0.4
    flat = flat_her.FlatHerConfig(task="two_ant_bar_push_v2", goal_curriculum=True)
    assert flat_her.make_env(flat).goal_curriculum is None
    assert flat_her.make_env(flat, training=True).goal_curriculum is not None


def test_flat_her_with_a_curriculum_resumes_to_the_same_model_bit_for_bit(tmp_path):
    from helpers import killed_after_first_checkpoint
    from test_resume import _assert_same_run

    settings = dict(task="two_manipulator_bar_push_v2", env_steps=200, learning_starts=50, eval_freq=100,
                    eval_episodes=1, batch_size=32, max_cycles=60, hidden_size=32, checkpoint_every=73,
                    progress=False, buffer_size=1_000, eval_process=False, goal_curriculum=True,
                    curriculum_start=0.5)
    whole = flat_her.FlatHerConfig(out=tmp_path / "whole", **{**settings, "checkpoint_every": 0})
    summary = flat_her.train(whole)
    assert summary["goal_fraction"] == 0.5
    cut = flat_her.FlatHerConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        flat_her.train(cut)
    flat_her.train(checkpoints.resumed_config(flat_her.FlatHerConfig(resume=cut.run_dir, progress=False)))
    _assert_same_run(whole.run_dir, cut.run_dir)
