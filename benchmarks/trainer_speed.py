"""Gradient steps per second: our fused METRA update next to Stable-Baselines3's SAC train step.

Both learners get the same widths (two hidden layers of ``--hidden-size``), the same batch size, the
same observation/action sizes (the ant's: 27 and 8) and the same torch thread count, and train
on a replay buffer pre-filled with random transitions (environment stepping is not timed).
Our METRA step updates strictly more than SB3's SAC step: the policy, the twin critics and the
temperature *plus* phi (here also ``--hidden-size`` wide) and the dual variable lambda, with the skill
reward recomputed from phi on every minibatch.

Each learner runs in fp32 and with its gradient steps under bf16 autocast (`primitives.precision`:
SB3's SAC as `baselines.sac.precision.BF16SAC`, ours with ``bf16="on"``), which uses the matrix units
of CPUs with AMX; the machine line says whether this one has them. Beside them, the hierarchy's
SAC learner, `baselines.sac.fused_sac.FusedSAC` (SB3's SAC with its three losses in one graph and one
backward pass; `FusedBF16SAC`: hidden layers in bf16), the same networks as SB3 SAC's.

Usage: ``python benchmarks/trainer_speed.py [--hidden-size 256] [--batch-size 256] [--updates 300]
[--repeats 3] [--threads 1] [--compile] [--bf16 on|auto|off] [--clock wall|cpu]``. ``--bf16 off``
times the fp32 learners only, ``auto`` adds the bf16 ones where the CPU has bf16 units (AMX or
avx512_bf16), ``on`` (the default) everywhere. ``--clock cpu`` times each repeat in
this process's CPU time, which on cores shared with other jobs is the better guide to the rate
on idle ones (with one thread).
Prints one line per learner (the median over repeats) and its ratio to SB3's fp32 SAC, plus the
machine (CPU model, cores, AMX, avx512_bf16), and the **compute ceiling**: the rate of a
``batch x width x width`` fp32 (and bf16) matmul measured in the same run, divided into each
update's multiply-adds (counted from the layer shapes below), i.e. the steps/s each learner would
reach if it did nothing but its matrix products at that rate.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from typing import Literal

import numpy as np
import torch
import tyro

from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from primitives.precision import machine_line, resolve_bf16

OBS, ACT, SKILL_DIM = 27, 8, 2
OURS = "ours METRA (SAC + phi + lambda)"
FUSED = "hierarchy's SAC, fused (baselines.sac.fused_sac)"


def sb3_sac(width: int, batch: int, bf16: bool = False, fused: bool = False):
    """An SB3 SAC (bf16: `BF16SAC`; fused: `FusedSAC`, `FusedBF16SAC`) on a stand-in env with a
    full replay buffer; returns ``step(n)``."""
    import gymnasium
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure

    from baselines.sac.fused_sac import FusedBF16SAC, FusedSAC
    from baselines.sac.precision import BF16SAC

    class _Env(gymnasium.Env):
        observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
        action_space = gymnasium.spaces.Box(-1.0, 1.0, (ACT,), np.float32)

        def reset(self, *, seed=None, options=None):
            return np.zeros(OBS, np.float32), {}

        def step(self, action):
            return np.zeros(OBS, np.float32), 0.0, False, False, {}

    cls = (FusedBF16SAC if bf16 else FusedSAC) if fused else (BF16SAC if bf16 else SAC)
    model = cls(
                "MlpPolicy", _Env(), batch_size=batch, buffer_size=20_000, learning_starts=0,
                policy_kwargs={"net_arch": [width, width]}, device="cpu", seed=0)
    model.set_logger(configure(None, []))
    model._current_progress_remaining = 1.0
    rng = np.random.default_rng(0)
    buffer = model.replay_buffer
    buffer.observations[:] = rng.standard_normal(buffer.observations.shape)
    buffer.next_observations[:] = rng.standard_normal(buffer.next_observations.shape)
    buffer.actions[:] = rng.uniform(-1, 1, buffer.actions.shape)
    buffer.rewards[:] = rng.standard_normal(buffer.rewards.shape)
    buffer.full, buffer.pos = True, 0
    return lambda steps: model.train(gradient_steps=steps, batch_size=batch)


def ours(width: int, batch: int, algo: str = "metra", compile: bool = False, bf16: bool = False):
    """Our SkillAgent with every network ``width`` wide; returns ``step(n)``."""
    from primitives.agent import SkillAgent
    from primitives.config import TrainConfig
    from primitives.replay import ReplayBuffer

    cfg = TrainConfig(algo=algo, hidden_size=width, skill_hidden_size=width, batch_size=batch,
                      compile=compile, bf16="on" if bf16 else "off", device="cpu")
    generator = torch.Generator().manual_seed(0)
    agent = SkillAgent(cfg, obs_size=OBS, action_size=ACT, skill_input_size=2, generator=generator)
    sizes = {"obs": OBS, "action": ACT, "next_obs": OBS, "skill_input": 2,
             "next_skill_input": 2, "z": SKILL_DIM, "done": 1}
    replay = ReplayBuffer(20_000, sizes)
    rows = torch.randn(20_000, sum(sizes.values()), generator=generator)
    rows[:, -1] = 0.0  # done
    replay.add(rows)

    def step(steps: int) -> None:
        for _ in range(steps):
            agent.update(replay.sample(batch, generator))

    return step


def mlp_macs(inputs: int, width: int, outputs: int) -> int:
    """Multiply-adds of one sample through a two-hidden-layer MLP."""
    return inputs * width + width * width + width * outputs


def update_macs(width: int, batch: int, with_phi: bool) -> int:
    """Multiply-adds of one SAC (+ METRA phi) update; a backward pass counted as two forwards."""
    policy = mlp_macs(OBS + SKILL_DIM, width, 2 * ACT)
    critic = mlp_macs(OBS + SKILL_DIM + ACT, width, 1)
    per_sample = (
        policy            # next action at s' (no gradient)
        + 2 * critic      # twin target critics at (s', a')
        + 2 * 3 * critic  # twin critics at (s, a), forward and backward
        + 3 * policy      # new action at s, forward and backward
        + 2 * 2 * critic  # twin critics at (s, new a): forward, backward to the action only
    )
    if with_phi:
        per_sample += 2 * 3 * mlp_macs(2, width, SKILL_DIM)  # phi(s), phi(s'), with backward
    return batch * per_sample


def matmul_rate(width: int, batch: int, seconds: float = 1.0, dtype: torch.dtype = torch.float32,
                clock=time.perf_counter) -> float:
    """Multiply-adds per second (by ``clock``) of a (batch x width) @ (width x width) matmul in ``dtype``."""
    a, b = torch.randn(batch, width, dtype=dtype), torch.randn(width, width, dtype=dtype)
    out = torch.empty(batch, width, dtype=dtype)
    for _ in range(20):
        torch.mm(a, b, out=out)
    n, start = 0, clock()
    while clock() - start < seconds:
        for _ in range(50):
            torch.mm(a, b, out=out)
        n += 50
    return n * batch * width * width / (clock() - start)


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--width": "--hidden-size", "--steps": "--updates"}


@dataclasses.dataclass
class TrainerSpeedConfig:
    """The learners' sizes and how long to time them."""

    hidden_size: int = 256
    """hidden width of every network (two hidden layers), units"""
    batch_size: int = 256
    """minibatch size, transitions"""
    updates: int = 300
    """gradient steps per repeat"""
    repeats: int = 3
    """timed repeats, interleaved (median reported)"""
    threads: int = 1
    """torch threads for all learners"""
    compile: bool = False
    """also time ours with torch.compile (compiling takes about a minute)"""
    bf16: Literal["on", "auto", "off"] = "on"
    """also time the learners under bf16 autocast: on; auto: where the CPU has AMX or avx512_bf16;
    off: fp32 only"""
    clock: Literal["wall", "cpu"] = "wall"
    """time repeats by the wall clock or by this process's CPU time"""

    def __post_init__(self) -> None:
        for flag, value in (("--hidden-size", self.hidden_size), ("--batch-size", self.batch_size),
                            ("--updates", self.updates), ("--repeats", self.repeats),
                            ("--threads", self.threads)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1, got {value}")


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(TrainerSpeedConfig, args=argv, description=__doc__,
                        prog="python benchmarks/trainer_speed.py", config=(tyro.conf.FlagCreatePairsOff,))
    width, with_bf16 = args.hidden_size, resolve_bf16(args.bf16)
    torch.set_num_threads(args.threads)
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    print(f"machine: {machine_line()}; {args.threads} threads; width {width}x2, batch "
          f"{args.batch_size}, {args.updates} gradient steps x {args.repeats} repeats (median), interleaved, "
          f"{args.clock} clock")
    learners = {"SB3 SAC": sb3_sac(width, args.batch_size), OURS: ours(width, args.batch_size)}
    learners[FUSED] = sb3_sac(width, args.batch_size, fused=True)
    if with_bf16:
        learners["SB3 SAC bf16"] = sb3_sac(width, args.batch_size, bf16=True)
        learners[FUSED + " bf16"] = sb3_sac(width, args.batch_size, bf16=True, fused=True)
        learners[OURS + " bf16"] = ours(width, args.batch_size, bf16=True)
    if args.compile:
        learners[OURS + " compiled"] = ours(width, args.batch_size, compile=True)
        if with_bf16:
            learners[OURS + " compiled bf16"] = ours(width, args.batch_size, compile=True, bf16=True)
    results = {name: [] for name in learners}
    # Interleave repeats so that load from other processes hits both learners alike.
    for step in learners.values():
        step(20)  # warm-up: allocator, lazy init, compilation
    for _ in range(args.repeats):
        for name, step in learners.items():
            start = clock()
            step(args.updates)
            results[name].append(args.updates / (clock() - start))
    medians = {name: statistics.median(r) for name, r in results.items()}
    for name, r in results.items():
        print(f"{name:47s} {medians[name]:8.1f} steps/s   (repeats: "
              f"{', '.join(f'{x:.1f}' for x in r)})")
    base = medians["SB3 SAC"]
    for name in learners:
        if name != "SB3 SAC":
            print(f"ratio {name} / SB3 SAC (fp32): {medians[name] / base:.2f}x")
    precisions = {"fp32": torch.float32, **({"bf16": torch.bfloat16} if with_bf16 else {})}
    for precision, dtype in precisions.items():
        rate = matmul_rate(width, args.batch_size, dtype=dtype, clock=clock)
        print(f"matmul {args.batch_size}x{width}x{width} {precision}: {2 * rate / 1e9:.1f} GFLOP/s")
        for name, with_phi in (("SB3 SAC", False), (FUSED, False), (OURS, True)):
            learner = name if precision == "fp32" else f"{name} bf16"
            macs = update_macs(width, args.batch_size, with_phi)
            ceiling = rate / macs
            print(f"compute ceiling {learner:47s} {ceiling:8.1f} steps/s ({2 * macs / 1e9:.2f} GFLOP "
                  f"per update; {ceiling / base:.2f}x SB3's measured fp32 rate; measured "
                  f"{medians[learner] / ceiling:.0%} of it)")


if __name__ == "__main__":
    run_main(main)
