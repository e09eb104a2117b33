"""Throughput of `coopskill_envs.vector.BatchedParallelEnv` with threads against sequential copies.

In one process and interleaved in rounds (so machine noise hits all alike), for each task:

* **sequential**: ``copies`` plain task instances, ``env.step(actions)`` one after another (and
  ``env.reset()`` when an episode ends), the baseline;
* **batched, 1 thread**: ``BatchedParallelEnv(num_threads=1)``: the same loop behind the batched
  API (shows the cost of the API itself);
* **batched, N threads**: ``BatchedParallelEnv(num_threads=N)``.

Actions are drawn before timing. Prints env steps per second (copies x batched steps / time),
medians over rounds, the ratio of each against the sequential baseline, and the CPU cores the
process got meanwhile (CPU time / wall time): threads need idle cores, and on a machine shared with
other busy processes (Linux's autogroup scheduler shares the CPUs between sessions, not threads)
the threaded way gets no more than its share. The load average is printed before and after.

    python benchmarks/batched_stepping.py [--copies 16] [--threads 2] [--steps 200] [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import coopskill_envs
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


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--copies", type=int, default=16, help="copies of the task")
    parser.add_argument("--threads", type=int, default=2, help="threads of the batched env")
    parser.add_argument("--steps", type=int, default=200, help="batched steps per timed round")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds; medians are reported")
    parser.add_argument("--max-cycles", type=int, default=500, help="episode length, env steps")
    parser.add_argument("--envs", nargs="*", default=coopskill_envs.list_envs(), help="tasks to measure")
    args = parser.parse_args()

    print(
        f"machine: {machine_line()}; copies={args.copies} threads={args.threads} "
        f"steps/round={args.steps} rounds={args.rounds} (medians; min-max in brackets)"
    )
    print("load average (1, 5, 15 min) before: " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    rows = [
        bench_task(name, copies=args.copies, threads=args.threads, steps=args.steps,
                   rounds=args.rounds, max_cycles=args.max_cycles)
        for name in args.envs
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
    main()
