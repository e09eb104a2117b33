"""Throughput of `coopskill_envs.vector.BatchedParallelEnv` with threads against sequential copies.

In one process and interleaved in repeats (so machine noise hits all alike), for each task:

* **sequential**: ``copies`` plain task instances, ``env.step(actions)`` one after another (and
  ``env.reset()`` when an episode ends), the baseline;
* **batched, 1 thread**: ``BatchedParallelEnv(num_threads=1)``: the same loop behind the batched
  API (shows the cost of the API itself);
* **batched, N threads**: ``BatchedParallelEnv(num_threads=N)``.

Actions are drawn before timing. Prints env steps per second (copies x batched steps / time),
medians over repeats, the ratio of each against the sequential baseline, and the CPU cores the
process got meanwhile (CPU time / wall time): threads need idle cores, and on a machine shared with
other busy processes (Linux's autogroup scheduler shares the CPUs between sessions, not threads)
the threaded way gets no more than its share. The load average is printed before and after.

    python benchmarks/batched_stepping.py [--num-copies 16] [--step-threads 2] [--env-steps 200] [--repeats 5]

``--env-steps`` counts the steps of each copy (batched steps), so a repeat runs
``num-copies x env-steps`` env steps in all.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import sys
import time

import numpy as np
import tyro

import coopskill_envs
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from coopskill_envs.vector import BatchedParallelEnv


def time_sequential(envs, actions: np.ndarray) -> tuple[float, float]:
    """Env steps per second and CPU cores used, stepping the copies one after another."""
    agents = envs[0].possible_agents
    start, cpu = time.perf_counter(), time.process_time()
    for step_actions in actions:
        for env, copy_actions in zip(envs, step_actions):
            env.step(dict(zip(agents, copy_actions)))
            if not env.agents:
                env.reset()
    return _rates(actions, start, cpu)


def time_batched(batch: BatchedParallelEnv, actions: np.ndarray) -> tuple[float, float]:
    """Env steps per second and CPU cores used, stepping the batch."""
    start, cpu = time.perf_counter(), time.process_time()
    for step_actions in actions:
        batch.step(step_actions)
    return _rates(actions, start, cpu)


def _rates(actions: np.ndarray, start: float, cpu: float) -> tuple[float, float]:
    wall = time.perf_counter() - start
    return actions.shape[0] * actions.shape[1] / wall, (time.process_time() - cpu) / wall


def bench_task(name: str, *, copies: int, threads: int, steps: int, rounds: int, max_cycles: int) -> dict:
    module = coopskill_envs.load_env_module(name)
    envs = [module.parallel_env(max_cycles=max_cycles) for _ in range(copies)]
    for c, env in enumerate(envs):
        env.reset(seed=c)
    single = BatchedParallelEnv(name, copies, num_threads=1, max_cycles=max_cycles)
    threaded = BatchedParallelEnv(name, copies, num_threads=threads, max_cycles=max_cycles)
    single.reset(seed=0)
    threaded.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, *single.action_shape)).astype(np.float32)
    time_batched(threaded, actions[: steps // 10])  # warm-up: thread start, caches
    ways = {
        "sequential": lambda: time_sequential(envs, actions),
        "batched, 1 thread": lambda: time_batched(single, actions),
        f"batched, {threads} threads": lambda: time_batched(threaded, actions),
    }
    rates = {way: [] for way in ways}
    cores = {way: [] for way in ways}
    for _ in range(rounds):
        for way, run in ways.items():
            rate, used = run()
            rates[way].append(rate)
            cores[way].append(used)
    single.close()
    threaded.close()
    for env in envs:
        env.close()
    return {
        "name": name,
        "rates": {way: statistics.median(values) for way, values in rates.items()},
        "spread": {way: (min(values), max(values)) for way, values in rates.items()},
        "cores": {way: statistics.median(values) for way, values in cores.items()},
    }


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--steps": "--env-steps", "--threads": "--step-threads"}


@dataclasses.dataclass
class BatchedConfig:
    """What to time, and how often."""

    num_copies: int = 16
    """copies of the task"""
    step_threads: int = 2
    """threads of the batched env"""
    env_steps: int = 200
    """env steps per copy per timed repeat (batched steps)"""
    repeats: int = 5
    """interleaved repeats of each measurement; medians are reported"""
    max_cycles: int = 500
    """episode length, env steps"""
    tasks: list[str] = dataclasses.field(default_factory=coopskill_envs.list_envs)
    """tasks to measure; the default: every registered task"""

    def __post_init__(self) -> None:
        for task in self.tasks:
            coopskill_envs.check_env_name(task)
        for flag, value in (("--num-copies", self.num_copies), ("--step-threads", self.step_threads),
                            ("--env-steps", self.env_steps), ("--repeats", self.repeats),
                            ("--max-cycles", self.max_cycles)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1, got {value}")


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(BatchedConfig, args=argv, description=__doc__,
                        prog="python benchmarks/batched_stepping.py")

    print(
        f"machine: {machine_line()}; copies={args.num_copies} threads={args.step_threads} "
        f"env steps per copy/repeat={args.env_steps} repeats={args.repeats} (medians; min-max in brackets)"
    )
    print("load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    rows = [
        bench_task(name, copies=args.num_copies, threads=args.step_threads, steps=args.env_steps,
                   rounds=args.repeats, max_cycles=args.max_cycles)
        for name in args.tasks
    ]
    print("load average (1, 5, 15 min) after: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    print("| task | way | env steps/s | ratio to sequential | CPU cores used |")
    print("|---|---|---:|---:|---:|")
    for row in rows:
        baseline = row["rates"]["sequential"]
        for way, rate in row["rates"].items():
            low, high = row["spread"][way]
            print(f"| {row['name']} | {way} | {rate:,.0f} [{low:,.0f}-{high:,.0f}] | "
                  f"{rate / baseline:.2f} | {row['cores'][way]:.2f} |")


if __name__ == "__main__":
    run_main(main)
