"""Wall time of the main job (``python -m baselines.hier_her``) with the speedups off and on.

Runs the default hierarchical SAC + HER training for ``--env-steps`` env steps (skill choices of 10
steps; the main job makes 150,000) with the main job's evaluations (every 15,000 env steps, 1,500
choices, 20 episodes of 500
steps, plus one at the start) and its random-action warm-up scaled to that length (the main job:
1,000 of 15,000 choices), so that training, updates and evaluation keep about their shares of
the main job's time, once per variant per repeat, the variants interleaved (A B A B ...) so
that load from other processes hits each alike. Each run is a whole ``baselines.hier_her.train``
call: env and primitive loading, the evaluation process's start-up, training, evaluations, saving.

Variants (``--variants``; the first is the baseline of the ratios):

* ``today``: the path before issue 15: fp32 updates with SB3's default Adam, evaluation and the
  env in the training process;
* ``fast``: the defaults: SAC's losses in one graph with one backward pass (``--fused-updates``,
  `baselines.sac.fused_sac`), bf16 hidden layers where the CPU has bf16 units, AMX or avx512_bf16
  (``--bf16 auto``), Adam's
  fused kernel (``--fused-adam``), evaluations in a second process (``--eval-process``), and the
  training env in a third, each env step overlapping the gradient step before it
  (``--env-process``, `baselines.envs.env_process`);
* ``bf16``, ``eval-process``, ``env-process``, ``fused-adam``, ``fused-updates``: ``today`` with
  one speedup each; ``fast-no-env-process``, ``fast-no-fused-updates``: ``fast`` without that
  one; ``fast-fp32``: ``fast`` with bf16 off (the defaults on a CPU without bf16 units);
  ``fast-2threads``: ``fast`` with 2 torch threads.

Usage: ``python benchmarks/main_job_speed.py [--env-steps 30000] [--repeats 2]
[--task two_ant_reach_v0] [--variants today fast] [--seed 0] [--eval-freq 15000]``.
Prints the machine (CPU model, usable cores, AMX, avx512_bf16), each run's wall time, CPU time
of the training process and of the evaluation process, and final success rate, and each
variant's median wall time as a ratio to the first's. On a machine shared with other jobs the
training process's CPU time is the better guide to the wall time on idle cores: the
evaluation process then runs on the other core, and the training process never waits for it.
"""

from __future__ import annotations

import dataclasses
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Literal

import tyro

from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from primitives.precision import machine_line

#: The main job's schedule, in env steps (baselines.hier_her's defaults: 15,000 skill choices of 10
#: steps, an evaluation every 1,500 of them, 1,000 of random actions first).
MAIN_JOB = {"env_steps": 150_000, "eval_freq": 15_000, "learning_starts": 10_000}

#: The path before issue 15: every speedup off.
TODAY = {"bf16": "off", "eval_process": False, "env_process": False, "fused_adam": False,
         "fused_updates": False}
VARIANTS = {
    "today": TODAY,
    "fast": {},  # the defaults
    "bf16": {**TODAY, "bf16": "auto"},
    "eval-process": {**TODAY, "eval_process": True},
    "env-process": {**TODAY, "env_process": True},
    "fused-adam": {**TODAY, "fused_adam": True},
    "fused-updates": {**TODAY, "fused_updates": True},
    "fast-no-env-process": {"env_process": False},
    "fast-no-fused-updates": {"fused_updates": False},
    "fast-fp32": {"bf16": "off"},
    "fast-2threads": {"threads": 2},
}


