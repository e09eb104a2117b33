"""Each robot kind is defined once, by the `RobotSpec` beside its class; every layer reads it."""

from __future__ import annotations

import gymnasium
import pytest

import coopskill_envs
from coopskill_envs.robots import Robot, RobotSpec, robot_spec, robot_specs
from coopskill_envs.robots.ant import Ant
from coopskill_envs.robots.fetch import Fetch
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE
from coopskill_envs.skill_envs import SKILL_ENVS

SPECS = robot_specs()


def test_specs_are_found_beside_their_classes():
    assert SPECS == {"ant": Ant.spec, "arm": Fetch.spec}
    assert robot_spec("ant") is Ant.spec
    with pytest.raises(ValueError, match=r"unknown robot 'dog', expected one of \['ant', 'arm'\]"):
        robot_spec("dog")
    with pytest.raises(ValueError, match=r"action_scale must be in \(0, 1\]"):
        RobotSpec(**{**vars(Ant.spec), "action_scale": 0.0})


def test_every_task_robot_has_a_spec():
    for name in coopskill_envs.list_envs():
        for robot in coopskill_envs.load_env_module(name).raw_env().robots:
            assert isinstance(robot, Robot) and robot_spec(robot.kind) is type(robot).spec


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_the_skill_env_is_registered_from_the_spec(kind):
    spec = SPECS[kind]
    assert SKILL_ENVS[spec.skill_env_id] == (spec.skill_env_entry_point, spec.skill_env_max_steps)
    env = gymnasium.make(spec.skill_env_id)
    assert env.spec.max_episode_steps == spec.skill_env_max_steps
    _, info = env.reset(seed=0)
    assert info[spec.coverage_key].shape == (2,)
    assert spec.flip_key is None or spec.flip_key in env.step(env.action_space.sample())[-1]
    env.close()


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_the_shipped_primitives_are_the_specs(kind):
    pytest.importorskip("torch")
    import primitives
    from primitives.robots import shipped_primitive, weights_dir

    spec = SPECS[kind]
    robot = {"ant": Ant, "arm": Fetch}[kind]
    assert spec.primitives, f"{kind}: no primitive shipped"
    for objective, file in spec.primitives.items():
        policy = primitives.load(weights_dir() / file)
        observes = objective.endswith("_object")  # also sees the object (object_features)
        assert (policy.robot, policy.algo) == (kind, objective.removesuffix("_object"))
        assert policy.observes_object == observes and (not observes or spec.object_observation)
        obs_size = robot.proprioception_size + (OBJECT_FEATURES_SIZE if observes else 0)
        assert (policy.obs_size, policy.action_size) == (obs_size, robot.action_size)
        assert shipped_primitive(kind, objective) == weights_dir() / file
    default = primitives.load(kind)
    assert default.algo == next(iter(spec.primitives))
    assert shipped_primitive(kind, "csd") is None
