"""`Method`: what `baselines.compare` needs of one method, exported by that method's module.

Each method module (``hier_her``, ``hier_her_diayn``, ``flat_her``, ``flat_marl``, ``mappo``,
``ippo``, ``random_skills``) defines ``METHOD = Method(...)``: how a comparison's shared budget becomes the
method's own config, how it runs, and where its run folder is. `baselines.compare` iterates
them (`baselines.compare.find_methods`) and knows none by name, so a new method is its module.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coopskill_envs


@dataclass(frozen=True)
class Budget:
    """What a comparison gives every method alike."""

    env_steps: int
    """training budget, low-level task steps"""
    skill_interval: int | None
    """low-level steps per skill choice of the hierarchical methods; the flat ones update as often
    (None: each task's own, that of the hierarchy's recipe for it, `baselines.hier_her.TASK_DEFAULTS`)"""
    evaluations: int
    """evaluations along each training run"""
    eval_episodes: int
    """episodes per evaluation, on the fixed evaluation seeds"""

    def episode_steps(self, task: str) -> int:
        """Low-level steps of one episode of ``task`` (its default ``max_cycles``)."""
        return _episode_steps(task)


@functools.cache
def _episode_steps(task: str) -> int:
    return coopskill_envs.load_env_module(task).raw_env().max_cycles


@dataclass(frozen=True)
class Method:
    """One method of the comparison."""

    name: str
    """its name in ``--methods`` and in the table"""
    make_config: Callable[[str, int, Budget, Path], Any]
    """``(task, seed, budget, out)`` -> the method's config; its ``run_dir`` is the run's folder"""
    train: Callable[[Any], dict[str, Any]]
    """runs a config; returns the run's summary (also written to ``run_dir/summary.json``)"""
    skip_reason: Callable[[str], str | None] = lambda task: None
    """why the method does not apply to a task (it is then skipped), or None"""
