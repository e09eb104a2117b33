"""Can two Jaco arms lift and carry the bar, can one alone, and do policies that look at nothing?

All on ``baselines.run.evaluation.eval_seeds(episodes)``, the task run with termination off so
that one episode gives the success **once** (at some step: where the task ends it by default) and
**at the end** (its last step). The arms act only through ``env.step`` actions (their own
actuators); the carrier (:class:`coopskill_envs.scripted.BarCarrier`) reads the bar's and the
goal's pose (simulator access).

``--run`` picks what is measured:

* ``pair``: both arms carry the bar, each holding its own end (``--action-scale S`` multiplies
  every action: 0.6 is the hierarchy's margin);
* ``lone``: each arm alone, the other inert (zero actions), holding the bar at its own end or at
  the bar's centre, each with ``--lone-budget`` times the pair's episode length and retrying the
  whole plan whenever the bar is put down off its goal;
* ``floors``: zero actions; uniform random actions (seeded by the episode); constant actions (each
  of x, z in {-1, 0, 1} with y 0, yaw 0 and the fingers closing or opening, both arms: 18
  policies); and open-loop schedules: the pair's own action sequences from five seeds outside the
  evaluation ones (0-4), replayed step for step without looking;
* ``strength``: what one arm holds up through its torque limits: its hand held at a point (base
  frame) by the zero action's gravity feed-forward and the closed loop, a downward force on the
  hand raised in 5 N steps; the largest force under which the grip site stays within 1 cm of the
  point for 2 s (the bar's weight is its mass times 9.81 m/s^2).

    python experiments/jaco_bar_planner.py --run pair [--action-scale 0.6] [--episodes 20]
    python experiments/jaco_bar_planner.py --run lone [--lone-budget 4]
    python experiments/jaco_bar_planner.py --run floors
    python experiments/jaco_bar_planner.py --run strength
    ... [--task-kwargs "{'bar_friction': 1.0}"]   (any run: task arguments other than the defaults)

Prints one row per measurement (the tables of the env card) and the machine line.
"""

from __future__ import annotations

import ast
import dataclasses
import itertools
import sys
import time
from pathlib import Path
from typing import Literal

import numpy as np
import tyro

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from baselines.run.evaluation import eval_seeds  # noqa: E402
from coopskill_envs import two_jaco_bar_moving_v0  # noqa: E402
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line  # noqa: E402
from coopskill_envs.robots.jaco import JACO_ACTION_SCALE  # noqa: E402
from coopskill_envs.scripted import (  # noqa: E402
    BarCarrier,
    constant_actions,
    random_actions,
    run_carrier,
    run_episode,
    zero_actions,
)
from primitives.precision import machine_line  # noqa: E402

#: The pair's episode length, env steps (the task's default `max_cycles`).
PAIR_STEPS = 200
#: Seeds the open-loop schedules are recorded on (not evaluation seeds).
SCHEDULE_SEEDS = (0, 1, 2, 3, 4)


@dataclasses.dataclass(frozen=True)
class Row:
    """One measurement over the evaluation episodes."""

    name: str
    once: float
    end: float
    lifted: float
    distance: float
    heading: float
    shares: tuple[float, float]
    steps: int

    def line(self) -> str:
        return (f"| {self.name} | {self.once:.2f} | {self.end:.2f} | {self.lifted:.2f} | "
                f"{self.distance:.3f} m / {self.heading:.3f} rad | "
                f"{self.shares[0]:.2f} / {self.shares[1]:.2f} | "
                f"{self.steps:,} |")


def task_kwargs(text: str) -> dict:
    """``--task-kwargs``: a dict literal of task arguments."""
    value = ast.literal_eval(text)
    if not isinstance(value, dict):
        raise ValueError(f"--task-kwargs must be a dict literal, got {text!r}")
    return value


def measure(name: str, env, play, seeds: list[int]) -> Row:
    """``play(env, seed) -> info`` on every seed; the row of its figures (medians of the final
    distance and heading error, means of the rest)."""
    infos = [play(env, seed) for seed in seeds]
    return Row(
        name=name, once=float(np.mean([i["success_once"] for i in infos])),
        end=float(np.mean([i["is_success"] for i in infos])),
        lifted=float(np.mean([i["lifted"] for i in infos])),
        distance=float(np.median([i["bar_distance"] for i in infos])),
        heading=float(np.median([i["heading_error"] for i in infos])),
        shares=tuple(float(v) for v in np.mean([i["contact_impulse_shares"] for i in infos], axis=0)),
        steps=int(np.mean([i["steps"] for i in infos])),
    )


def carrier_play(**carrier_kwargs):
    def play(env, seed):
        return run_carrier(env, BarCarrier(**carrier_kwargs), seed=seed)
    return play


#: Where ``--run strength`` holds the hand, base frame, metres, at the grasp height: nearer the
#: base than the bar, at its handle's start, further out where goals take it, and over the bar's
#: centre (the other arm's side).
STRENGTH_POINTS = ((0.3, 0.0, 0.05), (0.4, 0.0, 0.05), (0.55, 0.0, 0.05), (0.4, 0.4, 0.05))


