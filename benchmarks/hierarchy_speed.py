"""Time per skill choice of the skill hierarchy env against raw physics of the same steps.

For each task, in one process and interleaved in repeats so that machine noise hits both alike:

* **hierarchy**: `baselines.envs.hierarchy.SkillHierarchyEnv` with the task's shipped primitives
  (the arm's object-aware one on the arm task, as its recipe), ``env.step(skills)`` over
  pre-drawn random skills, resets included where episodes end: what the main job's env process
  and its evaluations do per skill choice;
* **raw**: ``mujoco.mj_step`` of the task's own model, ``skill_interval x frame_skip`` physics
  steps per choice, on a copy of the state the hierarchy reached (no controls written).

It prints the median milliseconds per skill choice of each and the ratio raw / hierarchy (1.0: the
hierarchy costs no more than its physics). Torch runs on one thread, as in the trainers. To
compare two versions of the code, run it in each checkout with ``PYTHONPATH=.``.

    python benchmarks/hierarchy_speed.py [--tasks two_ant_reach_v0 ...] [--skill-choices 400] [--repeats 3]
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import mujoco
import numpy as np
import torch
import tyro

import coopskill_envs
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from primitives.precision import machine_line


def time_hierarchy(env, skills: np.ndarray) -> float:
    """Seconds per skill choice of ``env.step`` over ``skills``."""
    env.reset(seed=0)
    start = time.perf_counter()
    for action in skills:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / len(skills)


def time_raw(env, choices: int) -> float:
    """Seconds per skill choice of the physics alone: ``skill_interval x frame_skip`` steps."""
    task = env.task
    data = mujoco.MjData(task.model)
    mujoco.mj_copyData(data, task.model, task.data)
    steps = env.skill_interval * task.frame_skip
    start = time.perf_counter()
    for _ in range(choices):
        mujoco.mj_step(task.model, data, nstep=steps)
    return (time.perf_counter() - start) / choices


@dataclasses.dataclass
class HierarchySpeedConfig:
    """What to time, and how often."""

    tasks: list[str] = dataclasses.field(default_factory=coopskill_envs.list_envs)
    """tasks to measure; the default: every registered task"""
    env_steps: int = 4000
    """env steps per timed repeat, per task (skill choices of ``skill_interval`` steps)"""
    skill_interval: int = 10
    """env steps per skill choice"""
    repeats: int = 3
    """interleaved repeats of each measurement; medians are reported"""

    def __post_init__(self) -> None:
        for task in self.tasks:
            coopskill_envs.check_env_name(task)
        if min(self.env_steps, self.skill_interval, self.repeats) < 1:
            raise ValueError(f"--env-steps, --skill-interval and --repeats must be >= 1, got "
                             f"{self.env_steps}, {self.skill_interval}, {self.repeats}")


def bench_task(name: str, config: HierarchySpeedConfig) -> dict:
    from baselines.envs.hierarchy import SkillHierarchyEnv

    primitives = "arm_object" if "manipulator" in name else None
    env = SkillHierarchyEnv(name, primitives=primitives, skill_interval=config.skill_interval)
    choices = max(1, config.env_steps // config.skill_interval)
    skills = np.random.default_rng(0).uniform(-1, 1, (choices, env.action_space.shape[0])).astype(np.float32)
    time_hierarchy(env, skills[: max(1, choices // 10)])  # warm-up
    hierarchy, raw = [], []
    for _ in range(config.repeats):
        hierarchy.append(time_hierarchy(env, skills))
        raw.append(time_raw(env, choices))
    env.close()
    h, r = statistics.median(hierarchy), statistics.median(raw)
    return {"name": name, "hierarchy_ms": 1e3 * h, "raw_ms": 1e3 * r, "ratio": r / h}


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(HierarchySpeedConfig, args=argv, description=__doc__,
                          prog="python benchmarks/hierarchy_speed.py")
    torch.set_num_threads(1)
    print(f"machine: {machine_line()}; env steps/repeat={config.env_steps} skill interval="
          f"{config.skill_interval} repeats={config.repeats} (medians)")
    print("| task | hierarchy ms / choice | raw physics ms / choice | ratio raw / hierarchy |")
    print("|---|---:|---:|---:|")
    for name in config.tasks:
        row = bench_task(name, config)
        print(f"| {row['name']} | {row['hierarchy_ms']:.2f} | {row['raw_ms']:.2f} | {row['ratio']:.3f} |",
              flush=True)


if __name__ == "__main__":
    run_main(main)
