"""Env steps per second of every task against raw `mj_step` of the same compiled model.

For each task (and for Gymnasium's ``Ant-v5`` as a peer) this measures, in the same process:

* **env**: ``env.step(actions)`` with pre-drawn uniform random actions (drawing is not timed);
* **lean**: ``env.step_rows(rows)``, the same actions as one array per step, with the infos built
  once every ``--skill-interval`` steps (``env.infos()``), as the baselines' goal envs step a task
  (a second instance of the env);
* **raw**: the same control inputs written straight into an `MjData` of the *same* compiled model
  (``ctrl`` and, for mocap-driven arms, ``mocap_pos``/``mocap_quat``, as the robots'
  ``apply_action`` would write them), then ``mujoco.mj_step(model, data, nstep=frame_skip)``, from
  copies of the env's own states (recorded from its seeded reset), so that both simulate the same
  states.

The three loops take turns on the same steps, ``--chunk`` env steps at a time (their order
rotating from chunk to chunk), so that a slow spell of a shared VM lands on all of them alike; a
repeat is one pass over the ``--env-steps`` steps from the seeded reset. It prints the median
steps/s of each and the ratios env / raw and lean / raw: the median over the repeats of each
repeat's own ratio. Episodes are made long enough (``max_cycles``) that resets are not part of the
timing; resets are timed separately.

    python benchmarks/env_throughput.py [--env-steps 2000] [--repeats 5] [--tasks two_ant_reach_v0 ...]
        [--pieces]

With ``--pieces`` it also times each piece of ``env.step`` (the action check, the robots'
writers, the physics, the bookkeeping with success, the observations, the result dicts, the
infos) one after the other inside the step's own loop, against the physics of that loop.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from collections.abc import Callable

import gymnasium
import mujoco
import numpy as np
import tyro

import coopskill_envs
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


def _random_action_bank(spaces: dict, steps: int, rng: np.random.Generator) -> list[dict]:
    return [
        {a: rng.uniform(s.low, s.high).astype(s.dtype) for a, s in spaces.items()} for _ in range(steps)
    ]


def time_env(env, bank: list[dict]) -> float:
    """Seconds of ``env.step`` over ``bank``, going on from the env's state (a reset when an
    episode ends)."""
    start = time.perf_counter()
    for actions in bank:
        env.step(actions)
        if not env.agents:
            env.reset()
    return time.perf_counter() - start


def time_lean(env, rows: list[np.ndarray], interval: int) -> float:
    """Seconds of ``env.step_rows`` over ``rows``, with ``env.infos()`` every ``interval`` steps."""
    start = time.perf_counter()
    for t, actions in enumerate(rows, start=1):
        env.step_rows(actions)
        if t % interval == 0:
            env.infos()
        if not env.agents:
            env.reset()
    return time.perf_counter() - start


def time_raw(model: mujoco.MjModel, frame_skip: int, data: mujoco.MjData, controls: np.ndarray,
             mocap_pos: np.ndarray | None = None, mocap_quat: np.ndarray | None = None) -> float:
    """Seconds of raw physics of ``controls`` (and mocap targets) from ``data``'s state."""
    has_mocap = mocap_pos is not None and model.nmocap > 0
    start = time.perf_counter()
    for t, u in enumerate(controls):
        data.ctrl[:] = u
        if has_mocap:
            data.mocap_pos[:] = mocap_pos[t]
            data.mocap_quat[:] = mocap_quat[t]
        mujoco.mj_step(model, data, nstep=frame_skip)
    return time.perf_counter() - start


def time_reset(env, repeats: int) -> float:
    start = time.perf_counter()
    for seed in range(repeats):
        env.reset(seed=seed)
    return repeats / (time.perf_counter() - start)


def interleaved_seconds(loops: dict[str, Callable[[int, int], float]], steps: int, chunk: int,
                        rounds: int, begin: Callable[[], None]) -> dict[str, list[float]]:
    """Each loop's seconds over all ``steps`` in every round, its steps run in chunks of
    ``chunk`` that alternate with the other loops' chunks of the same steps (the order rotating
    from chunk to chunk): a slow spell of a shared VM then lands on every loop alike, and each
    round's ratios (`_row`) compare like with like. ``begin`` (untimed) starts every round, and
    ``loops[name](a, b)`` times steps ``a`` to ``b``, going on from where its chunk before ended."""
    seconds = {name: [] for name in loops}
    names = list(loops)
    for _ in range(rounds):
        begin()
        total = dict.fromkeys(names, 0.0)
        for k, a in enumerate(range(0, steps, chunk)):
            b = min(a + chunk, steps)
            for name in names[k % len(names):] + names[: k % len(names)]:
                total[name] += loops[name](a, b)
        for name in names:
            seconds[name].append(total[name])
    return seconds