def run_once(task: str, env_steps: int, eval_freq: int, seed: int, out: Path,
             overrides: dict) -> dict[str, float]:
    """One training; returns its wall time, CPU times (s) and final success rate."""
    from baselines import hier_her

    interval = hier_her.HierHerConfig.skill_interval
    # The warm-up keeps its share of the main job's, in whole skill choices.
    warm_up = round(MAIN_JOB["learning_starts"] * env_steps / MAIN_JOB["env_steps"] / interval) * interval
    config = hier_her.HierHerConfig(
        task=task, seed=seed, env_steps=env_steps, eval_freq=eval_freq, learning_starts=warm_up,
        out=out, progress=False, **overrides,
    )
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    summary = hier_her.train(config)
    wall = time.perf_counter() - start
    own_end, children_end = (resource.getrusage(resource.RUSAGE_SELF),
                             resource.getrusage(resource.RUSAGE_CHILDREN))
    return {
        "wall": wall,
        "cpu": own_end.ru_utime + own_end.ru_stime - own.ru_utime - own.ru_stime,
        "eval_cpu": (children_end.ru_utime + children_end.ru_stime
                     - children.ru_utime - children.ru_stime),
        "success": summary["final_eval"]["success_rate"],
    }


@dataclasses.dataclass
class MainJobSpeedConfig:
    """Which variants to time, on how long a run."""

    env_steps: int = 30_000
    """env steps per run (the main job's 150,000: 15,000 skill choices of 10 steps)"""
    repeats: int = 2
    """runs per variant, interleaved (median reported)"""
    task: str = "two_ant_reach_v0"
    """a hierarchy task, e.g. two_ant_bar_push_v2"""
    variants: list[Literal[tuple(VARIANTS)]] = dataclasses.field(  # type: ignore[valid-type]
        default_factory=lambda: ["today", "fast"])
    """configurations to time; the first is the baseline of the ratios"""
    seed: int = 0
    """seed of every run"""
    eval_freq: int = MAIN_JOB["eval_freq"]
    """env steps between evaluations (the main job's 15,000)"""

    def __post_init__(self) -> None:
        check_seed("--seed", self.seed)
        if min(self.env_steps, self.repeats, self.eval_freq) <= 0:
            raise ValueError(f"--env-steps, --repeats and --eval-freq must be positive, got "
                             f"{self.env_steps}, {self.repeats}, {self.eval_freq}")
        if not self.variants:
            raise ValueError("--variants expects one variant or more, got none")


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv)
    with usage_errors_on_one_line():
        args = tyro.cli(MainJobSpeedConfig, args=argv, description=__doc__,
                        prog="python benchmarks/main_job_speed.py")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {machine_line()}; load average {load:.2f} at start")
    print(f"task {args.task}, {args.env_steps} env steps per run (eval every "
          f"{args.eval_freq}, 20 episodes), "
          f"seed {args.seed}, {args.repeats} repeats, variants interleaved: {', '.join(args.variants)}",
          flush=True)
    walls: dict[str, list[float]] = {name: [] for name in args.variants}
    cpus: dict[str, list[float]] = {name: [] for name in args.variants}
    with tempfile.TemporaryDirectory(prefix="main_job_speed_") as tmp:
        for repeat in range(args.repeats):
            for name in args.variants:
                run = run_once(args.task, args.env_steps, args.eval_freq, args.seed,
                               Path(tmp) / f"{name}_{repeat}", VARIANTS[name])
                walls[name].append(run["wall"])
                cpus[name].append(run["cpu"])
                print(f"repeat {repeat} {name:14s} wall {run['wall']:7.1f} s, CPU {run['cpu']:7.1f} s "
                      f"(child processes: evaluation, env {run['eval_cpu']:5.1f} s), final success rate "
                      f"{run['success']:.2f}", flush=True)
    base = statistics.median(walls[args.variants[0]])
    base_cpu = statistics.median(cpus[args.variants[0]])
    for name, values in walls.items():
        median, cpu = statistics.median(values), statistics.median(cpus[name])
        print(f"{name:14s} wall median {median:7.1f} s, ratio to {args.variants[0]} {median / base:.2f}x "
              f"(runs: {', '.join(f'{v:.1f}' for v in values)}); training-process CPU {cpu:.1f} s, "
              f"ratio {cpu / base_cpu:.2f}x")


if __name__ == "__main__":
    run_main(main)
