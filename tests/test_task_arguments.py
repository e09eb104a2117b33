"""Task arguments as frozen dataclasses (`coopskill_envs.core.task_arguments`): the env's keyword
arguments, its signature, its pickling and its card's Arguments table all come from the fields."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import pickle
import typing
from pathlib import Path

import pytest

import coopskill_envs
from coopskill_envs.core.task_arguments import argument_fields, field_docs
from coopskill_envs.tasks.two_ant_reach import TwoAntReachArguments
from coopskill_envs.tasks.two_manipulator_bar_push import (
    TwoManipulatorBarPushArguments,
    TwoManipulatorBarPushV0Arguments,
    TwoManipulatorBarPushV1Arguments,
)

ROOT = Path(__file__).resolve().parent.parent
#: Every task version, current or retired, whose class declares an arguments dataclass.
TASKS = [name for name in coopskill_envs.list_envs() + coopskill_envs.retired_envs()
         if coopskill_envs.task_class(name).Arguments is not None]
CARDS = [name for name in TASKS if name in coopskill_envs.list_envs()]


def test_the_converted_tasks_declare_arguments():
    assert {"two_ant_reach_v0", "two_manipulator_bar_push_v2", "two_manipulator_bar_push_v1",
            "two_manipulator_bar_push_v0"} <= set(TASKS)


_OFFSETS = tuple[tuple[float, float], tuple[float, float]]
_BOX = tuple[tuple[float, float, float], tuple[float, float, float]]

#: Every task version's arguments as they were before the retired versions' dataclasses derived
#: from shared bases (main at 2143a7f): field name -> (type, default). A refactor of the classes
#: keeps each version's arguments; a new version or a deliberate change of one edits this table.
ARGUMENTS = {
    "two_ant_bar_push_v0": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 1000),
        "bar_length": (float, 3.0),
        "bar_mass": (float, 4.0),
        "bar_friction": (float, 0.25),
        "sled": (bool, False),
        "goal_distance": (tuple[float, float], (1.0, 2.0)),
        "goal_heading_range": (float, 0.3),
        "position_tolerance": (float, 0.3),
        "heading_tolerance": (float, 0.15),
        "bar_start_noise": (tuple[float, float], (0.1, 0.1)),
        "ant_start_offsets": (_OFFSETS | None, None),
        "reset_noise_scale": (float, 0.1),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 5),
    },
    "two_ant_bar_push_v1": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 1000),
        "bar_length": (float, 3.0),
        "bar_mass": (float, 30.0),
        "bar_friction": (float, 0.0255),
        "sled": (bool, True),
        "goal_distance": (tuple[float, float], (1.0, 2.0)),
        "goal_heading_range": (float, 0.0),
        "position_tolerance": (float, 0.3),
        "heading_tolerance": (float, 0.15),
        "bar_start_noise": (tuple[float, float], (0.1, 0.1)),
        "ant_start_offsets": (_OFFSETS | None, None),
        "reset_noise_scale": (float, 0.1),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 5),
    },
    "two_ant_bar_push_v2": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 600),
        "bar_length": (float, 3.0),
        "bar_mass": (float, 3.0),
        "bar_friction": (float, 0.2),
        "turn_friction": (float, 0.5),
        "span_clearance": (float | None, 1.1),
        "post_length": (float, 0.2),
        "yaw_inertia": (float | None, 0.3),
        "turn_limit": (float | None, None),
        "goal_heading_change": (tuple[float, float], (0.3, 0.6)),
        "goal_end_advance": (tuple[float, float], (0.8, 3.0)),
        "position_tolerance": (float, 0.3),
        "heading_tolerance": (float, 0.1),
        "rest_speed": (float, 0.05),
        "rest_yaw_rate": (float, 0.05),
        "bar_start_noise": (tuple[float, float], (0.1, 0.1)),
        "ant_start_offsets": (_OFFSETS | None, ((-1.4, 2.4), (1.4, 2.4))),
        "reset_noise_scale": (float, 0.1),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 5),
    },
    "two_ant_reach_v0": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 500),
        "arena_radius": (float, 5.0),
        "goal_tolerance": (float, 0.5),
        "min_goal_separation": (float, 2.0),
        "min_start_distance": (float, 2.0),
        "ant_spacing": (float, 3.0),
        "reset_noise_scale": (float, 0.1),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 5),
    },
    "two_jaco_bar_moving_v0": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 200),
        "bar_length": (float, 0.8),
        "bar_mass": (float, 5.0),
        "bar_friction": (float, 3.0),
        "goal_heading_change": (tuple[float, float], (0.1, 0.3)),
        "goal_end_advance": (tuple[float, float], (0.05, 0.3)),
        "position_tolerance": (float, 0.03),
        "heading_tolerance": (float, 0.04),
        "rest_speed": (float, 0.01),
        "rest_yaw_rate": (float, 0.05),
        "lift_height": (float, 0.03),
        "lie_tolerance": (float, 0.01),
        "bar_start_noise": (tuple[float, float], (0.02, 0.05)),
        "arm_spacing": (float, 0.8),
        "arm_workspace": (_BOX, ((0.2, -0.5, 0.015), (0.75, 0.5, 0.4))),
        "arm_home": (tuple[float, float, float], (0.4, 0.0, 0.15)),
        "bar_start_x": (float, 0.4),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 25),
    },
    "two_manipulator_bar_push_v0": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 100),
        "bar_length": (float, 0.8),
        "bar_mass": (float, 1.0),
        "bar_friction": (float, 0.5),
        "goal_distance": (tuple[float, float], (0.15, 0.25)),
        "goal_heading_range": (float, 0.08),
        "position_tolerance": (float, 0.04),
        "heading_tolerance": (float, 0.08),
        "bar_start_noise": (tuple[float, float], (0.02, 0.05)),
        "arm_spacing": (float, 0.8),
        "arm_workspace": (_BOX, ((0.45, -0.2, 0.44), (0.85, 0.2, 0.75))),
        "arm_home": (tuple[float, float, float], (0.55, 0.0, 0.6)),
        "bar_start_x": (float, 0.52),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 20),
    },
    "two_manipulator_bar_push_v1": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 100),
        "bar_length": (float, 0.8),
        "bar_mass": (float, 1.0),
        "bar_friction": (float, 0.5),
        "goal_distance": (tuple[float, float], (0.15, 0.25)),
        "goal_heading_range": (float, 0.08),
        "position_tolerance": (float, 0.04),
        "heading_tolerance": (float, 0.08),
        "bar_start_noise": (tuple[float, float], (0.02, 0.05)),
        "arm_spacing": (float, 0.8),
        "arm_workspace": (_BOX, ((0.45, -0.2, 0.44), (0.85, 0.2, 0.48))),
        "arm_home": (tuple[float, float, float], (0.45, 0.0, 0.47)),
        "bar_start_x": (float, 0.56),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 20),
    },
    "two_manipulator_bar_push_v2": {
        "render_mode": (str | None, None),
        "render_preset": (str, "default"),
        "width": (int, 480),
        "height": (int, 480),
        "max_cycles": (int, 100),
        "bar_length": (float, 0.8),
        "bar_mass": (float, 1.0),
        "bar_friction": (float, 0.5),
        "goal_heading_change": (tuple[float, float], (0.1, 0.3)),
        "goal_end_advance": (tuple[float, float], (0.08, 0.32)),
        "position_tolerance": (float, 0.04),
        "heading_tolerance": (float, 0.04),
        "rest_speed": (float, 0.01),
        "rest_yaw_rate": (float, 0.05),
        "bar_start_noise": (tuple[float, float], (0.02, 0.05)),
        "arm_spacing": (float, 0.8),
        "arm_workspace": (_BOX, ((0.45, -0.2, 0.44), (0.85, 0.2, 0.48))),
        "arm_home": (tuple[float, float, float], (0.45, 0.0, 0.47)),
        "bar_start_x": (float, 0.53),
        "terminate_on_success": (bool, True),
        "frame_skip": (int, 20),
    },
}


def test_every_version_has_the_arguments_it_had():
    """Each arguments dataclass's field names, types and defaults are the table's, in any order (the
    cards' test checks the order that a current version's card and signature show)."""
    found = {}
    for name in ARGUMENTS:
        arguments = coopskill_envs.task_class(name).Arguments
        hints = typing.get_type_hints(arguments)
        found[name] = {f.name: (hints[f.name], f.default) for f in dataclasses.fields(arguments)}
        assert all(f.default_factory is dataclasses.MISSING for f in dataclasses.fields(arguments))
    assert set(TASKS) == set(ARGUMENTS)
    for name, fields in ARGUMENTS.items():
        assert found[name] == fields, name


@pytest.mark.parametrize("name", TASKS)
def test_every_field_has_a_docstring_and_the_dataclass_is_frozen(name):
    arguments = coopskill_envs.task_class(name).Arguments
    docs = field_docs(arguments)
    assert set(docs) == {f.name for f in dataclasses.fields(arguments)}
    assert all(docs.values())
    with pytest.raises(dataclasses.FrozenInstanceError):
        arguments().max_cycles = 1


@pytest.mark.parametrize("name", TASKS)
def test_the_env_signature_is_the_fields(name):
    cls = coopskill_envs.task_class(name)
    parameters = inspect.signature(cls).parameters
    fields = argument_fields(cls.Arguments)
    assert list(parameters) == [f.name for f in fields]
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in parameters.values())
    assert [p.default for p in parameters.values()] == [f.default for f in fields]


@pytest.mark.parametrize("name", CARDS)
def test_the_cards_arguments_table_is_the_fields(name):
    """Names and defaults of the card's table, in order, are the dataclass's fields."""
    cls = coopskill_envs.task_class(name)
    card = (ROOT / "docs" / "envs" / f"{cls.__module__.rpartition('.')[2]}.md").read_text()
    section = card[card.index("## Arguments\n"):]
    section = section[:section.index("\n## ")]
    rows = [[cell.strip() for cell in line.split("|")[1:3]] for line in section.splitlines()
            if line.startswith("| `")]
    fields = argument_fields(cls.Arguments)
    assert [argument.strip("`") for argument, _ in rows] == [f.name for f in fields]
    assert [ast.literal_eval(default.strip("`")) for _, default in rows] == [f.default for f in fields]
    docs = field_docs(cls.Arguments)
    assert all(f"| {docs[f.name]} |" in section for f in fields)


@pytest.mark.parametrize(("arguments", "argument", "value"), [
    (TwoAntReachArguments, "arena_radius", 0.0),
    (TwoAntReachArguments, "goal_tolerance", -1.0),
    (TwoAntReachArguments, "min_goal_separation", 20.0),
    (TwoAntReachArguments, "min_start_distance", math.inf),
    (TwoAntReachArguments, "ant_spacing", 1.0),
    (TwoManipulatorBarPushArguments, "goal_heading_change", (0.3, 0.1)),
    (TwoManipulatorBarPushArguments, "goal_end_advance", (0.08, 0.2)),
    (TwoManipulatorBarPushArguments, "rest_speed", 0.0),
    (TwoManipulatorBarPushArguments, "arm_spacing", 0.3),
    (TwoManipulatorBarPushArguments, "bar_start_x", math.nan),
    (TwoManipulatorBarPushV1Arguments, "arm_spacing", 0.3),
    (TwoManipulatorBarPushV0Arguments, "bar_start_x", math.inf),
])
def test_a_bad_value_raises_naming_the_argument_and_the_value(arguments, argument, value):
    with pytest.raises(ValueError, match=argument) as raised:
        arguments(**{argument: value})
    assert repr(value) in str(raised.value)


@pytest.mark.parametrize("name", CARDS)
def test_the_env_keeps_its_arguments_and_refuses_an_unknown_one(name):
    module = coopskill_envs.load_env_module(name)
    env = module.parallel_env(max_cycles=7)
    assert env.arguments == env.Arguments(max_cycles=7) and env.max_cycles == 7
    clone = pickle.loads(pickle.dumps(env))
    assert clone.arguments == env.arguments
    with pytest.raises(TypeError, match="max_cycle'"):
        module.parallel_env(max_cycle=7)
    env.close()
    clone.close()


def test_a_retired_version_changes_only_its_defaults():
    """v0's arguments are v1's with the defaults that v1 changed; each field keeps v1's docstring."""
    v1, v0 = TwoManipulatorBarPushV1Arguments(), TwoManipulatorBarPushV0Arguments()
    changed = {name for name, value in v1.as_kwargs().items() if v0.as_kwargs()[name] != value}
    assert changed == {"arm_workspace", "arm_home", "bar_start_x"}
    assert field_docs(TwoManipulatorBarPushV0Arguments) == field_docs(TwoManipulatorBarPushV1Arguments)
    env = coopskill_envs.task_class("two_manipulator_bar_push_v0")()
    assert env.arguments == v0 and env.bar_start[0] == 0.52
    env.close()
