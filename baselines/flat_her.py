"""SAC + HER on the joint low-level action, no skills: the flat baseline of the comparison.

    python -m baselines.flat_her --task two_ant_reach_v0 --env-steps 150000
    python -m baselines.flat_her --resume runs/flat_her/two_ant_reach_v0_s0   # after a kill

The same trainer, evaluation and outputs as `baselines.hier_her` (under ``out/flat_her/``), but the
policy outputs every robot's torques directly at every task step
(`baselines.envs.goal_env.JointActionGoalEnv`). For the same number of *low-level* env steps as a
hierarchy run, pass the same ``--env-steps`` (both count low-level task steps).

By default it makes one gradient step every 10 task steps (``--train-freq 10``): at the same
low-level budget that is as many updates as the hierarchy makes at ``skill_interval`` 10 (one per
skill choice), so the two methods get the same data and the same compute. ``--train-freq 1`` is
SB3's usual one update per step; it costs about 37 ms per task step on one core of the 2-core
development machine, about 1.5 hours per 150,000-step run (docs/history.md).
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path
from typing import Any, ClassVar

import tyro

from baselines import hier_her
from baselines.envs.goal_env import JointActionGoalEnv
from baselines.run import checkpoints
from baselines.run.method import Budget, Method
from baselines.sac import sac_her
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line


@dataclasses.dataclass
class FlatHerConfig(sac_her.SacHerConfig):
    """Settings of one flat SAC + HER run."""

    learning_starts: int = 10_000
    """env steps with random actions before learning"""
    buffer_size: int = 1_000_000
    """replay capacity, env steps"""
    gamma: float = 0.99
    """discount per task step"""
    train_freq: int = 10
    """env steps between gradient updates (10: the hierarchy's update count at skill_interval 10)"""
    env_process: bool = False
    """step the training env in a second process (baselines.envs.env_process); off by default here: with
    one task step per env step and train_freq 10, only one step in ten overlaps a gradient step,
    and the other nine pay for the pipe"""
    fused_updates: bool = False
    """SAC's losses in one graph (baselines.sac.fused_sac); off by default here, where the measured
    results (docs/history.md) are SB3's own gradient steps"""

    method: ClassVar[str] = "flat_her"


def make_env(
    config: FlatHerConfig, *, render_mode: str | None = None, training: bool = False
) -> JointActionGoalEnv:
    """The run's env; ``training``: the training env, with the config's goal curriculum."""
    return JointActionGoalEnv(
        config.task, terminate_on_success=config.terminate_on_success, render_mode=render_mode,
        task_kwargs=config.task_kwargs, goal_curriculum=config.curriculum() if training else None,
        start_curriculum=config.start_curriculum() if training else None,
    )


def train(config: FlatHerConfig) -> dict[str, Any]:
    """Train one run; a config with ``resume`` set is the run's saved one
    (`baselines.run.checkpoints.resumed_config`), and the run continues from its checkpoint."""
    # A partial, not a lambda: the evaluation process gets the factory pickled.
    return sac_her.train(config, functools.partial(make_env, config))


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> FlatHerConfig:
    """The comparison's run: the budget in task steps, one update per ``skill_interval`` of them
    (the hierarchy's update count), learning from the first finished episode on at the latest."""
    steps = budget.env_steps
    return FlatHerConfig(
        task=task, seed=seed, eval_episodes=budget.eval_episodes, out=out, progress=False,
        env_steps=steps, eval_freq=max(1, steps // budget.evaluations),
        learning_starts=min(10_000, max(steps // 10, budget.episode_steps(task) + 1)),
        train_freq=hier_her.budget_skill_interval(budget, task),
    )


METHOD = Method("flat_her", compare_config, train)



def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(FlatHerConfig, description=__doc__, args=check_retired_flags(sys.argv[1:]))
    config = checkpoints.resumed_config(config)
    sac_her.run_cli(config, functools.partial(make_env, config))


if __name__ == "__main__":
    run_main(main)
