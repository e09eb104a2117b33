"""SAC + Hindsight Experience Replay over skills: the meta policy of the seed paper's Algorithm 2.

    python -m baselines.hier_her                          # two_ant_reach_v0, shipped primitives
    python -m baselines.hier_her --task two_ant_reach_v0 --env-steps 300000 --seed 1
    python -m baselines.hier_her --eval runs/hier_her/two_ant_reach_v0_s0/model.zip
    python -m baselines.hier_her --resume runs/hier_her/two_ant_reach_v0_s0   # after a kill
    python -m baselines.hier_her --eval MODEL --video rollout.mp4

The budget ``--env-steps`` counts low-level task steps, as in every command: the meta policy
makes ``env_steps // skill_interval`` skill choices (15,000 by default). Every ``skill_interval``
low-level steps it picks one skill per robot for
`baselines.hierarchy.SkillHierarchyEnv`; Stable-Baselines3's SAC learns from the sparse success
reward alone, with `HerReplayBuffer` relabelling goals (strategy ``future``). A run writes, under
``out/hier_her/<task>_s<seed>``: tensorboard logs, ``curve.csv`` (success rate vs low-level env
steps from deterministic evaluations on fixed seeds), ``curve.png``, ``model.zip`` and
``summary.json``.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path
from typing import Any, ClassVar

import tyro

from baselines import run, sac_her
from baselines.hierarchy import SkillHierarchyEnv, check_action_scale
from baselines.method import Budget, Method
from coopskill_envs.core.cli import rename_deprecated_flags, run_main, usage_errors_on_one_line


@dataclasses.dataclass
class HierHerConfig(sac_her.SacHerConfig):
    """Settings of one hierarchical SAC + HER run."""

    primitives: str = "shipped"
    """'shipped' for the package's primitive per robot kind, or a policy.pt path for all robots"""
    skill_interval: int = 10
    """low-level env steps per skill choice (the paper's d)"""
    action_scale: float | None = None
    """factor in (0, 1] on the primitives' low-level actions; None: each robot kind's measured
    default (its robot spec's action_scale: 0.6 for the ant, 1.0 for the arm)"""

    method: ClassVar[str] = "hier_her"

    def __post_init__(self) -> None:
        # Before the base class's checks, which divide the budget by it.
        if self.skill_interval <= 0:
            raise ValueError(f"skill_interval must be positive, got {self.skill_interval}")
        super().__post_init__()
        check_action_scale(self.action_scale)

    @property
    def steps_per_trainer_step(self) -> int:
        return self.skill_interval


def make_env(
    config: HierHerConfig, *, primitives: Any = None, render_mode: str | None = None
) -> SkillHierarchyEnv:
    """The run's hierarchy env; ``primitives`` (policy objects) overrides ``config.primitives``."""
    if primitives is None and config.primitives != "shipped":
        primitives = config.primitives
    return SkillHierarchyEnv(
        config.task, primitives=primitives, skill_interval=config.skill_interval,
        action_scale=config.action_scale,
        terminate_on_success=config.terminate_on_success, render_mode=render_mode,
        task_kwargs=config.task_kwargs,
    )


def train(config: HierHerConfig, *, primitives: Any = None) -> dict[str, Any]:
    """Train one run (with ``config.resume``: continue that run, with its saved settings)."""
    config = run.resumed_config(config)
    # A partial, not a lambda: the evaluation process gets the factory pickled.
    return sac_her.train(config, functools.partial(make_env, config, primitives=primitives))


def evaluate_saved(config: HierHerConfig, *, primitives: Any = None) -> dict[str, Any]:
    return sac_her.evaluate_saved(config, lambda **kw: make_env(config, primitives=primitives, **kw))


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> HierHerConfig:
    """The comparison's run: the budget in skill choices, learning from the first finished episode
    on at the latest (HER samples only from finished episodes)."""
    choices = budget.env_steps // budget.skill_interval
    episode = -(-budget.episode_steps(task) // budget.skill_interval)
    return HierHerConfig(
        task=task, seed=seed, eval_episodes=budget.eval_episodes, out=out, progress=False,
        env_steps=budget.env_steps, skill_interval=budget.skill_interval,
        eval_freq=max(1, choices // budget.evaluations),
        learning_starts=min(1_000, max(choices // 10, episode + 1)),
    )


METHOD = Method("hier_her", compare_config, train)



def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(HierHerConfig, description=__doc__,
                          args=rename_deprecated_flags(sys.argv[1:], HierHerConfig.RENAMED_FLAGS))
    config = run.resumed_config(config)
    sac_her.run_cli(config, functools.partial(make_env, config))


if __name__ == "__main__":
    run_main(main)
