"""The ant's heading frame: skills that mean the same whichever way the ant faces.

The skill env's ``frame="start_heading"`` turns the observation and the skill input by the ant's
heading at the episode's start; ``start_heading_range`` turns the whole start (the sled too), so
that every heading is one episode seen from another side; the hierarchy turns a task's
observations by each ant's heading at each skill choice, the same definition.
"""

from __future__ import annotations

import numpy as np
import pytest

import primitives
from baselines.envs.hierarchy import PrimitiveMismatchError, SkillHierarchyEnv
from coopskill_envs.robots.ant import Ant, AntSkillEnv, turn_about_vertical, yaw_of_quaternion
from coopskill_envs.robots.object_features import OBJECT_OBSERVATION, task_object_features
from primitives import checkpoint
from primitives.checkpoint import POLICY_FORMAT, CheckpointError
from primitives.config import TrainConfig
from primitives.evaluate import evaluate
from primitives.policy import SkillPolicy
from primitives.train import Trainer
from tests.helpers import LinearPrimitive


def test_turning_a_quaternion_adds_to_its_yaw_and_the_frame_removes_it():
    rng = np.random.default_rng(0)
    quaternions = rng.standard_normal((50, 4))  # unnormalised, as after the ant's reset noise
    angles = rng.uniform(-np.pi, np.pi, 50)
    turned = turn_about_vertical(quaternions, angles)
    np.testing.assert_allclose(np.linalg.norm(turned, axis=1), np.linalg.norm(quaternions, axis=1))
    difference = yaw_of_quaternion(turned) - yaw_of_quaternion(quaternions) - angles
    np.testing.assert_allclose(np.angle(np.exp(1j * difference)), 0.0, atol=1e-12)

    observations = rng.standard_normal((50, 33))
    headings = yaw_of_quaternion(observations[:, 1:5])
    seen = Ant.to_heading_frame(observations, headings)
    np.testing.assert_allclose(yaw_of_quaternion(seen[:, 1:5]), 0.0, atol=1e-12)
    for columns in ((13, 14), (27, 28), (30, 31)):  # velocity, object offset, object velocity
        np.testing.assert_allclose(np.linalg.norm(seen[:, columns], axis=1),
                                   np.linalg.norm(observations[:, columns], axis=1))
    frame_free = [0, *range(5, 13), 15, *range(16, 27), 29, 32]
    np.testing.assert_array_equal(seen[:, frame_free], observations[:, frame_free])
    np.testing.assert_array_equal(Ant.to_heading_frame(observations, np.zeros(50)), observations)
    with pytest.raises(ValueError, match=r"ant observations have shape \(2, 30\)"):
        Ant.to_heading_frame(np.zeros((2, 30)), np.zeros(2))


def _skill_env_rollout(heading: float, frame: str, steps: int = 40):
    env = AntSkillEnv(observe_object=True, object_bearing_range=(0.2, 0.2), object_distance=1.4,
                      frame=frame, start_heading_range=(heading, heading))
    observation, info = env.reset(seed=5)
    rng = np.random.default_rng(1)
    observations, skill_inputs, travels = [observation], [info["skill_input"]], [info["object_travel"]]
    for _ in range(steps):
        observation, _, _, _, info = env.step(rng.uniform(-1, 1, 8))
        observations.append(observation)
        skill_inputs.append(info["skill_input"])
        travels.append(info["object_travel"])
    env.close()
    return np.array(observations), np.array(skill_inputs), np.array(travels), env


@pytest.mark.parametrize("heading", [np.pi / 2, -2.3])
def test_every_heading_is_the_same_episode_in_the_start_heading_frame(heading):
    """Same seed and actions, another start heading: in the heading frame the observations and
    skill inputs are the same (rounding apart), while the world-frame infos are turned."""
    ahead, ahead_inputs, ahead_travel, ahead_env = _skill_env_rollout(0.0, "start_heading")
    turned, turned_inputs, turned_travel, turned_env = _skill_env_rollout(heading, "start_heading")
    np.testing.assert_allclose(turned, ahead, atol=1e-6)
    np.testing.assert_allclose(turned_inputs, ahead_inputs, atol=1e-6)
    assert turned_env.frame_heading == pytest.approx(ahead_env.frame_heading + heading, abs=1e-9)
    rotation = np.array([[np.cos(heading), -np.sin(heading)], [np.sin(heading), np.cos(heading)]])
    np.testing.assert_allclose(turned_travel, ahead_travel @ rotation.T, atol=1e-6)
    world, world_inputs, *_ = _skill_env_rollout(heading, "world")
    assert np.abs(world - turned).max() > 0.1  # the world frame sees the turn
    np.testing.assert_allclose(world_inputs, turned_travel, atol=1e-12)


