"""Demonstrations and the start curriculum (`baselines.envs.start_curriculum`,
experiments/record_demos.py, ``--demos`` of the SAC + HER trainers)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers import LinearPrimitive, killed_after_first_checkpoint

from baselines import flat_her, hier_her
from baselines.envs.goal_env import JointActionGoalEnv
from baselines.envs.start_curriculum import (
    DEMO_SEED_BASE,
    Demo,
    DemoFileError,
    DemoSet,
    StartCurriculum,
    load_demos,
    save_demos,
)
from baselines.run import checkpoints
from baselines.run.evaluation import eval_seeds, validation_seeds

REPO = Path(__file__).resolve().parents[1]
ARM = "two_manipulator_bar_push_v2"


@pytest.fixture(scope="module")
def arm_demos(tmp_path_factory) -> Path:
    """Two of the arm planner's successful episodes (about 2 s each), recorded by the command."""
    sys.path.insert(0, str(REPO / "experiments"))
    try:
        import record_demos
    finally:
        sys.path.remove(str(REPO / "experiments"))
    path = tmp_path_factory.mktemp("demos") / "arm.zip"
    record_demos.main(["--task", ARM, "--episodes", "2", "--demos", str(path)])
    return path


def test_recorded_demonstrations_are_on_training_side_seeds_and_replay_to_their_success(arm_demos):
    demos = load_demos(arm_demos, task=ARM)
    assert [d.seed for d in demos.demos] == [DEMO_SEED_BASE, DEMO_SEED_BASE + 1]  # the planner's 0.95
    assert not {d.seed for d in demos.demos} & (set(eval_seeds(10**6)) | set(validation_seeds(10**6)))
    assert "record_demos.py" in demos.source["command"] and demos.source["machine"]
    import coopskill_envs

    task = coopskill_envs.task_class(ARM)(terminate_on_success=False)
    for demo in demos.demos:
        task.reset(seed=demo.seed)
        outcomes = [task.step_rows(rows)[0] for rows in demo.actions]
        assert outcomes[-1] and not any(outcomes[:-1])  # its first success is its last step


def test_demonstration_files_are_checked(tmp_path, arm_demos):
    with pytest.raises(DemoFileError, match="no demonstrations file"):
        load_demos(tmp_path / "missing.zip")
    corrupt = tmp_path / "corrupt.zip"
    corrupt.write_bytes(b"not a zip")
    with pytest.raises(DemoFileError, match="not a readable demonstrations file"):
        load_demos(corrupt)
    with pytest.raises(DemoFileError, match="this run's task is 'two_ant_bar_push_v2'"):
        load_demos(arm_demos, task="two_ant_bar_push_v2")
    with pytest.raises(DemoFileError, match="holds 2 demonstrations, --demo-count asks for 3"):
        load_demos(arm_demos, count=3)
    assert len(load_demos(arm_demos, count=1).demos) == 1
    wrong_shape = tmp_path / "shape.zip"
    save_demos(wrong_shape, DemoSet(ARM, {}, (Demo(DEMO_SEED_BASE, np.zeros((5, 3, 4))),), {}))
    with pytest.raises(DemoFileError, match=r"shape \(5, 3, 4\), expected \(steps, 2, 3\)"):
        flat_her.make_env(flat_her.FlatHerConfig(task=ARM, demos=wrong_shape), training=True)
    with pytest.raises(ValueError, match="not both"):
        flat_her.FlatHerConfig(task=ARM, demos=arm_demos, goal_curriculum=True)
    with pytest.raises(ValueError, match="start curriculum share"):
        flat_her.FlatHerConfig(task=ARM, demos=arm_demos, demo_share=0.0)


def test_the_depth_rises_after_a_good_window_and_is_saved():
    demos = [Demo(DEMO_SEED_BASE, np.zeros((40, 2, 4)))]
    curriculum = StartCurriculum(demos, start=0.25, step=0.25, window=4, promote_at=0.5)
    assert curriculum.start_step(demos[0]) == 30  # the last quarter left to the learner
    for success in (True, False, False, False):  # 1 of 4: no raise
        curriculum.episode_ended(success)
    assert curriculum.depth == 0.25
    for success in (True, True, False):
        curriculum.episode_ended(success)
    saved = curriculum.state()
    curriculum.episode_ended(False)
    assert curriculum.depth == 0.5 and curriculum.start_step(demos[0]) == 20
    again = StartCurriculum(demos, start=0.25, step=0.25, window=4, promote_at=0.5)
    again.restore(saved)
    again.episode_ended(False)
    assert again.state() == curriculum.state()
    for _ in range(8):
        curriculum.episode_ended(True)
    assert curriculum.done and curriculum.draw(np.random.default_rng(0)) is None


