"""The hierarchy over the shipped DIAYN primitives: `baselines.hier_her` with other skills.

It applies to the tasks whose robots are of one kind with a ``"diayn"`` primitive in its spec
(`coopskill_envs.robots.RobotSpec.primitives`: the ant's); its runs go under ``out/diayn``. On
its own it is ``python -m baselines.hier_her --primitives primitives/weights/ant_diayn.pt``.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import coopskill_envs
from baselines import hier_her
from baselines.run.method import Budget, Method


@functools.cache
def diayn_primitive(task: str) -> Path | None:
    """The shipped DIAYN primitive of the task's robots, or None (robots of several kinds, or of a
    kind that has none)."""
    from primitives.robots import shipped_primitive

    kinds = {robot.kind for robot in coopskill_envs.load_env_module(task).raw_env().robots}
    if len(kinds) != 1:
        return None
    path = shipped_primitive(kinds.pop(), "diayn")
    return path if path is not None and path.is_file() else None


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> hier_her.HierHerConfig:
    config = hier_her.compare_config(task, seed, budget, out / "diayn")
    return dataclasses.replace(config, primitives=str(diayn_primitive(task)))


def skip_reason(task: str) -> str | None:
    return None if diayn_primitive(task) is not None else "no DIAYN primitive is shipped for its robots"


METHOD = Method("hier_her_diayn", compare_config, hier_her.train, skip_reason)