def _snapshots(model: mujoco.MjModel, data: mujoco.MjData, starts: range,
               advance: Callable[[mujoco.MjData, int], None]) -> dict[int, mujoco.MjData]:
    """Copies of ``data`` at each of ``starts`` as ``advance(data, t)`` steps it on: the states
    from which the raw loop times each chunk, so that it simulates the env's states."""
    snapshots, t = {}, 0
    for a in starts:
        while t < a:
            advance(data, t)
            t += 1
        snapshots[a] = mujoco.MjData(model)
        mujoco.mj_copyData(snapshots[a], model, data)
    return snapshots


def bench_task(name: str, steps: int, rounds: int, interval: int, chunk: int) -> dict:
    module = coopskill_envs.load_env_module(name)
    env, lean_env = module.parallel_env(max_cycles=10**9), module.parallel_env(max_cycles=10**9)
    env.reset(seed=0)
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    bank = _random_action_bank(spaces, steps, np.random.default_rng(0))
    # Record what the robots write for each action (ctrl, mocap targets) by replaying the actions
    # on a copy of the env's data, so the raw loop feeds the physics the same inputs.
    model = env.model
    controls = np.zeros((steps, model.nu))
    mocap_pos = np.zeros((steps, model.nmocap, 3))
    mocap_quat = np.zeros((steps, model.nmocap, 4))
    recording = mujoco.MjData(model)
    mujoco.mj_copyData(recording, model, env.data)
    for t, actions in enumerate(bank):
        for robot in env.robots:
            robot.apply_action(recording, np.asarray(actions[robot.name], np.float64))
        controls[t], mocap_pos[t], mocap_quat[t] = recording.ctrl, recording.mocap_pos, recording.mocap_quat
        mujoco.mj_step(model, recording, nstep=env.frame_skip)
    mujoco.mj_copyData(recording, model, env.data)

    def advance(data: mujoco.MjData, t: int) -> None:
        data.ctrl[:], data.mocap_pos[:], data.mocap_quat[:] = controls[t], mocap_pos[t], mocap_quat[t]
        mujoco.mj_step(model, data, nstep=env.frame_skip)

    snapshots = _snapshots(model, recording, range(0, steps, chunk), advance)
    rows = [np.stack([actions[agent] for agent in env.possible_agents]) for actions in bank]
    raw = mujoco.MjData(model)

    def raw_chunk(a: int, b: int) -> float:
        mujoco.mj_copyData(raw, model, snapshots[a])
        return time_raw(model, env.frame_skip, raw, controls[a:b], mocap_pos[a:b], mocap_quat[a:b])

    def begin() -> None:
        env.reset(seed=0)
        lean_env.reset(seed=0)

    loops = {
        "env": lambda a, b: time_env(env, bank[a:b]),
        "lean": lambda a, b: time_lean(lean_env, rows[a:b], interval),
        "raw": raw_chunk,
    }
    interleaved_seconds(loops, steps // 10, chunk, 1, begin)  # warm-up
    seconds = interleaved_seconds(loops, steps, chunk, rounds, begin)
    resets = time_reset(env, 50)
    env.close()
    lean_env.close()
    rates = {name: [steps / s for s in values] for name, values in seconds.items()}
    return _row(name, rates["env"], rates["raw"], resets, rates["lean"])


#: The pieces of `MultiRobotEnv.step` that `step_pieces` times, in the order it runs them.
STEP_PIECES = ("action check", "robots' writers", "physics", "bookkeeping and success", "observations",
               "result dicts", "infos")


def step_pieces(env, bank: list[dict]) -> dict[str, float]:
    """Seconds of each piece of ``env.step`` over ``bank``, timed one after the other in the
    step's own loop (so each runs in the state the real loop leaves it: right after the physics
    for the pieces after it, where the interpreter's code and data have left the caches), by
    calling the phases `step` is made of (`MultiRobotEnv`'s stepping protocol and its parts)."""
    clock, total = time.perf_counter, dict.fromkeys(STEP_PIECES, 0.0)
    agents = env.possible_agents
    for actions in bank:
        t0 = clock()
        env._validate_actions(actions)
        t1 = clock()
        env._write_actions(env.data, env._action_buffer)
        t2 = clock()
        env.step_physics()
        t3 = clock()
        success, terminated, truncated = env._finish_step()
        t4 = clock()
        env._observations()
        t5 = clock()
        (dict.fromkeys(agents, 1.0 if success else 0.0), dict.fromkeys(agents, terminated),
         dict.fromkeys(agents, truncated))
        t6 = clock()
        env._infos()
        t7 = clock()
        times = (t0, t1, t2, t3, t4, t5, t6, t7)
        for piece, start, end in zip(STEP_PIECES, times, times[1:]):
            total[piece] += end - start
        if not env.agents:
            env.reset()
    return total


def print_step_pieces(name: str, steps: int, rounds: int) -> None:
    """`step_pieces` of a task (median over ``rounds``), each against the physics in the same loop."""
    env = coopskill_envs.load_env_module(name).parallel_env(max_cycles=10**9)
    env.reset(seed=0)
    spaces = {a: env.action_space(a) for a in env.possible_agents}
    bank = _random_action_bank(spaces, steps, np.random.default_rng(0))
    runs = []
    for _ in range(rounds):
        env.reset(seed=0)
        runs.append(step_pieces(env, bank))
    env.close()
    median = {piece: statistics.median(run[piece] for run in runs) / steps for piece in STEP_PIECES}
    python = sum(median.values()) - median["physics"]
    print(f"\n{name}: us per env step, timed inside the step's own loop (median of {rounds})")
    print("| piece | us per step | ratio to the physics |")
    print("|---|---:|---:|")
    for piece in STEP_PIECES:
        print(f"| {piece} | {1e6 * median[piece]:.2f} | {median[piece] / median['physics']:.4f} |")
    print(f"| all but the physics | {1e6 * python:.2f} | {python / median['physics']:.4f} |")


def bench_gymnasium_ant(steps: int, rounds: int, chunk: int) -> dict:
    env = gymnasium.make("Ant-v5").unwrapped
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, env.action_space.shape[0])).astype(np.float32)
    raw_actions = actions.astype(np.float64)
    env.reset(seed=0)
    recording = mujoco.MjData(env.model)
    mujoco.mj_copyData(recording, env.model, env.data)

    def advance(data: mujoco.MjData, t: int) -> None:
        data.ctrl[:] = raw_actions[t]
        mujoco.mj_step(env.model, data, nstep=env.frame_skip)

    snapshots = _snapshots(env.model, recording, range(0, steps, chunk), advance)
    raw = mujoco.MjData(env.model)

    def gym_chunk(a: int, b: int) -> float:
        start = time.perf_counter()
        for action in actions[a:b]:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return time.perf_counter() - start

    def raw_chunk(a: int, b: int) -> float:
        mujoco.mj_copyData(raw, env.model, snapshots[a])
        return time_raw(env.model, env.frame_skip, raw, raw_actions[a:b])

    seconds = interleaved_seconds({"env": gym_chunk, "raw": raw_chunk}, steps, chunk, rounds,
                                  lambda: env.reset(seed=0))
    start = time.perf_counter()
    for seed in range(50):
        env.reset(seed=seed)
    resets = 50 / (time.perf_counter() - start)
    env.close()
    return _row("gymnasium Ant-v5 (peer)", [steps / s for s in seconds["env"]],
                [steps / s for s in seconds["raw"]], resets)


