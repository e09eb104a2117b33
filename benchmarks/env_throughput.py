"""Env steps per second of every task against raw `mj_step` of the same compiled model.

For each task (and for Gymnasium's ``Ant-v5`` as a peer) this measures, in the same process and
interleaved in rounds so machine noise hits both alike:

* **env**: ``env.step(actions)`` with pre-drawn uniform random actions (drawing is not timed);
* **lean**: ``env.step_rows(rows)``, the same actions as one array per step, with the infos built
  once every ``--skill-interval`` steps (``env.infos()``), as the baselines' goal envs step a task;
* **raw**: the same control inputs written straight into a copy of the env's state after its
  seeded reset (so both loops simulate the same states), in an `MjData` of the *same*
  compiled model (``ctrl`` and, for mocap-driven arms, ``mocap_pos``/``mocap_quat``, as the
  robots' ``apply_action`` would write them), then ``mujoco.mj_step(model, data, nstep=frame_skip)``.

and prints the median steps/s of each and their ratio (env / raw). Episodes are made long enough
(``max_cycles``) that resets are not part of the timing; resets are timed separately.

    python benchmarks/env_throughput.py [--env-steps 2000] [--repeats 5] [--tasks two_ant_reach_v0 ...]
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time

import gymnasium
import mujoco
import numpy as np
import tyro

import coopskill_envs
from coopskill_envs.core.cli import rename_deprecated_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


def _random_action_bank(spaces: dict, steps: int, rng: np.random.Generator) -> list[dict]:
    return [
        {a: rng.uniform(s.low, s.high).astype(s.dtype) for a, s in spaces.items()} for _ in range(steps)
    ]


def time_env(env, bank: list[dict]) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for actions in bank:
        env.step(actions)
        if not env.agents:
            env.reset()
    return len(bank) / (time.perf_counter() - start)


def time_lean(env, rows: list[np.ndarray], interval: int) -> float:
    env.reset(seed=0)
    start = time.perf_counter()
    for t, actions in enumerate(rows):
        env.step_rows(actions)
        if (t + 1) % interval == 0:
            env.infos()
        if not env.agents:
            env.reset()
    return len(rows) / (time.perf_counter() - start)


def time_raw(model: mujoco.MjModel, frame_skip: int, controls: np.ndarray,
             mocap_pos: np.ndarray | None = None, mocap_quat: np.ndarray | None = None,
             start: mujoco.MjData | None = None) -> float:
    """Raw physics of ``controls`` from ``start`` (the env's state after its seeded reset, so that
    both loops simulate the same states), or from the model's initial state."""
    data = mujoco.MjData(model)
    if start is None:
        mujoco.mj_forward(model, data)
    else:
        mujoco.mj_copyData(data, model, start)
    has_mocap = mocap_pos is not None and model.nmocap > 0
    start = time.perf_counter()
    for t, u in enumerate(controls):
        data.ctrl[:] = u
        if has_mocap:
            data.mocap_pos[:] = mocap_pos[t]
            data.mocap_quat[:] = mocap_quat[t]
        mujoco.mj_step(model, data, nstep=frame_skip)
    return len(controls) / (time.perf_counter() - start)


def time_reset(env, repeats: int) -> float:
    start = time.perf_counter()
    for seed in range(repeats):
        env.reset(seed=seed)
    return repeats / (time.perf_counter() - start)


