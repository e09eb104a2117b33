"""Floors of a bar push: what policies that look at nothing score, on the evaluation seeds.

A benchmark must tell a good policy from one that knows nothing. Each floor runs on
``baselines.run.evaluation.eval_seeds(episodes)`` with the task's termination off, so that one episode
gives both figures: **success once** (at some step: where the task ends the episode by default)
and **success at the end** (at the last step). "moved" is the fraction of episodes whose bar ends
>= 0.1 m or >= 0.1 rad (modulo pi) from its start: whether the floor moves the bar at all.

Floors (the arm task's actions: the gripper's step in its base frame, x forward):

* zero actions; uniform random actions (seeded with the episode's seed);
* a grid of constant actions, the same every step: forward x in {0.05, 0.1, 0.2, 0.3, 0.5, 1.0}
  times sideways y in {-0.5, 0, 0.5} (z 0: the v1/v2 slab leaves the height nearly fixed), for
  both arms at once, for ``arm_0`` alone and for ``arm_1`` alone (54 policies);
* open-loop schedules: both arms push forward at speed v in {0.1, 0.2, 0.3, 0.5, 1.0} for
  T in {5, 10, 15, 20, 30, 40} steps, then hold still (30 policies);
* with ``--uneven``, schedules of one push per arm of its own length (v = 0.3, each arm's T in
  {0, 5, 10, ..., 30}: 48 policies): the best a fixed push of each end can do;
* ``random_skills``: the shipped skills chosen at random every skill interval (the hierarchy's
  action scale, :func:`baselines.random_skills.random_skill_policy`, skill seed 0).

On the ant task (8 joint torques per ant) the grid and the schedules are the ant's:

* constant actions: every joint at c, the hips alone at c, or the ankles alone at c, for c in
  {-1, -0.5, 0.5, 1}, for both ants at once and for ``ant_0`` alone (24 policies; the ants are
  mirror images of each other about the bar's normal);
* open-loop schedules: both ants play a push gait (:data:`ANT_SLED_GAIT`, and on a gate
  :data:`ANT_GATE_GAIT` too, each in its quarter turn, unsteered,
  :func:`coopskill_envs.scripted.open_loop_gait`) for T in {40, 80, 120, 200} steps, then hold
  still, and for the whole episode, at full action scale and at the hierarchy's 0.6 (10 policies
  per gait).

For a grid the table gives the best policy of the grid and how many of its policies exceed 0.05;
``--verbose`` prints every policy's row too.

    python experiments/bar_floors.py [--task two_manipulator_bar_push_v2] [--episodes 20]
        [--task-kwargs "{'goal_heading_change': (0.0, 0.1)}"] [--uneven] [--no-skills] [--verbose]
    python experiments/bar_floors.py --task two_ant_bar_push_v2

Prints one row per floor (a table of the env card) and the machine line.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import tyro
from bar_planner import make_task, task_kwargs  # the sibling script: one task maker for both

from baselines.run.evaluation import eval_seeds
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.scripted import (
    ANT_GATE_GAIT,
    ANT_GATE_GAIT_TURNS,
    ANT_SLED_GAIT,
    ANT_SLED_GAIT_TURNS,
    constant_actions,
    open_loop_gait,
    open_loop_push,
    random_actions,
    run_episode,
    zero_actions,
)
from coopskill_envs.tasks.bar import heading_offset
from primitives.precision import machine_line

#: Travel of the bar from its start beyond which an episode counts as "moved": metres, radians.
MOVED_DISTANCE = 0.1
MOVED_TURN = 0.1
#: The constant-action grid: forward and sideways components (base frame, action units).
GRID_FORWARD = (0.05, 0.1, 0.2, 0.3, 0.5, 1.0)
GRID_SIDEWAYS = (-0.5, 0.0, 0.5)
#: The open-loop schedules: speeds (action units) and push lengths (env steps).
SCHEDULE_SPEEDS = (0.1, 0.2, 0.3, 0.5, 1.0)
SCHEDULE_STEPS = (5, 10, 15, 20, 30, 40)
#: The uneven schedules: one speed, each arm's own push length (env steps).
UNEVEN_SPEED = 0.3
UNEVEN_STEPS = (0, 5, 10, 15, 20, 25, 30)
#: The ants' constant actions: levels, and the joints they are applied to (Gymnasium's order:
#: hip, ankle of each leg in turn).
ANT_GRID_LEVELS = (-1.0, -0.5, 0.5, 1.0)
ANT_GRID_JOINTS = {
    "every joint": np.ones(8), "hips": np.tile([1.0, 0.0], 4), "ankles": np.tile([0.0, 1.0], 4),
}
#: The ants' open-loop schedules: env steps of the push gait before holding still (None: the
#: whole episode), and the action scales.
ANT_SCHEDULE_STEPS = (40, 80, 120, 200, None)
ANT_SCHEDULE_SCALES = (1.0, 0.6)
#: The push gaits the schedules play: the pairs' searched gaits in their own quarter turns,
#: unmirrored; on a gate its own gait too.
ANT_PUSH_GAITS_UNSTEERED = {"the sled gait": (ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, False)}
ANT_GATE_PUSH_GAITS_UNSTEERED = {
    **ANT_PUSH_GAITS_UNSTEERED, "the gate gait": (ANT_GATE_GAIT, ANT_GATE_GAIT_TURNS, False),
}


@dataclass(frozen=True)
class FloorResult:
    """One policy's figures over the evaluation episodes."""

    name: str
    success_once: float
    """fraction of episodes with success at some step"""
    success_at_end: float
    """fraction of episodes with success at the last step (termination off)"""
    moved: float
    """fraction of episodes whose bar ends MOVED_DISTANCE or MOVED_TURN from its start"""


