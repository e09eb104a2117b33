"""SAC + Hindsight Experience Replay over skills: the meta policy of the seed paper's Algorithm 2.

    python -m baselines.hier_her                          # two_ant_reach_v0, shipped primitives
    python -m baselines.hier_her --task two_ant_reach_v0 --env-steps 300000 --seed 1
    python -m baselines.hier_her --model runs/hier_her/two_ant_reach_v0_s0/model.zip
    python -m baselines.hier_her --resume runs/hier_her/two_ant_reach_v0_s0   # after a kill
    python -m baselines.hier_her --model MODEL --video rollout.mp4
    python -m baselines.hier_her --task T --model MODEL --strip success.png   # frames of a success
    python -m baselines.hier_her --task two_ant_bar_push_v2 --goal-curriculum   # short pushes first
    python experiments/record_demos.py --task two_manipulator_bar_push_v2 --episodes 220 --demos D.zip
    python -m baselines.hier_her --task two_manipulator_bar_push_v2 --demos D.zip   # start on them

The budget ``--env-steps`` counts low-level task steps, as in every command: the meta policy
makes ``env_steps // skill_interval`` skill choices (15,000 by default). Every ``skill_interval``
low-level steps it picks one skill per robot for
`baselines.envs.hierarchy.SkillHierarchyEnv`; Stable-Baselines3's SAC learns from the sparse success
reward alone, with `HerReplayBuffer` relabelling goals (strategy ``future``). A run writes, under
``out/hier_her/<task>_s<seed>``: tensorboard logs, ``curve.csv`` (success rate vs low-level env
steps from deterministic evaluations on fixed seeds), ``curve.png``, ``model.zip`` (the last
model), ``best_model.zip`` (the best on ``--validation-episodes`` validation seeds, disjoint from
the evaluation's, as SB3's ``EvalCallback`` keeps it) and ``summary.json`` (both models on the
evaluation seeds, ``final_eval`` and ``best_eval``; on a bar task, the share of training episodes
whose bar went half the way its goal asks, ``exploration_share``: `baselines.run.exploration`).

Per-task defaults: ``--task T`` starts from `TASK_DEFAULTS` [T], the best recipe measured on T
(budget, learner, primitive, skill interval; docs/history.md has the runs), and every flag given
overrides it. ``--help`` with ``--task T`` shows T's defaults. How: tyro reads ``--task`` alone
first (`parse_config`), then parses the whole command line with T's recipe as its ``default``
instance (``tyro.cli(HierHerConfig, default=...)``); the config is built once from it. In code,
``HierHerConfig.for_task(T, **overrides)`` is the same.

``--goal-curriculum`` trains on goals pulled towards the bar's start, moved out to the task's as the
training episodes succeed (`baselines.envs.goal_curriculum`; the ``--curriculum-*`` flags set its
pace); the evaluations use the task's goals and the reward stays the sparse success.

``--demos FILE`` starts a share of the training episodes on the way of a planner's successful
episodes (experiments/record_demos.py records them on training-side seeds), a little before their
success at first and further back as the learner succeeds from there (`baselines.envs.start_curriculum`;
the ``--demo-*`` flags set its share and pace); the evaluations use the task's own resets, and the
reward stays the sparse success.

``--model MODEL`` acts over the primitives, skill interval and action scale of the command line,
which must be those of MODEL's run (its ``summary.json`` beside it): a run made with
``--primitives P.pt --action-scale 0.6`` is evaluated with the same flags, and other ones are
refused with the flags to pass (the spaces would fit, and the model act over other skills).
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path
from typing import Any, ClassVar

import tyro

from baselines.envs.hierarchy import SkillHierarchyEnv, check_action_scale
from baselines.run import checkpoints
from baselines.run.method import Budget, Method
from baselines.sac import sac_her
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line


@dataclasses.dataclass
class HierHerConfig(sac_her.SacHerConfig):
    """Settings of one hierarchical SAC + HER run."""

    primitives: str = "shipped"
    """'shipped' for the package's primitive per robot kind; or, for all robots, a shipped
    primitive's name (primitives/weights/<name>.pt, e.g. arm_object) or a policy.pt path"""
    skill_interval: int = 10
    """low-level env steps per skill choice (the paper's d)"""
    action_scale: float | None = None
    """factor in (0, 1] on the primitives' low-level actions; None: each robot kind's measured
    default (its robot spec's action_scale: 0.6 for the ant, 1.0 for the arm)"""

    ENV_FIELDS: ClassVar[tuple[str, ...]] = ("primitives", "skill_interval", "action_scale")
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

    @classmethod
    def for_task(cls, task: str | None = None, **overrides: Any) -> HierHerConfig:
        """The config of ``task``'s measured recipe (`TASK_DEFAULTS`; None: the class's default
        task), with ``overrides`` on top."""
        task = cls.task if task is None else task
        return cls(**{"task": task, **TASK_DEFAULTS.get(task, {}), **overrides})