def bench_task(name: str, steps: int, rounds: int, interval: int) -> dict:
    module = coopskill_envs.load_env_module(name)
    env = module.parallel_env(max_cycles=10**9)
    env.reset(seed=0)
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    bank = _random_action_bank(spaces, steps, np.random.default_rng(0))
    # Record what the robots write for each action (ctrl, mocap targets) by replaying the actions
    # on a copy of the env's data, so the raw loop feeds the physics the same inputs.
    controls = np.zeros((steps, env.model.nu))
    mocap_pos = np.zeros((steps, env.model.nmocap, 3))
    mocap_quat = np.zeros((steps, env.model.nmocap, 4))
    start = mujoco.MjData(env.model)
    mujoco.mj_copyData(start, env.model, env.data)
    data = mujoco.MjData(env.model)
    mujoco.mj_copyData(data, env.model, env.data)
    for t, actions in enumerate(bank):
        for robot in env.robots:
            robot.apply_action(data, np.asarray(actions[robot.name], np.float64))
        controls[t], mocap_pos[t], mocap_quat[t] = data.ctrl, data.mocap_pos, data.mocap_quat
        mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    rows = [np.stack([actions[agent] for agent in env.possible_agents]) for actions in bank]
    env_rates, lean_rates, raw_rates = [], [], []
    time_env(env, bank[: steps // 10])  # warm-up
    for _ in range(rounds):
        env_rates.append(time_env(env, bank))
        lean_rates.append(time_lean(env, rows, interval))
        raw_rates.append(time_raw(env.model, env.frame_skip, controls, mocap_pos, mocap_quat, start))
    resets = time_reset(env, 50)
    env.close()
    return _row(name, env_rates, raw_rates, resets, lean_rates)


def bench_gymnasium_ant(steps: int, rounds: int) -> dict:
    env = gymnasium.make("Ant-v5").unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, env.action_space.shape[0])).astype(np.float32)

    def time_gym() -> float:
        env.reset(seed=0)
        start = time.perf_counter()
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return steps / (time.perf_counter() - start)

    env_rates, raw_rates = [], []
    for _ in range(rounds):
        env_rates.append(time_gym())
        raw_rates.append(time_raw(env.model, env.frame_skip, actions.astype(np.float64)))
    start = time.perf_counter()
    for seed in range(50):
        env.reset(seed=seed)
    resets = 50 / (time.perf_counter() - start)
    env.close()
    return _row("gymnasium Ant-v5 (peer)", env_rates, raw_rates, resets)


def _row(name, env_rates, raw_rates, resets, lean_rates=None) -> dict:
    env_rate, raw_rate = statistics.median(env_rates), statistics.median(raw_rates)
    lean_rate = statistics.median(lean_rates) if lean_rates else None
    return {"name": name, "env": env_rate, "raw": raw_rate, "ratio": env_rate / raw_rate, "resets": resets,
            "lean": lean_rate, "lean_ratio": None if lean_rate is None else lean_rate / raw_rate}


#: The flags renamed to the shared vocabulary (docs/index.md), old -> new, kept for one version.
RENAMED_FLAGS = {"--steps": "--env-steps", "--rounds": "--repeats", "--envs": "--tasks"}


@dataclasses.dataclass
class ThroughputConfig:
    """What to time, and how often."""

    env_steps: int = 2000
    """env steps per timed repeat, per task"""
    repeats: int = 5
    """interleaved repeats of each measurement; medians are reported"""
    tasks: list[str] = dataclasses.field(default_factory=coopskill_envs.list_envs)
    """tasks to measure; the default: every registered task"""
    peer: bool = True
    """also time Gymnasium's Ant-v5 (--no-peer: skip it)"""
    skill_interval: int = 10
    """env steps between the lean loop's info builds (the hierarchy's default skill interval)"""

    def __post_init__(self) -> None:
        for task in self.tasks:
            coopskill_envs.check_env_name(task)
        if self.env_steps < 1 or self.repeats < 1 or self.skill_interval < 1:
            raise ValueError(f"--env-steps (env steps), --repeats and --skill-interval must be >= 1, got "
                             f"{self.env_steps}, {self.repeats}, {self.skill_interval}")


def main(argv: list[str] | None = None) -> None:
    argv = rename_deprecated_flags(sys.argv[1:] if argv is None else argv, RENAMED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(ThroughputConfig, args=argv, description=__doc__,
                        prog="python benchmarks/env_throughput.py")

    print(
        f"machine: {machine_line()}; "
        f"env steps/repeat={args.env_steps} repeats={args.repeats} (medians)"
    )
    rows = [bench_task(name, args.env_steps, args.repeats, args.skill_interval) for name in args.tasks]
    if args.peer:
        rows.append(bench_gymnasium_ant(args.env_steps, args.repeats))
    print("| env | env steps/s | lean steps/s | raw mj_step steps/s | ratio env/raw | ratio lean/raw | "
          "resets/s |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for row in rows:
        lean = "-" if row["lean"] is None else f"{row['lean']:,.0f}"
        lean_ratio = "-" if row["lean_ratio"] is None else f"{row['lean_ratio']:.3f}"
        print(
            f"| {row['name']} | {row['env']:,.0f} | {lean} | {row['raw']:,.0f} | {row['ratio']:.3f} | "
            f"{lean_ratio} | {row['resets']:,.0f} |"
        )


if __name__ == "__main__":
    run_main(main)
