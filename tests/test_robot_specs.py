"""Each robot kind is defined once, by the `RobotSpec` beside its class; every layer reads it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import coopskill_envs
from coopskill_envs.robots import Robot, RobotSpec, robot_spec, robot_specs
from coopskill_envs.robots.ant import Ant
from coopskill_envs.robots.fetch import Fetch
from coopskill_envs.robots.jaco import Jaco
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE
from coopskill_envs.skill_envs import SKILL_ENVS

SPECS = robot_specs()
ROOT = Path(__file__).resolve().parent.parent


def test_specs_are_found_beside_their_classes():
    assert SPECS == {"ant": Ant.spec, "arm": Fetch.spec, "jaco": Jaco.spec}
    assert robot_spec("ant") is Ant.spec
    with pytest.raises(ValueError, match=r"unknown robot 'dog', expected one of \['ant', 'arm', 'jaco'\]"):
        robot_spec("dog")
    with pytest.raises(ValueError, match=r"action_scale must be in \(0, 1\]"):
        RobotSpec(**{**vars(Ant.spec), "action_scale": 0.0})


def test_every_task_robot_has_a_spec():
    for name in coopskill_envs.list_envs():
        for robot in coopskill_envs.load_env_module(name).raw_env().robots:
            assert isinstance(robot, Robot) and robot_spec(robot.kind) is type(robot).spec


def test_every_registered_skill_env_is_a_robot_kinds():
    assert sorted(SKILL_ENVS) == sorted(spec.skill_env_id for spec in SPECS.values())


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_the_skill_env_is_registered_as_the_spec_says(kind):
    """`SKILL_ENVS` is written out, so that registering it imports no robot module."""
    spec = SPECS[kind]
    line = (spec.skill_env_entry_point, spec.skill_env_max_steps)
    assert SKILL_ENVS.get(spec.skill_env_id) == line, (
        f"robot {kind!r}: coopskill_envs.skill_envs.SKILL_ENVS should have {spec.skill_env_id!r}: {line!r}")
    env = gymnasium.make(spec.skill_env_id)
    assert env.spec.max_episode_steps == spec.skill_env_max_steps
    _, info = env.reset(seed=0)
    assert info[spec.coverage_key].shape == (2,)
    assert spec.flip_key is None or spec.flip_key in env.step(env.action_space.sample())[-1]
    env.close()


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_a_robot_kind_is_one_module_whose_skill_env_carries_its_card(kind):
    spec = SPECS[kind]
    env = gymnasium.make(spec.skill_env_id).unwrapped
    module, _, name = spec.skill_env_entry_point.partition(":")
    assert type(env).__module__ == type(env.robot).__module__ == module and type(env).__name__ == name
    assert type(env.robot).spec is spec
    for section in ("## Description", "## Action space", "## Observation space", "## Skill input",
                    "## Rewards", "## Episode end", "## Arguments", "## Version history"):
        assert section in type(env).__doc__, f"{name} lacks {section}"
    env.close()


@pytest.mark.parametrize("kind", sorted(SPECS))
def test_the_shipped_primitives_are_the_specs(kind):
    pytest.importorskip("torch")
    import primitives
    from primitives.robots import shipped_primitive, weights_dir

    spec = SPECS[kind]
    robot = {"ant": Ant, "arm": Fetch, "jaco": Jaco}[kind]
    if kind == "jaco":
        # Issue 42's primitive (its item 3) is not trained yet: the kind ships none, and says so.
        assert spec.primitives == {}
        pytest.skip("jaco: no primitive shipped yet (issue 42, item 3)")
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


#: A new robot kind, whole in one module: the robot, its skill env and its ``SPEC``. The robot
#: reuses the ant's model; the skill env is only what is the kind's own (robot, arena, skill input).
TOY_ROBOT_MODULE = textwrap.dedent('''
    """A toy robot kind: the ant's model under another kind, with its own skill env."""

    import numpy as np

    from coopskill_envs.arenas import floor_arena
    from coopskill_envs.robots.ant import Ant
    from coopskill_envs.core.robot_spec import RobotSpec
    from coopskill_envs.core.skill_env import SingleRobotSkillEnv

    SPEC = RobotSpec(
        kind="toy", skill_env_id="coopskill/ToySkill-v0",
        skill_env_entry_point="coopskill_envs.robots.toy:ToySkillEnv", skill_env_max_steps=10,
        coverage_key="xy", coverage_cell=1.0, coverage_label="torso x-y", primitives={},
    )


    class Toy(Ant):
        spec = SPEC


    class ToySkillEnv(SingleRobotSkillEnv):
        def __init__(self, *, render_mode: str | None = None) -> None:
            super().__init__(
                robot=Toy("toy", index=0, base_pos=(0.0, 0.0)), scene=floor_arena(view_radius=4.0),
                skill_input_size=2, frame_skip=5, render_mode=render_mode, width=64, height=64,
            )

        def skill_input(self) -> np.ndarray:
            return self.robot.position(self.data).copy()

        def _extra_info(self) -> dict:
            return {"xy": self.robot.position(self.data).copy()}
