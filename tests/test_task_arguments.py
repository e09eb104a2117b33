"""Task arguments as frozen dataclasses (`coopskill_envs.core.task_arguments`): the env's keyword
arguments, its signature, its pickling and its card's Arguments table all come from the fields."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import math
import pickle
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