def test_a_training_episode_starts_on_the_demonstrations_way_and_the_task_stream_goes_on(arm_demos):
    demo = load_demos(arm_demos).demos[0]
    curriculum = StartCurriculum([demo], share=1.0, start=0.25)
    env = JointActionGoalEnv(ARM, start_curriculum=curriculum)
    plain = JointActionGoalEnv(ARM)
    observation, info = env.reset(seed=7)
    steps = curriculum.start_step(demo)
    assert 0 < steps < demo.success_step and env.task._cycle == steps
    # The state is the demonstration's after those steps: the same bar, the same goal.
    replay = JointActionGoalEnv(ARM)
    replay.task.reset(seed=demo.seed)
    for rows in demo.actions[:steps]:
        replay.task.step_rows(rows)
    np.testing.assert_array_equal(observation["achieved_goal"], replay.task.achieved_goal())
    np.testing.assert_array_equal(observation["desired_goal"], replay.task.desired_goal())
    # Stepping on with the demonstration's own actions reaches its success.
    for rows in demo.actions[steps:]:
        observation, reward, *_, info = env.step(np.concatenate(rows).astype(np.float32))
    assert info["demo_start"] == steps and reward == 1.0
    # The task's own resets draw as if no demonstration had been replayed.
    plain.reset(seed=7)
    np.testing.assert_array_equal(env.task.np_random.bit_generator.state["state"]["state"],
                                  plain.task.np_random.bit_generator.state["state"]["state"])
    env.start_curriculum.depth = 1.0  # done: the task's own resets only
    a, _ = env.reset()
    b, _ = plain.reset()
    np.testing.assert_array_equal(a["desired_goal"], b["desired_goal"])


def _settings(demos: Path) -> dict:
    return dict(task=ARM, env_steps=1000, learning_starts=200, eval_freq=500, eval_episodes=1,
                validation_episodes=1, batch_size=32, max_cycles=50, hidden_size=32, progress=False,
                buffer_size=5_000, env_process=False, eval_process=False, skill_interval=5, demos=demos,
                demo_share=1.0, demo_start=0.5, demo_window=2, demo_promote_at=0.5)


def _arm_primitive() -> LinearPrimitive:
    return LinearPrimitive(robot="arm", obs_size=6, action_size=3)


def test_hier_her_learns_from_demonstration_starts_and_resumes_bit_for_bit(tmp_path, arm_demos):
    whole = hier_her.HierHerConfig(out=tmp_path / "whole", checkpoint_every=0, **_settings(arm_demos))
    summary = hier_her.train(whole, primitives=_arm_primitive())
    assert summary["demos"] == {"file": str(arm_demos), "count": 2}
    assert summary["start_depth"] is not None
    cut = hier_her.HierHerConfig(out=tmp_path / "cut", checkpoint_every=370, **_settings(arm_demos))
    with killed_after_first_checkpoint():
        hier_her.train(cut, primitives=_arm_primitive())
    # 74 choices of 5 steps: inside the 8th episode (10 choices each at most, fewer from a demo's way)
    state = checkpoints.read_checkpoint(cut.run_dir).state
    assert state["episode"].start_curriculum_state is not None
    hier_her.train(checkpoints.resumed_config(hier_her.HierHerConfig(resume=cut.run_dir, progress=False)),
                   primitives=_arm_primitive())
    import io
    import zipfile

    def tensors(run):
        with zipfile.ZipFile(run / "model.zip") as archive:
            return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)

    a, b = tensors(whole.run_dir), tensors(cut.run_dir)
    assert all(torch.equal(a[k], b[k]) for k in a)
    summaries = [json.loads((run / "summary.json").read_text()) for run in (whole.run_dir, cut.run_dir)]
    for key in ("final_eval", "best_eval", "start_depth", "exploration_share", "training_episodes"):
        assert summaries[0][key] == summaries[1][key], key
