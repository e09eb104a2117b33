"""What a checkpoint of `baselines.run` costs: the size of checkpoint.zip and the time to write it.

Usage: ``python benchmarks/checkpoint_cost.py [--method hier_her|flat_her] [--checkpoints 2]``.
Trains with the method's default settings (buffer size, networks, ``eval_freq``, the default
checkpoint interval) on two_ant_reach_v0 for ``--checkpoints`` intervals, with no gradient steps
(``learning_starts`` = the budget), so that the run is as fast as collection allows and the
printed ratio (time writing checkpoints / wall time of the run) is an upper bound of what a
learning run pays. The size grows with the filled part of the replay buffer (only the filled
slots are written). Prints one line per checkpoint, the ratio and the machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

from baselines import flat_her, hier_her, run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--method", choices=("hier_her", "flat_her"), default="hier_her")
    parser.add_argument("--checkpoints", type=int, default=2, help="checkpoint intervals to run")
    args = parser.parse_args()
    module, config_class = {"hier_her": (hier_her, hier_her.HierHerConfig),
                            "flat_her": (flat_her, flat_her.FlatHerConfig)}[args.method]
    interval = config_class().eval_freq
    budget = interval * args.checkpoints + 1  # +1: the last checkpoint falls before the end
    writes: list[tuple[int, float, float]] = []
    original = run.Checkpointer.save

    def timed_save(self):
        start = time.perf_counter()
        path = original(self)
        writes.append((self.num_timesteps, time.perf_counter() - start, path.stat().st_size / 2**20))
        return path

    run.Checkpointer.save = timed_save
    with tempfile.TemporaryDirectory() as out:
        config = config_class(timesteps=budget, learning_starts=budget, eval_episodes=1, progress_bar=False,
                              out=Path(out))
        start = time.perf_counter()
        module.train(config)
        wall = time.perf_counter() - start
    for steps, seconds, mib in writes:
        print(f"{args.method} at {steps} steps (buffer_size {config.buffer_size}): {mib:.1f} MiB "
              f"written in {seconds:.2f} s")
    spent = sum(seconds for _, seconds, _ in writes)
    print(f"checkpoint writes / run wall time: {spent:.2f} s / {wall:.0f} s = {spent / wall:.4f}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, 1 repeat")


if __name__ == "__main__":
    main()