def bar_moved(start: np.ndarray, end: np.ndarray) -> bool:
    """Whether the bar's pose ``end`` is far from ``start`` (``(x, y, heading)``, heading mod pi)."""
    turn = abs(heading_offset(float(start[2]), float(end[2])))
    return bool(np.hypot(*(end[:2] - start[:2])) >= MOVED_DISTANCE or turn >= MOVED_TURN)


def run_floor(env, name: str, policy: Callable[[int], Callable], seeds: Sequence[int]) -> FloorResult:
    """``policy(seed)`` gives one episode's ``actions(env)``; the task must run with termination off."""
    once, end, moved = [], [], []
    for seed in seeds:
        start = {}
        actions = policy(seed)

        def act(env, actions=actions, start=start):
            start.setdefault("pose", env.bar_pose())  # the first call comes right after reset
            return actions(env)

        info = run_episode(env, seed=seed, actions=act)
        once.append(info["success_once"])
        end.append(info["is_success"])
        moved.append(bar_moved(start["pose"], env.bar_pose()))
    return FloorResult(name, float(np.mean(once)), float(np.mean(end)), float(np.mean(moved)))


def constant_grid() -> list[tuple[str, Callable[[int], Callable]]]:
    modes = {"both arms": (True, True), "arm_0 alone": (True, False), "arm_1 alone": (False, True)}
    return [
        (f"{mode}, ({x}, {y}, 0)", lambda _seed, a=(x, y, 0.0), m=active: constant_actions(a, m))
        for mode, active in modes.items() for x in GRID_FORWARD for y in GRID_SIDEWAYS
    ]


def schedules() -> list[tuple[str, Callable[[int], Callable]]]:
    return [
        (f"both push {v} for {t} steps", lambda _seed, v=v, t=t: open_loop_push((v, 0.0, 0.0), (t, t)))
        for v in SCHEDULE_SPEEDS for t in SCHEDULE_STEPS
    ]


def uneven_schedules() -> list[tuple[str, Callable[[int], Callable]]]:
    return [
        (f"arm_0 pushes {UNEVEN_SPEED} for {t0} steps, arm_1 for {t1}",
         lambda _seed, t=(t0, t1): open_loop_push((UNEVEN_SPEED, 0.0, 0.0), t))
        for t0, t1 in itertools.product(UNEVEN_STEPS, repeat=2) if t0 != t1
    ]


def ant_constant_grid() -> list[tuple[str, Callable[[int], Callable]]]:
    modes = {"both ants": (True, True), "ant_0 alone": (True, False)}
    return [
        (f"{mode}, {joints} at {c}", lambda _seed, a=c * mask, m=active: constant_actions(a, m))
        for mode, active in modes.items() for joints, mask in ANT_GRID_JOINTS.items()
        for c in ANT_GRID_LEVELS
    ]


def ant_schedules(*, gate: bool = True) -> list[tuple[str, Callable[[int], Callable]]]:
    gaits = ANT_GATE_PUSH_GAITS_UNSTEERED if gate else ANT_PUSH_GAITS_UNSTEERED
    return [
        (f"both play {name} {'always' if t is None else f'for {t} steps'}, scale {scale}",
         lambda _seed, t=t, scale=scale, gait=gait: open_loop_gait(gait, t, scale=scale))
        for name, gait in gaits.items() for scale in ANT_SCHEDULE_SCALES for t in ANT_SCHEDULE_STEPS
    ]