def test_frame_and_start_heading_range_defaults_leave_the_skill_env_as_it_was():
    plain, framed = AntSkillEnv(observe_object=True), AntSkillEnv(observe_object=True, frame="world")
    for env in (plain, framed):
        env.reset(seed=3)
    a, b = plain.reset(seed=3)[0], framed.reset(seed=3)[0]
    np.testing.assert_array_equal(a, b)
    assert plain.frame_heading == 0.0
    with pytest.raises(ValueError, match="frame must be one of"):
        AntSkillEnv(frame="torso")
    with pytest.raises(ValueError, match="start_heading_range must be finite"):
        AntSkillEnv(start_heading_range=(1.0, 0.0))


class _RecordingFramedPrimitive(LinearPrimitive):
    """A linear ant primitive of the heading frame, observing the object, keeping what it sees
    and the ants' headings at that moment."""

    def __init__(self) -> None:
        super().__init__(robot="ant", obs_size=33, action_size=8)
        self.observation, self.frame = OBJECT_OBSERVATION, "start_heading"
        self.seen: list[np.ndarray] = []
        self.headings: list[np.ndarray] = []
        self.task = None

    def __call__(self, observation, z):
        self.seen.append(np.array(observation))
        self.headings.append(np.array([robot.heading(self.task.data) for robot in self.task.robots]))
        return super().__call__(observation, z)


def _wrapped(angle: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * angle))


def test_the_hierarchy_turns_each_ants_observation_by_its_heading_at_the_skill_choice():
    primitive = _RecordingFramedPrimitive()
    env = SkillHierarchyEnv("two_ant_bar_push_v2", primitives=primitive, skill_interval=3)
    env.reset(seed=0)
    task = primitive.task = env.task
    for _ in range(3):  # three skill choices, three low-level steps each
        at_choice = np.array([robot.heading(task.data) for robot in task.robots])
        assert np.all(np.abs(at_choice - np.pi / 2) < 0.6)  # the ants face +y, give or take
        first = len(primitive.seen)
        world = np.stack([np.concatenate((r.proprioception(task.data), task_object_features(task, r)))
                          for r in task.robots])
        env.step(env.action_space.sample())
        np.testing.assert_allclose(primitive.seen[first], Ant.to_heading_frame(world, at_choice),
                                   atol=1e-12)
        # Every step of the interval is seen from the heading at its start, not the current one.
        for seen, current in zip(primitive.seen[first:first + 3], primitive.headings[first:first + 3]):
            np.testing.assert_allclose(_wrapped(yaw_of_quaternion(seen[:, 1:5]) - (current - at_choice)),
                                       0.0, atol=1e-9)
    assert not np.allclose(primitive.headings[-1], primitive.headings[0])  # the ants did turn
    env.close()


def test_a_heading_frame_primitive_needs_a_robot_that_turns():
    primitive = LinearPrimitive(robot="arm", obs_size=6, action_size=3)
    primitive.frame = "start_heading"
    with pytest.raises(PrimitiveMismatchError, match="frame 'start_heading'.*'arm' has none"):
        SkillHierarchyEnv("two_manipulator_bar_push_v2", primitives=primitive)


def test_training_in_the_heading_frame_records_it_in_the_policy_file(tmp_path):
    config = TrainConfig(robot="ant", observe_object=True, init_policy="ant", hidden_size=128,
                         frame="start_heading", start_heading_range=(-np.pi, np.pi), num_envs=2,
                         max_cycles=16, epochs=1, updates_per_epoch=2, batch_size=16, skill_hidden_size=16,
                         buffer_size=500, checkpoint_every=32, eval_freq=0)
    trainer = Trainer(config, run_dir=tmp_path / "run")
    trainer.run(progress=False)
    policy = primitives.load(trainer.run_dir / "policy.pt")
    assert (policy.frame, policy.observes_object) == ("start_heading", True)
    assert primitives.load("ant").frame == "world"  # files from before frames: the world's
    result = evaluate("ant", policy, rollouts=2, steps=3, start_heading=np.pi / 2)
    assert result["frame"] == "start_heading" and result["with_object"]

    state = checkpoint.load(trainer.run_dir / "policy.pt", POLICY_FORMAT)
    with pytest.raises(CheckpointError, match="frame must be one of"):
        SkillPolicy({**state, "frame": "torso"}, source="bad.pt")


@pytest.mark.parametrize(("overrides", "message"), [
    ({"robot": "arm", "frame": "start_heading"}, "frame: the arm's skill env does not take it"),
    ({"frame": "torso"}, "frame must be one of"),
    ({"frame": "start_heading", "skill_switch_every": 10}, "frame 'start_heading' with skill_switch_every"),
    ({"start_heading_range": (2.0, 1.0)}, "start_heading_range must be finite"),
])
def test_bad_frame_settings_are_refused(overrides, message):
    with pytest.raises(ValueError, match=message):
        TrainConfig(**overrides).validate()