def held_force(point: tuple[float, float, float], kwargs: dict, forces=range(0, 105, 5)) -> float | None:
    """The largest downward force on the hand (N) under which one arm keeps its grip site within
    1 cm of ``point`` (base frame) for 2 s, its actions steering it back to the point (the bar
    moved out of the way); None where it is not held there even without a load."""
    env = two_jaco_bar_moving_v0.parallel_env(**{**kwargs, "terminate_on_success": False,
                                                 "max_cycles": 10**6})
    robot = env.robots[0]
    hand = env.model.body(f"{robot.prefix}jaco_hand/hand").id
    bar = env.model.joint("bar_joint").qposadr[0]
    held = None
    for force in forces:
        env.reset(seed=0)
        env.data.qpos[bar:bar + 2] = 3.0  # off the table, out of reach: the arm alone
        target = robot.base_to_world(point)
        ok = True
        for step in range(100):
            here = robot.grip_position(env.data)
            action = np.zeros(5)
            action[:3] = np.clip(robot.to_base_direction(target - here) / JACO_ACTION_SCALE, -1, 1)
            env.data.xfrc_applied[hand, 2] = -force if step >= 40 else 0.0
            env.step({"jaco_0": action, "jaco_1": np.zeros(5)})
            if step >= 60 and np.linalg.norm(robot.grip_position(env.data) - target) > 0.01:
                ok = False
                break
        if not ok:
            break
        held = float(force)
    env.close()
    return held


def recorded_schedule(seed: int, kwargs: dict) -> list[dict[str, np.ndarray]]:
    """The pair carrier's actions on ``seed``, every step of a whole episode."""
    env = two_jaco_bar_moving_v0.parallel_env(**{**kwargs, "terminate_on_success": False})
    carrier, actions = BarCarrier(), []
    carrier.reset()
    env.reset(seed=seed)
    while env.agents:
        actions.append(carrier(env))
        env.step(actions[-1])
    env.close()
    return actions


def replay(schedule: list[dict[str, np.ndarray]]):
    def actions(env):
        return schedule[min(env._cycle, len(schedule) - 1)]
    return actions


@dataclasses.dataclass
class JacoPlannerConfig:
    """What to measure on the two-Jaco bar task."""

    run: Literal["pair", "lone", "floors", "strength"] = "pair"
    """pair: both arms; lone: each arm alone; floors: policies that look at nothing; strength: the
    force one arm holds up"""
    episodes: int = 20
    """evaluation episodes (fixed seeds)"""
    action_scale: float = 1.0
    """factor in (0, 1] on every action of the pair"""
    lone_budget: int = 4
    """a lone arm's episode length, in pair episode lengths"""
    task_kwargs: str = "{}"
    """task arguments, a Python dict literal"""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")
        if not 0.0 < self.action_scale <= 1.0:
            raise ValueError(f"--action-scale must be in (0, 1], got {self.action_scale}")
        if self.lone_budget < 1:
            raise ValueError(f"--lone-budget must be >= 1, got {self.lone_budget}")


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(JacoPlannerConfig, args=argv, description=__doc__,
                        prog="python experiments/jaco_bar_planner.py")
    seeds = eval_seeds(args.episodes)
    kwargs = task_kwargs(args.task_kwargs)

    def make(**overrides):
        return two_jaco_bar_moving_v0.parallel_env(**{**kwargs, "terminate_on_success": False, **overrides})

    started = time.perf_counter()
    print(f"two_jaco_bar_moving_v0 {kwargs or ''}, {args.episodes} evaluation episodes, termination off")
    print("| policy | success once | at the end | lifted | final distance / heading error (median) | "
          "contact shares | steps per episode |\n|---|---|---|---|---|---|---|")
    rows = []
    if args.run == "strength":
        bar = make().bar
        print(f"bar weight: {bar.mass * 9.81:.1f} N ({bar.mass} kg)")
        for point in STRENGTH_POINTS:
            held = held_force(point, kwargs)
            shown = "not held within 1 cm unloaded" if held is None else f"{held:.0f} N"
            print(f"| hand held at {point} m (base frame) | {shown} |", flush=True)
    elif args.run == "pair":
        env = make()
        rows.append(measure(f"both arms, ends, action scale {args.action_scale}", env,
                            carrier_play(action_scale=args.action_scale), seeds))
    elif args.run == "lone":
        env = make(max_cycles=args.lone_budget * PAIR_STEPS)
        for index, grasp in itertools.product((0, 1), ("own_end", "centre")):
            active = tuple(i == index for i in range(2))
            rows.append(measure(f"jaco_{index} alone, {grasp}", env,
                                carrier_play(active=active, grasp=grasp), seeds))
            print(rows[-1].line(), flush=True)
        rows = []
    else:
        env = make()

        def fixed(actions):
            return lambda env_, seed: run_episode(env_, seed=seed, actions=actions)

        rows.append(measure("zero actions", env, fixed(zero_actions), seeds))
        print(rows[-1].line(), flush=True)
        rows.append(measure("random actions", env,
                            lambda env_, seed: run_episode(env_, seed=seed, actions=random_actions(seed)),
                            seeds))
        print(rows[-1].line(), flush=True)
        constants = [measure(f"constant {(x, 0, z, 0, g)}", env,
                             fixed(constant_actions((x, 0.0, z, 0.0, g), (True, True))), seeds)
                     for x, z, g in itertools.product((-1.0, 0.0, 1.0), (-1.0, 0.0, 1.0), (-1.0, 1.0))]
        best = max(constants, key=lambda r: (r.once, r.end))
        print(f"| constant actions (18 policies), best: {best.name} | {best.once:.2f} | {best.end:.2f} | "
              f"{max(r.lifted for r in constants):.2f} (most) | | | |", flush=True)
        schedules = [measure(f"open-loop: the pair's actions on seed {s}", env,
                             fixed(replay(recorded_schedule(s, kwargs))), seeds) for s in SCHEDULE_SEEDS]
        for r in schedules:
            print(r.line(), flush=True)
        rows = []
    for row in rows:
        print(row.line(), flush=True)
    print(f"({time.perf_counter() - started:.0f} s) machine: {machine_line()}")


if __name__ == "__main__":
    run_main(main)
