"""A task's arguments as data: one frozen dataclass, checked once, that the env's keyword arguments,
its pickling and its card's Arguments table are all made from.

A task declares a subclass of :class:`TaskArguments`, decorated
``@dataclasses.dataclass(frozen=True, kw_only=True)``: one field per keyword argument, with its
type, its default and a one-line docstring under it (its meaning, unit or range: the card's
"meaning" column). Its ``__post_init__`` checks the task's own rules with
`coopskill_envs.core.checks`, raising a ``ValueError`` that names the argument, what was expected
and what came; arguments that a layer below owns (``frame_skip``, ``max_cycles``, ``width``,
``height``, ``render_mode``, ``render_preset``: `MultiRobotEnv`; a robot's noise or workspace) are
checked there, when the env is built. The env class names the dataclass in its class statement and
takes it as keyword arguments::

    class TwoAntReachEnv(MultiRobotEnv, name="two_ant_reach_v0", arguments=TwoAntReachArguments):
        def __init__(self, **kwargs):
            args = self.arguments = self.Arguments(**kwargs)  # an unknown name: TypeError naming it
            ...
            super().__init__(..., ezpickle_kwargs=args.as_kwargs())

``inspect.signature`` (and so ``help``) of the class shows the fields as typed keyword-only
arguments (:meth:`TaskArguments.signature`), and ``scripts/build_env_cards.py`` writes the card's
table from the fields (:func:`field_docs`).

A version that changes some defaults (a retired version kept for its pinned dynamics) is a
subclass dataclass that declares only those fields again, with their new defaults (their
docstrings are inherited), and a subclass of the env class that names it::

    @dataclasses.dataclass(frozen=True, kw_only=True)
    class TaskV0Arguments(TaskV1Arguments):
        bar_mass: float = 4.0

    class TaskV0Env(TaskV1Env, name="task_v0", arguments=TaskV0Arguments):
        ...  # no __init__: TaskV1Env's parses TaskV0Arguments

Versions whose fields differ (v1's straight goals, v2's turning goals) derive from one base
dataclass of the fields that they share, written once with the current version's defaults and
docstrings: each adds its own fields and declares again those whose default it changed, as above
(`two_ant_bar_push`, `two_manipulator_bar_push`). Its own fields follow the shared ones in its
card and signature.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import textwrap
import typing
from typing import Any


@dataclasses.dataclass(frozen=True, kw_only=True)
class TaskArguments:
    """Base of every task's arguments dataclass; see the module docstring."""

    def as_kwargs(self) -> dict[str, Any]:
        """The fields by name, as given: the keyword arguments that rebuild the env (EzPickle, the
        planners' scratch copies). Values are not copied or converted (not `dataclasses.asdict`)."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}

    @classmethod
    def signature(cls) -> inspect.Signature:
        """The fields as the keyword-only parameters of a constructor, with their types and
        defaults: the ``__signature__`` of an env class that takes these arguments."""
        hints = typing.get_type_hints(cls)
        return inspect.Signature([
            inspect.Parameter(
                field.name, inspect.Parameter.KEYWORD_ONLY, annotation=hints[field.name],
                default=inspect.Parameter.empty if field.default is dataclasses.MISSING else field.default,
            )
            for field in argument_fields(cls)
        ])


@dataclasses.dataclass(frozen=True, kw_only=True)
class RenderArguments(TaskArguments):
    """The rendering arguments that every task takes (`MultiRobotEnv` checks them): a task's
    arguments dataclass derives from this one, and its card and signature list these after the
    task's own (:func:`argument_fields`)."""

    render_mode: str | None = None
    """`"rgb_array"` or `"human"`"""
    render_preset: str = "default"
    """`"default"` (MuJoCo's look) or `"fast"` (no shadows, reflections or multisampling: about 10x
    the frame rate of software rendering)"""
    width: int = 480
    """rendered image width, pixels"""
    height: int = 480
    """rendered image height, pixels"""


def argument_fields(cls: type) -> list[dataclasses.Field]:
    """The fields of the arguments dataclass ``cls`` in the order that its card and its env's
    signature show them: the task's own, then those of :class:`RenderArguments`."""
    fields = dataclasses.fields(cls)
    common = ({field.name for field in dataclasses.fields(RenderArguments)}
              if issubclass(cls, RenderArguments) else set())
    return [f for f in fields if f.name not in common] + [f for f in fields if f.name in common]


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of the dataclass ``cls``, by field name, on one line.

    Read from the source of ``cls`` and of its dataclass bases (`ast`): the string literal that
    follows a field's annotated assignment in the class body. A field that a subclass declares
    again without a docstring keeps its base's. A field without any is left out.
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if "__dataclass_fields__" not in vars(klass):
            continue
        body = ast.parse(textwrap.dedent(inspect.getsource(klass))).body[0].body
        for node, after in zip(body, body[1:]):
            if (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)
                    and isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)):
                docs[node.target.id] = " ".join(after.value.value.split())
    fields = {field.name for field in dataclasses.fields(cls)}
    return {name: doc for name, doc in docs.items() if name in fields}
