"""What a checkpoint of `baselines.run` costs: the size of checkpoint.zip and the time to write it.

Usage: ``python benchmarks/checkpoint_cost.py [--method hier_her|flat_her] [--checkpoints 2]``,
or ``python benchmarks/checkpoint_cost.py --recording-overhead`` for what recording the episodes in
progress costs `baselines.flat_marl` (`baselines.run.episodes.VecEpisodeRecorder`): the time per step of
its 8-copy SuperSuit `VecEnv` with and without the recorder, median of 5 alternating repeats of
500 steps, and their ratio.

Trains with the method's default settings (buffer size, networks, ``eval_freq``, the default
checkpoint interval) on two_ant_reach_v0 for ``--checkpoints`` intervals, with no gradient steps
(``learning_starts`` = the budget), so that the run is as fast as collection allows and the
printed ratio (time writing checkpoints / wall time of the run) is an upper bound of what a
learning run pays. The size grows with the filled part of the replay buffer (only the filled
slots are written). Prints one line per checkpoint, the ratio and the machine.
"""

from __future__ import annotations

import dataclasses
import statistics
import tempfile
import time
from pathlib import Path
from typing import Literal

import numpy as np
import tyro

from baselines import flat_her, flat_marl, hier_her
from baselines.run import checkpoints
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


def recording_overhead(*, steps: int = 500, repeats: int = 5) -> None:
    config = flat_marl.FlatMarlConfig(num_copies=8, max_cycles=1000)
    actions = np.random.default_rng(0).uniform(-1, 1, (16, 8)).astype(np.float32)
    times: dict[str, list[float]] = {"recorded": [], "not recorded": []}
    for _ in range(repeats):
        for name in times:
            venv = flat_marl.make_vec_env(config)
            if name == "not recorded":
                venv.venv = venv.venv.venv  # the VecMonitor straight over the SuperSuit env
            venv.seed(0)
            venv.reset()
            start = time.perf_counter()
            for _ in range(steps):
                venv.step(actions)
            times[name].append((time.perf_counter() - start) / steps)
            venv.close()
    medians = {name: statistics.median(values) for name, values in times.items()}
    for name, median in medians.items():
        print(f"{name}: {median * 1e3:.2f} ms per step of 8 copies (median of {repeats} x {steps})")
    print(f"recorded / not recorded: {medians['recorded'] / medians['not recorded']:.3f}")


@dataclasses.dataclass
class CheckpointCostConfig:
    """Which trainer's checkpoints to time, or the recording overhead instead."""

    method: Literal["hier_her", "flat_her"] = "hier_her"
    """the trainer whose checkpoints are timed"""
    checkpoints: int = 2
    """checkpoint intervals to run (each the trainer's default eval_freq)"""
    recording_overhead: bool = False
    """measure flat_marl's episode recording instead"""

    def __post_init__(self) -> None:
        if self.checkpoints < 1:
            raise ValueError(f"--checkpoints must be >= 1, got {self.checkpoints}")


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(CheckpointCostConfig, args=argv, description=__doc__,
                        prog="python benchmarks/checkpoint_cost.py", config=(tyro.conf.FlagCreatePairsOff,))
    if args.recording_overhead:
        recording_overhead()
        print(f"machine: {machine_line()}")
        return
    module, config_class = {"hier_her": (hier_her, hier_her.HierHerConfig),
                            "flat_her": (flat_her, flat_her.FlatHerConfig)}[args.method]
    interval = config_class().in_trainer_steps("eval_freq")
    budget = interval * args.checkpoints + 1  # +1: the last checkpoint falls before the end
    writes: list[tuple[int, float, float]] = []
    original = checkpoints.Checkpointer.save

    def timed_save(self):
        start = time.perf_counter()
        path = original(self)
        writes.append((self.num_timesteps, time.perf_counter() - start, path.stat().st_size / 2**20))
        return path

    checkpoints.Checkpointer.save = timed_save
    with tempfile.TemporaryDirectory() as out:
        unit = config_class().steps_per_trainer_step
        config = config_class(env_steps=budget * unit, learning_starts=budget * unit, eval_episodes=1,
                              progress=False, out=Path(out))
        start = time.perf_counter()
        module.train(config)
        wall = time.perf_counter() - start
    for steps, seconds, mib in writes:
        print(f"{args.method} at {steps} steps (buffer_size {config.buffer_size}): {mib:.1f} MiB "
              f"written in {seconds:.2f} s")
    spent = sum(seconds for _, seconds, _ in writes)
    print(f"checkpoint writes / run wall time: {spent:.2f} s / {wall:.0f} s = {spent / wall:.4f}")
    print(f"machine: {machine_line()}; 1 repeat")


if __name__ == "__main__":
    run_main(main)