def _row(name, env_rates, raw_rates, resets, lean_rates=None) -> dict:
    """Median rates, and the median over rounds of each round's ratio to its own raw rate."""
    def ratio(rates):
        return statistics.median(a / b for a, b in zip(rates, raw_rates))

    return {"name": name, "env": statistics.median(env_rates), "raw": statistics.median(raw_rates),
            "ratio": ratio(env_rates), "resets": resets,
            "lean": statistics.median(lean_rates) if lean_rates else None,
            "lean_ratio": ratio(lean_rates) if lean_rates else None}


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--steps": "--env-steps"}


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
    chunk: int = 100
    """env steps each loop runs before the next loop's turn on the same steps (the interleaving)"""
    pieces: bool = False
    """also time each piece of env.step inside its own loop (`step_pieces`), per task"""

    def __post_init__(self) -> None:
        for task in self.tasks:
            coopskill_envs.check_env_name(task)
        if min(self.env_steps, self.repeats, self.skill_interval, self.chunk) < 1:
            raise ValueError(f"--env-steps (env steps), --repeats, --skill-interval and --chunk (env steps) "
                             f"must be >= 1, got {self.env_steps}, {self.repeats}, {self.skill_interval}, "
                             f"{self.chunk}")


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(ThroughputConfig, args=argv, description=__doc__,
                        prog="python benchmarks/env_throughput.py")

    print(
        f"machine: {machine_line()}; "
        f"env steps/repeat={args.env_steps} repeats={args.repeats} chunk={args.chunk} (medians)"
    )
    rows = [bench_task(name, args.env_steps, args.repeats, args.skill_interval, args.chunk)
            for name in args.tasks]
    if args.peer:
        rows.append(bench_gymnasium_ant(args.env_steps, args.repeats, args.chunk))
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
    if args.pieces:
        for name in args.tasks:
            print_step_pieces(name, args.env_steps, args.repeats)


if __name__ == "__main__":
    run_main(main)