''')

#: Run in a fresh process with the toy module in the package: what the env layer makes of it.
TOY_CHECK = textwrap.dedent('''
    import json

    import gymnasium

    import coopskill_envs  # noqa: F401  (registers the skill envs)
    from coopskill_envs.robots import robot_specs
    from coopskill_envs.robots.toy import Toy, ToySkillEnv

    spec = robot_specs()["toy"]
    env = gymnasium.make(spec.skill_env_id)
    observation, info = env.reset(seed=0)
    steps = 0
    truncated = False
    while not truncated:
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        assert reward == 0.0 and not terminated and info[spec.coverage_key].shape == (2,)
    print(json.dumps({
        "kinds": sorted(robot_specs()), "spec_is_the_class_spec": spec is Toy.spec,
        "env_class": type(env.unwrapped) is ToySkillEnv, "observation": list(observation.shape),
        "steps": steps, "skill_input": list(info["skill_input"].shape),
    }))
''')


def test_a_new_robot_is_one_module(tmp_path):
    """docs/index.md "Extending": a robot kind is one module of `coopskill_envs.robots` (plus its
    weights and its skill env's line in `SKILL_ENVS`). The package is copied with the module and
    the line added and nothing else changed; a fresh process finds its spec, registers and steps
    its skill env, and the skill trainer's CLI trains a policy file for it that `primitives.load`
    reads."""
    pytest.importorskip("torch")
    import primitives

    source = tmp_path / "src"
    shutil.copytree(ROOT / "coopskill_envs", source / "coopskill_envs",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (source / "coopskill_envs" / "robots" / "toy.py").write_text(TOY_ROBOT_MODULE)
    registration = source / "coopskill_envs" / "skill_envs" / "__init__.py"
    last = '    "coopskill/JacoSkill-v0": ("coopskill_envs.robots.jaco:JacoSkillEnv", 200),\n'
    assert last in registration.read_text()
    registration.write_text(registration.read_text().replace(
        last, last + '    "coopskill/ToySkill-v0": ("coopskill_envs.robots.toy:ToySkillEnv", 10),\n'))
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join((str(source), str(ROOT)))}

    def run(*args: str) -> str:
        result = subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=tmp_path,
                                env=environment)
        assert result.returncode == 0, result.stderr
        return result.stdout

    assert json.loads(run("-c", TOY_CHECK).splitlines()[-1]) == {
        "kinds": ["ant", "arm", "jaco", "toy"], "spec_is_the_class_spec": True, "env_class": True,
        "observation": [27], "steps": 10, "skill_input": [2],
    }
    run("-m", "primitives.train", "--robot", "toy", "--num-envs", "1", "--max-cycles", "4",
        "--epochs", "2", "--updates-per-epoch", "1", "--batch-size", "4", "--hidden-size", "8",
        "--skill-hidden-size", "8", "--buffer-size", "8", "--eval-freq", "0", "--device", "cpu",
        "--no-progress", "--out", str(tmp_path))
    run_dir = tmp_path / "metra" / "toy_s0"  # out/<algo>/<robot>_s<seed>, as every command's --out
    policy = primitives.load(run_dir / "policy.pt")
    assert (policy.robot, policy.obs_size, policy.action_size) == ("toy", 27, 8)
    assert (policy.trained["epochs"], policy.trained["env_steps"], policy.trained["updates"]) == (2, 8, 2)
    assert policy(np.zeros(27), np.array([1.0, 0.0])).shape == (8,)