def random_skills_floor(task: str, kwargs: dict, seeds: Sequence[int], *, primitives: str | None = None,
                        skill_interval: int = 10, action_scale: float | None = None,
                        skill_seed: int = 0) -> FloorResult:
    """Skills chosen at random every ``skill_interval`` steps (``baselines.random_skills``): by
    default the shipped skills at the hierarchy's defaults; ``primitives`` (a shipped primitive's
    name or a policy.pt), ``skill_interval`` and ``action_scale`` those of another recipe (the
    hierarchy's for the task, `baselines.random_skills.compare_config`). "once" is success at
    some low-level step, as for the other floors."""
    import torch

    from baselines.envs.hierarchy import SkillHierarchyEnv
    from baselines.random_skills import random_skill_policy

    torch.set_num_threads(1)  # one small network per step: a second thread made it 13x slower
    env = SkillHierarchyEnv(make_task(task, kwargs), skill_interval=skill_interval, action_scale=action_scale,
                            primitives=None if primitives == "shipped" else primitives)
    policy = random_skill_policy(env.skill_dims, skill_seed)
    once, end, moved = [], [], []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        start, done, ever, info = env.task.bar_pose(), False, False, {}
        while not done:
            observation, _, terminated, truncated, info = env.step(policy(observation))
            ever |= bool(info.get("success_during_interval", info["is_success"]))
            done = terminated or truncated
        once.append(ever)
        end.append(bool(info["is_success"]))
        moved.append(bar_moved(start, env.task.bar_pose()))
    env.close()
    name = (f"random_skills ({primitives or 'shipped'} skills every {skill_interval} steps, "
            f"skill seed {skill_seed})")
    return FloorResult(name, float(np.mean(once)), float(np.mean(end)), float(np.mean(moved)))


def grid_row(label: str, results: list[FloorResult], limit: float = 0.05) -> str:
    best = max(results, key=lambda r: (r.success_once, r.success_at_end))
    over = sum(max(r.success_once, r.success_at_end) > limit for r in results)
    return (f"| {label} ({len(results)} policies) | {best.success_once:.2f} | {best.success_at_end:.2f} | "
            f"{np.mean([r.moved for r in results]):.2f} | best: {best.name}; {over} above {limit} |")


@dataclasses.dataclass
class FloorsConfig:
    """Which task's floors, over how many evaluation episodes."""

    task: str = "two_manipulator_bar_push_v2"
    """a public task or a retired one"""
    episodes: int = 20
    """evaluation episodes (fixed seeds)"""
    task_kwargs: str = "{}"
    """task arguments, a Python dict literal"""
    uneven: bool = False
    """also the uneven two-push schedules"""
    no_skills: bool = False
    """leave random_skills out (needs torch)"""
    verbose: bool = False
    """also one row per policy of each grid"""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(FloorsConfig, args=argv, description=__doc__,
                        prog="python experiments/bar_floors.py")
    kwargs = task_kwargs(args.task_kwargs)
    env = make_task(args.task, kwargs)
    seeds = eval_seeds(args.episodes)
    started = time.perf_counter()
    print(f"{args.task} {kwargs or ''}, {args.episodes} evaluation episodes, termination off")
    print("| floor | success once | success at the end | moved | note |\n|---|---|---|---|---|")
    for name, policy in (("zero actions", lambda _seed: zero_actions),
                         ("random actions", random_actions)):
        r = run_floor(env, name, policy, seeds)
        print(f"| {name} | {r.success_once:.2f} | {r.success_at_end:.2f} | {r.moved:.2f} | |", flush=True)
    ants = env.robots[0].kind == "ant"
    if ants:
        grids = [("constant actions", ant_constant_grid()),
                 ("open-loop schedules: the push gaits, both ants",
                  ant_schedules(gate=env.bar.span_clearance is not None))]
    else:
        grids = [("constant actions", constant_grid()), ("open-loop schedules, both arms", schedules())]
    if args.uneven and not ants:
        grids.append(("uneven open-loop schedules", uneven_schedules()))
    for label, policies in grids:
        results = [run_floor(env, name, policy, seeds) for name, policy in policies]
        if args.verbose:
            for r in results:
                print(f"|   {r.name} | {r.success_once:.2f} | {r.success_at_end:.2f} | {r.moved:.2f} | |")
        print(grid_row(label, results), flush=True)
    if not args.no_skills:
        r = random_skills_floor(args.task, kwargs, seeds)
        print(f"| {r.name} | {r.success_once:.2f} | {r.success_at_end:.2f} | {r.moved:.2f} | |")
    print(f"({time.perf_counter() - started:.0f} s) machine: {machine_line()}")


if __name__ == "__main__":
    run_main(main)