#: Per task, the settings its best measured run changed from the class defaults (the reach
#: defaults); a task not listed trains on the class defaults. Each recipe's runs are in
#: docs/history.md, with their commands and seeds.
TASK_DEFAULTS: dict[str, dict[str, Any]] = {
    # v2: v1's recipe, untuned (seeds 0-2 scored 0.20, 0.30, 0.20, docs/history.md). v1's,
    # docs/history.md "two_manipulator_bar_push_v1: the learners": the object-aware arm, skills of 5
    # steps (10 gave headings off by 0.3-0.5 rad), TQC (SAC and TQC both peaked and fell at d = 10),
    # HER redraws (measured to change few relabels; kept, as the runs were made with it), twice the
    # reach budget (150,000 steps: 0.50, 0.50, 0.60; 300,000: 0.80, 0.75, 0.70, about 40 minutes a
    # run with three side by side on the 2-core machine).
    # Its replay, warm-up and update and evaluation cadence are those of the v1 runs: 300,000,
    # 1,000, 1 and 1,500 skill choices, in env steps at 5 steps a choice.
    "two_manipulator_bar_push_v2": {
        "primitives": "arm_object", "skill_interval": 5, "algo": "tqc", "tau": 0.05, "her_redraws": 4,
        "env_steps": 300_000, "buffer_size": 1_500_000, "learning_starts": 5_000, "train_freq": 5,
        "eval_freq": 7_500,
    },
    # v2: untuned (the learners are issue 25; seeds 0-2 scored 0.00, docs/history.md). The class
    # defaults (the shipped ant skills at the hierarchy's x 0.6, SAC, d = 10) with twice the
    # reach's budget, as for the arm, and a gate that needs tens of seconds of pushing: an
    # episode of 600 steps is 60 choices.
    "two_ant_bar_push_v2": {"env_steps": 300_000},
}


def check_task_defaults(defaults: dict[str, dict[str, Any]]) -> None:
    """Every recipe names a task and only fields of `HierHerConfig` (a ValueError naming it)."""
    import coopskill_envs

    fields = {field.name for field in dataclasses.fields(HierHerConfig)}
    for task, recipe in defaults.items():
        coopskill_envs.check_env_name(task)
        unknown = sorted(set(recipe) - fields)
        if unknown:
            raise ValueError(f"TASK_DEFAULTS[{task!r}] names {unknown}, not fields of HierHerConfig")


def make_env(
    config: HierHerConfig, *, primitives: Any = None, render_mode: str | None = None, training: bool = False
) -> SkillHierarchyEnv:
    """The run's hierarchy env; ``primitives`` (policy objects) overrides ``config.primitives``;
    ``training``: the training env, with the config's goal curriculum."""
    if primitives is None and config.primitives != "shipped":
        primitives = config.primitives
    return SkillHierarchyEnv(
        config.task, primitives=primitives, skill_interval=config.skill_interval,
        action_scale=config.action_scale,
        terminate_on_success=config.terminate_on_success, render_mode=render_mode,
        task_kwargs=config.task_kwargs, goal_curriculum=config.curriculum() if training else None,
        start_curriculum=config.start_curriculum() if training else None,
    )


def train(config: HierHerConfig, *, primitives: Any = None) -> dict[str, Any]:
    """Train one run; a config with ``resume`` set is the run's saved one
    (`baselines.run.checkpoints.resumed_config`), and the run continues from its checkpoint."""
    # A partial, not a lambda: the evaluation process gets the factory pickled.
    return sac_her.train(config, functools.partial(make_env, config, primitives=primitives))


def evaluate_saved(config: HierHerConfig, *, primitives: Any = None) -> dict[str, Any]:
    return sac_her.evaluate_saved(config, lambda **kw: make_env(config, primitives=primitives, **kw))


def recipe_skill_interval(task: str) -> int:
    """The skill interval of ``task``'s recipe (`TASK_DEFAULTS`), low-level steps per skill choice."""
    return HierHerConfig.for_task(task).skill_interval


def budget_skill_interval(budget: Budget, task: str) -> int:
    """The budget's skill interval on ``task``: its own, or (None) the task's recipe's."""
    return recipe_skill_interval(task) if budget.skill_interval is None else budget.skill_interval


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> HierHerConfig:
    """The comparison's run: the task's recipe at ``budget.evaluations`` evaluations, learning from
    the first finished episode on at the latest (HER samples only from finished episodes), in whole
    skill choices."""
    interval = budget_skill_interval(budget, task)
    choices = budget.env_steps // interval
    episode = -(-budget.episode_steps(task) // interval)
    return HierHerConfig.for_task(
        task, seed=seed, eval_episodes=budget.eval_episodes, out=out, progress=False,
        env_steps=budget.env_steps, skill_interval=interval, train_freq=interval,
        eval_freq=max(1, choices // budget.evaluations) * interval,
        learning_starts=min(1_000, max(choices // 10, episode + 1)) * interval,
    )


METHOD = Method("hier_her", compare_config, train)



@dataclasses.dataclass
class TaskChoice:
    """The command line's ``--task`` alone, which `parse_config` reads first."""

    task: str = HierHerConfig.task
    """task name, one of coopskill_envs.list_envs()"""


def parse_config(argv: list[str]) -> HierHerConfig:
    """The command line's config: the task's recipe (`TASK_DEFAULTS`) with the flags given on top.

    tyro reads ``--task`` first, leaving the other flags; the task's recipe is then the default
    instance that tyro parses the whole command line over, so that any flag given overrides it
    and ``--help`` shows the recipe."""
    with usage_errors_on_one_line():
        choice, _ = tyro.cli(TaskChoice, args=argv, return_unknown_args=True, add_help=False)
    default = HierHerConfig.for_task(choice.task)
    with usage_errors_on_one_line():
        return tyro.cli(HierHerConfig, description=__doc__, args=argv, default=default)


def main() -> None:
    config = checkpoints.resumed_config(parse_config(check_retired_flags(sys.argv[1:])))
    sac_her.run_cli(config, functools.partial(make_env, config))


if __name__ == "__main__":
    run_main(main)
