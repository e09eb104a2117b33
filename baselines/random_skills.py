"""Random skills, no meta-level learning: what the primitives achieve by chance.

    python -m baselines.random_skills --task two_ant_reach_v0 --eval-episodes 50

Every skill interval each robot gets a fresh skill drawn uniformly on the unit sphere (from a
generator seeded with ``--seed``), on the same fixed evaluation seeds as the trained methods.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import tyro

from baselines import hier_her
from baselines.envs.hierarchy import SkillHierarchyEnv, check_action_scale
from baselines.run.evaluation import evaluate
from baselines.run.files import config_values, write_summary
from baselines.run.method import Budget, Method
from baselines.run.options import MethodOptions
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line


@dataclasses.dataclass
class RandomSkillsConfig(MethodOptions):
    """Settings of a random-skills evaluation (``--seed`` seeds the random skills; the summary goes
    to out/random_skills/<task>_s<seed>/summary.json)."""

    primitives: str = "shipped"
    """'shipped' for the package's primitive per robot kind, a shipped primitive's name
    (primitives/weights/<name>.pt, e.g. arm_object) or a policy.pt path"""
    skill_interval: int = 10
    """low-level env steps per skill choice"""
    action_scale: float | None = None
    """factor in (0, 1] on the primitives' actions; None: each robot kind's default (as hier_her)"""

    method: ClassVar[str] = "random_skills"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive_int("skill_interval", self.skill_interval)
        check_action_scale(self.action_scale)


def random_skill_policy(sizes: list[int], seed: int) -> Callable[[Any], np.ndarray]:
    """A policy that ignores its observation: one unit skill per robot (``sizes``: each robot's
    skill dimension), drawn uniformly on the sphere from a generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)

    def random_skills(_observation) -> np.ndarray:
        parts = [rng.standard_normal(d) for d in sizes]
        return np.concatenate([z / np.linalg.norm(z) for z in parts]).astype(np.float32)

    return random_skills


def run(config: RandomSkillsConfig, *, primitives: Any = None) -> dict[str, Any]:
    import torch

    # One small network call per step: on 2 busy cores a second torch thread made the same
    # evaluation 13x slower (experiments/bar_floors.py, 2026-12-25).
    torch.set_num_threads(1)
    if primitives is None and config.primitives != "shipped":
        primitives = config.primitives
    env = SkillHierarchyEnv(
        config.task, primitives=primitives, skill_interval=config.skill_interval,
        action_scale=config.action_scale,
        task_kwargs=config.task_kwargs,
    )
    result = evaluate(random_skill_policy(env.skill_dims, config.seed), env, episodes=config.eval_episodes)
    env.close()
    summary = {
        "method": config.method, "task": config.task, "seed": config.seed, "env_steps": 0,
        "low_level_steps": 0, "gradient_steps": 0, "wall_time_s": 0.0,
        "final_eval": {"timesteps": 0, "low_level_steps": 0, **dataclasses.asdict(result)},
        "config": config_values(config),
    }
    write_summary(config.run_dir, summary)
    return summary


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> RandomSkillsConfig:
    """The comparison's evaluation: no training; the skills, the skill interval and the action
    scale of the hierarchy's recipe for the task (`baselines.hier_her.TASK_DEFAULTS`; the arm's
    object-aware skills every 5 steps), so that the row is that hierarchy with its choices random."""
    recipe = hier_her.HierHerConfig.for_task(task)
    return RandomSkillsConfig(task=task, seed=seed, primitives=recipe.primitives,
                              skill_interval=hier_her.budget_skill_interval(budget, task),
                              action_scale=recipe.action_scale, eval_episodes=budget.eval_episodes, out=out)


METHOD = Method("random_skills", compare_config, run)



def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(RandomSkillsConfig, description=__doc__)
    summary = run(config)
    print(json.dumps(summary["final_eval"], indent=2))


if __name__ == "__main__":
    run_main(main)
