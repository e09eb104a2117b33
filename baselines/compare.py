"""Run every method on every task under one low-level step budget; write the table and the plot.

    python -m baselines.compare --tasks two_ant_reach_v0 --seeds 0 1 2 --env-steps 150000

Methods (``--methods``): ``hier_her`` (SAC + HER over the shipped METRA primitives),
``hier_her_diayn`` (the same over the shipped DIAYN primitives; skipped on tasks whose robots have
none, the arm's), ``flat_her`` (SAC + HER on joint torques, one update per skill_interval task
steps: the hierarchy's update count), ``flat_marl`` (one parameter-shared PPO policy for every
robot through SuperSuit, `baselines.flat_marl`), ``mappo`` and ``ippo`` (TorchRL's multi-agent
PPO, a critic over the env's state() or over each robot's observation, `baselines.ppo.torchrl_ppo`;
skipped without the ``torchrl`` extra), ``random_skills`` (no learning). Each run's
summary goes under ``--out``; the table (markdown) and the plot (success rate vs low-level env
steps, mean over seeds with the seeds' range shaded) are written to ``--table`` and ``--plot``.
Runs whose summary already exists are reused, so an interrupted comparison resumes;
``--no-train-missing`` tabulates only the runs already there (for instance runs made one by one,
linked under ``--out``) and lists the missing ones. A training run that was interrupted after a
checkpoint continues from it (`baselines.run`).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import tyro

from baselines.run import checkpoints, files
from baselines.run.method import Budget, Method
from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.discovery import find_exports


def find_methods() -> dict[str, Method]:
    """Every module of `baselines` that exports a ``METHOD``, by the method's name, in the order of
    the module names; a ValueError where two modules name one method."""
    import baselines

    return find_exports("baselines", baselines.__path__, "METHOD",
                        accept=lambda method: isinstance(method, Method),
                        key=lambda method: method.name, what="method",
                        skip=("compare",))  # the consumer itself


#: The methods, by name: the `METHOD` of every module of `baselines` that has one
#: (`find_methods`), so a new method is its module alone.
METHODS: dict[str, Method] = find_methods()


@dataclasses.dataclass
class CompareConfig:
    """Settings of a comparison."""

    tasks: tuple[str, ...] = ("two_ant_reach_v0",)
    """tasks to compare on"""
    methods: tuple[str, ...] = tuple(METHODS)
    """methods to run (see the module docstring)"""
    seeds: tuple[int, ...] = (0, 1, 2)
    """training seeds per method and task"""
    env_steps: int = 150_000
    """training budget of every method, in low-level task steps"""
    skill_interval: int | None = None
    """skill interval of the hierarchical methods, low-level steps per skill choice (None: each
    task's recipe's, `baselines.hier_her.TASK_DEFAULTS`: 10 on the ants, 5 on the arms); the flat
    SAC baseline updates once per as many task steps"""
    eval_episodes: int = 20
    """evaluation episodes (fixed seeds)"""
    evaluations: int = 10
    """evaluations along each training run"""
    out: Path = Path("runs/compare")
    """where the runs go"""
    table: Path = Path("runs/compare/results.md")
    """markdown table written at the end"""
    plot: Path = Path("runs/compare/results.png")
    """learning-curve plot written at the end"""
    train_missing: bool = True
    """train the runs whose summary is missing (False: leave them out of the table and list them)"""

    def __post_init__(self) -> None:
        unknown = sorted(set(self.methods) - set(METHODS))
        if unknown:
            raise ValueError(f"unknown methods {unknown}, expected some of {list(METHODS)}")
        for seed in self.seeds:
            check_seed("--seeds", seed)
        if self.skill_interval is not None and self.skill_interval < 1:
            raise ValueError(f"skill_interval must be >= 1 or None, got {self.skill_interval}")
        if self.env_steps < (self.skill_interval or 10) * self.evaluations:
            raise ValueError("env_steps must allow at least one skill choice per evaluation")

    @property
    def budget(self) -> Budget:
        return Budget(self.env_steps, self.skill_interval, self.evaluations, self.eval_episodes)


def _run_dir(config: CompareConfig, method: str, task: str, seed: int) -> Path:
    return METHODS[method].make_config(task, seed, config.budget, config.out).run_dir


def _continuing(config: Any) -> Any:
    """``config``, or the resume of its run where an interrupted one left a checkpoint."""
    if (config.run_dir / files.CHECKPOINT).is_file():
        return checkpoints.resumed_config(dataclasses.replace(config, resume=config.run_dir))
    return config


def run(config: CompareConfig) -> dict[tuple[str, str], list[dict[str, Any]]]:
    results: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    missing = []
    for task in config.tasks:
        for method in config.methods:
            reason = METHODS[method].skip_reason(task)
            if reason is not None:
                print(f"{task} {method}: {reason}, skipped")
                continue
            for seed in config.seeds:
                method_config = METHODS[method].make_config(task, seed, config.budget, config.out)
                path = method_config.run_dir / "summary.json"
                if path.is_file():
                    summary = json.loads(path.read_text())
                elif config.train_missing:
                    summary = METHODS[method].train(_continuing(method_config))
                else:
                    missing.append(f"{task} {method} seed {seed}")
                    continue
                results[(task, method)].append(summary)
                final = summary["final_eval"]
                print(f"{task} {method} seed {seed}: success {final['success_rate']:.2f}")
    if missing:
        print(f"not run, left out of the table ({len(missing)}): " + "; ".join(missing))
    write_table(config, results)
    write_plot(config, results)
    return results


def write_table(config: CompareConfig, results) -> None:
    lines = [
        f"Budget: {config.env_steps:,} low-level steps per run; evaluation: "
        f"{config.eval_episodes} fixed-seed episodes, deterministic.",
        "",
        "| task | method | seeds | budget per run (env steps) | success rate (mean ± std) "
        "| at any low-level step | at episode end | cooperative success | min contact share "
        "| gradient steps per run | wall time per run (s) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (task, method), summaries in results.items():
        rates = np.array([s["final_eval"]["success_rate"] for s in summaries])
        finals = np.array([s["final_eval"]["final_success_rate"] for s in summaries])
        anys = np.array([s["final_eval"].get("any_step_success_rate", np.nan) for s in summaries])
        coop = [s["final_eval"].get("mean_cooperation") for s in summaries]
        coop_text = "n/a" if any(c is None for c in coop) else f"{np.mean(coop):.2f}"
        together = [s["final_eval"].get("cooperative_success_rate") for s in summaries]
        together_text = "n/a" if any(c is None for c in together) else f"{np.mean(together):.2f}"
        wall = np.mean([s["wall_time_s"] for s in summaries])
        updates = [s.get("gradient_steps") for s in summaries]
        updates_text = "n/a" if any(u is None for u in updates) else f"{np.mean(updates):,.0f}"
        lines.append(
            f"| {task} | {method} | {len(summaries)} | {run_budgets(summaries)} | "
            f"{rates.mean():.2f} ± {rates.std():.2f} | "
            f"{anys.mean():.2f} | {finals.mean():.2f} | {together_text} | {coop_text} | {updates_text} "
            f"| {wall:.0f} |"
        )
    files.atomic_write_text(config.table, "\n".join(lines) + "\n")
    print("\n".join(lines))


def run_budgets(summaries: list[dict[str, Any]]) -> str:
    """The env steps the runs trained for, as their summaries say (runs linked in from elsewhere
    may differ from ``--env-steps``; a PPO run rounds up to whole batches): one number, or each
    distinct one; "0" for a method that trains nothing."""
    steps = sorted({int(s.get("low_level_steps", s.get("env_steps", 0))) for s in summaries})
    return ", ".join(f"{n:,}" for n in steps)


def write_plot(config: CompareConfig, results) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(dict.fromkeys(task for task, _ in results))
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.4), squeeze=False, dpi=100)
    for ax, task in zip(axes[0], tasks):
        for (t, method), summaries in results.items():
            if t != task:
                continue
            curves = [_curve(config, method, task, s["seed"]) for s in summaries]
            curves = [c for c in curves if c is not None]
            if not curves:
                rate = np.mean([s["final_eval"]["success_rate"] for s in summaries])
                ax.axhline(rate, ls=":", label=method)
                continue
            length = min(len(c) for c in curves)
            steps = curves[0][:length, 0]
            rates = np.array([c[:length, 1] for c in curves])
            mean = rates.mean(axis=0)
            (line,) = ax.plot(steps, mean, marker="o", ms=3, label=f"{method} ({len(curves)} seeds)")
            if len(curves) > 1:  # the spread: the seeds' lowest to highest rate at each evaluation
                ax.fill_between(steps, rates.min(axis=0), rates.max(axis=0), color=line.get_color(),
                                alpha=0.15, lw=0)
        ax.set_title(task)
        ax.set_xlabel("low-level env steps")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    with files.atomic_path(config.plot) as temp:
        fig.savefig(temp, format="png")
    plt.close(fig)


def _curve(config: CompareConfig, method: str, task: str, seed: int) -> np.ndarray | None:
    path = _run_dir(config, method, task, seed) / "curve.csv"
    if not path.is_file():
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return np.array([[float(r["low_level_steps"]), float(r["success_rate"])] for r in rows])


def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(CompareConfig, description=__doc__,
                          args=check_retired_flags(sys.argv[1:]))
    run(config)


if __name__ == "__main__":
    run_main(main)
