"""The measurements behind the bar-push defaults, printed as the tables of the env cards.

    python experiments/bar_push_calibration.py ant            # the retired v1's sled, about 1 minute
    python experiments/bar_push_calibration.py ant --search   # also rerun the sled gait searches (~2 min)
    python experiments/bar_push_calibration.py ant-v0         # the retired v0 (~3 min)
    python experiments/bar_push_calibration.py ant-v0 --search  # also rerun the wall gait search (~5 min)
    python experiments/bar_push_calibration.py ant-gate       # v2's gate, a few seconds
    python experiments/bar_push_calibration.py ant-gate --search  # also rerun its gate gait searches (~2 min)
    python experiments/bar_push_calibration.py arm            # about 1.5 minutes
    MUJOCO_GL=egl python experiments/bar_push_calibration.py images   # the env-card pictures
                                           (scripts/build_docs.py renders every doc image)

Everything is seeded, so a rerun prints the same numbers on the same MuJoCo version.

ant: v1's sled: its friction against one ant's strongest push on a wall, the searched sled gaits
(:func:`~coopskill_envs.scripted.search_sled_gait`, or their stored results
:data:`~coopskill_envs.scripted.ANT_SLED_GAIT` and :data:`~coopskill_envs.scripted.ANT_LONE_SLED_GAIT`),
external pushes of one ant's strength at one end or both (:func:`~coopskill_envs.scripted.push_bar_ends`)
and an ant running into it.

ant-v0: the retired v0's free bar: one ant's strongest push (the gait search of
:func:`coopskill_envs.scripted.search_push_gait`, or its stored result
:data:`~coopskill_envs.scripted.ANT_PUSH_GAIT`), what an ant running into the bar does to it
(default bar and a 0.1 kg one), and external pushes of that strength at one end or at both ends.

ant-gate: v2's gate: the pair's gate gait searches at the hierarchy's action scale 0.6 (the ants
1.35 m behind the posts, as :data:`~coopskill_envs.scripted.ANT_GATE_GAIT` was searched), or the
stored gait's push.

arm: the scripted Fetch pushers of :func:`~coopskill_envs.scripted.arm_pushers`, both arms and
each arm alone.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
import tyro

from coopskill_envs import two_ant_bar_push_v2, two_manipulator_bar_push_v2
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from coopskill_envs.play import SceneStates, strip_image, write_png
from coopskill_envs.robots.ant import ANT_XML
from coopskill_envs.scripted import (
    ANT_GATE_GAIT,
    ANT_GATE_GAIT_TURNS,
    ANT_LONE_SLED_GAIT,
    ANT_LONE_SLED_GAIT_TURNS,
    ANT_MAX_PUSH,
    ANT_PUSH_GAIT,
    ANT_SLED_GAIT,
    ANT_SLED_GAIT_TURNS,
    ant_gait,
    ant_push_planner,
    arm_pushers,
    push_bar_ends,
    ram_bar,
    run_episode,
    search_push_gait,
    search_sled_gait,
    turn_ant_action,
    wall_push_force,
    wall_push_scene,
)
from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushEnv, TwoAntBarPushV0Env, TwoAntBarPushV1Env

_GRAVITY = 9.81
DOC_IMAGES = Path(__file__).resolve().parent.parent / "docs" / "images"


def _row(quantity: str, value: str) -> None:
    print(f"| {quantity} | {value} |")


def _sled_push(env, gait: np.ndarray, turns: int, ants: tuple[int, ...], *, steps: int = 160,
               scale: float = 1.0) -> float:
    """Mean +y travel of the sled (m) in ``steps`` env steps of ``gait`` played open loop by
    ``ants`` (every action times ``scale``), over the two episodes the sled gait search scores on."""
    moved = []
    for episode in (100, 101):
        env.reset(seed=episode)
        start = env.bar_pose()[1]
        for k in range(steps):
            action = scale * turn_ant_action(ant_gait(gait, k * env.dt), turns)
            env.step({a: action if i in ants else np.zeros(8) for i, a in enumerate(env.possible_agents)})
        moved.append(env.bar_pose()[1] - start)
    return float(np.mean(moved))


def calibrate_ant(*, search: bool, seeds: int) -> None:
    """v1's sled."""
    print(f"machine: {machine_line()}")
    print("| quantity | value |\n|---|---|")
    env = TwoAntBarPushV1Env(terminate_on_success=False)
    friction = env.bar.friction * env.bar.mass * _GRAVITY
    _row(f"sled friction at the defaults ({env.bar.friction} x {env.bar.mass} kg x g, each slide joint's "
         "dry friction)", f"{friction:.2f} N = {friction / ANT_MAX_PUSH:.2f} x one ant's best wall push "
         f"({ANT_MAX_PUSH} N)")
    if search:
        for ants, iterations in (((0, 1), 15), ((0,), 30)):
            _, turns, moved = search_sled_gait(env, ants=ants, seed=0, iterations=iterations)
            _row(f"sled gait search for ants {ants}, seed 0, {iterations} iterations of 16: best travel "
                 "in 8 s", f"{moved:.3f} m (turns {turns})")
    for ants, gait, turns, label in (
        ((0, 1), ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, "both ants play ANT_SLED_GAIT"),
        ((0,), ANT_LONE_SLED_GAIT, ANT_LONE_SLED_GAIT_TURNS, "`ant_0` alone plays ANT_LONE_SLED_GAIT"),
        ((0,), ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, "`ant_0` alone plays ANT_SLED_GAIT"),
    ):
        _row(f"{label} open loop from the start: sled travel in 8 s (mean of 2 seeded episodes)",
             f"{_sled_push(env, gait, turns, ants):.3f} m")
    for ends, label in (((0, 1), "both ends"), ((0,), "end 0 alone"), ((1,), "end 1 alone")):
        moved = []
        for seed in range(seeds):
            env.reset(seed=seed)
            start = env.bar_pose()[:2]
            for _ in range(100):
                push_bar_ends(env, ends=ends, max_force=ANT_MAX_PUSH, speed=1.0, stop_distance=0.0)
                env.step({a: np.zeros(8) for a in env.agents})
            env.data.xfrc_applied[:] = 0.0
            moved.append(float(np.hypot(*(env.bar_pose()[:2] - start))))
        _row(f"{label} pushed with {ANT_MAX_PUSH} N per end (xfrc toward the goal) for 5 s, {seeds} seeded "
             "episodes: sled travel, mean / largest", f"{np.mean(moved):.3f} / {max(moved):.3f} m")
    runs = [ram_bar(env, seed=s, speed=v) for s in range(8) for v in (1.0, 2.0, 3.0)]
    _row(f"ant running into the middle of the sled at 1-3 m/s with ANT_PUSH_GAIT, {len(runs)} runs of 3 s: "
         "sled's largest shift / speed / ants flipped",
         f"{max(r['shift'] for r in runs):.2f} m / {max(r['speed'] for r in runs):.2f} m/s / "
         f"{sum(r['flipped'] for r in runs)}")


#: Where the ants stand while the gate gait is searched, (along, behind) the gate's centre, m: behind
#: the posts' centres, nearer than the task's 2.4 m so that every candidate reaches the gate.
GATE_SEARCH_OFFSETS = ((-1.4, 1.35), (1.4, 1.35))


def calibrate_ant_gate(*, search: bool) -> None:
    """v2's gate: the pair's gait at the hierarchy's action scale."""
    print(f"machine: {machine_line()}")
    print("| quantity | value |\n|---|---|")
    env = TwoAntBarPushEnv(terminate_on_success=False, ant_start_offsets=GATE_SEARCH_OFFSETS)
    if search:
        for seed in (0, 1):
            gait, turns, moved = search_sled_gait(env, ants=(0, 1), seed=seed, iterations=15, steps=200,
                                                  scale=0.6)
            _row(f"gate gait search for both ants at x 0.6, seed {seed}, 15 iterations of 16: best "
                 "travel in 10 s", f"{moved:.3f} m (turns {turns}; gait {np.round(gait, 3).tolist()})")
    _row("both ants play ANT_GATE_GAIT at x 0.6 open loop from 1.35 m behind: gate travel in 10 s "
         "(mean of 2 seeded episodes)",
         f"{_sled_push(env, ANT_GATE_GAIT, ANT_GATE_GAIT_TURNS, (0, 1), steps=200, scale=0.6):.3f} m")


def calibrate_ant_v0(*, search: bool, seeds: int) -> None:
    """The retired v0's free bar."""
    print(f"machine: {machine_line()}")
    print("| quantity | value |\n|---|---|")
    if search:
        for seed in range(3):
            _, force = search_push_gait(seed=seed)
            _row(f"gait search, seed {seed}: best sustained push without flipping", f"{force:.1f} N")
    env = TwoAntBarPushV0Env()
    wall = wall_push_scene(0.4, env.bar.friction)
    mean, peak, flipped = wall_push_force(*wall, ANT_PUSH_GAIT)
    _row("one ant's strongest sustained push (ANT_PUSH_GAIT on a fixed 0.4 m wall, mean of the "
         "last 2 s of 4 s)", f"{mean:.1f} N (peak {peak:.0f} N, flipped: {flipped})")
    ant_mass = float(mujoco.MjModel.from_xml_path(str(ANT_XML)).body_subtreemass[1])
    _row("friction bound of a horizontal push (ant weight x floor friction 1)",
         f"{ant_mass * _GRAVITY:.1f} N")
    _row(f"bar floor friction at the defaults ({env.bar.friction} x {env.bar.mass} kg x g)",
         f"{env.bar.friction * env.bar.mass * _GRAVITY:.1f} N")
    for mass in (env.bar.mass, 0.1):
        ram_env = TwoAntBarPushV0Env(bar_mass=mass, terminate_on_success=False)
        runs = [ram_bar(ram_env, seed=s, speed=v) for s in range(8) for v in (1.0, 2.0, 3.0)]
        _row(f"ant running into the middle of a {mass} kg bar at 1-3 m/s with ANT_PUSH_GAIT, "
             f"{len(runs)} runs of 3 s: bar's largest shift / speed / ants flipped",
             f"{max(r['shift'] for r in runs):.2f} m / {max(r['speed'] for r in runs):.2f} m/s / "
             f"{sum(r['flipped'] for r in runs)}")
    for ends, label in (((0, 1), "both ends"), ((0,), "end 0 alone"), ((1,), "end 1 alone")):
        runs = [
            run_episode(env, seed=s, before_step=lambda e, ends=ends: push_bar_ends(
                e, ends=ends, max_force=ANT_MAX_PUSH))
            for s in range(seeds)
        ]
        wins = sum(r["is_success"] for r in runs)
        _row(f"{label} pushed with at most {ANT_MAX_PUSH} N per end (xfrc, toward the goal), "
             f"{seeds} seeded episodes: successes / mean steps / mean final heading error",
             f"{wins} / {np.mean([r['steps'] for r in runs]):.0f} / "
             f"{np.mean([r['heading_error'] for r in runs]):.2f} rad")


def calibrate_arm(*, seeds: int) -> None:
    print(f"machine: {machine_line()}")
    print("| controller | successes | arm_0's impulse share |\n|---|---|---|")
    env = two_manipulator_bar_push_v2.parallel_env()
    for active, label in (((True, True), "both arms push their ends"),
                          ((True, False), "`arm_0` pushes, `arm_1` idle"),
                          ((False, True), "`arm_1` pushes, `arm_0` idle")):
        runs = [run_episode(env, seed=s, actions=arm_pushers(active)) for s in range(seeds)]
        wins = sum(r["is_success"] for r in runs)
        share = np.mean([r["contact_impulse_share"] for r in runs])
        print(f"| {label} | {wins} / {seeds} | {share:.2f} |")


def render_images(images: Path = DOC_IMAGES) -> None:
    """``images/<task>.png`` (docs/images by default): the start (bar and its translucent goal)
    beside the end of a success: the two ants' planner (`coopskill_envs.scripted.ant_push_planner`,
    actions x 0.6),
    the two scripted arm pushers. ``images/states/<task>.npz`` holds the two frames' physics states
    (`coopskill_envs.play.SceneStates`), from which ``scripts/build_docs.py --check`` draws them again."""
    images.mkdir(parents=True, exist_ok=True)
    for name, module in (("two_ant_bar_push", two_ant_bar_push_v2),
                         ("two_manipulator_bar_push", two_manipulator_bar_push_v2)):
        env = module.parallel_env(render_mode="rgb_array", width=480, height=360)
        env.reset(seed=3)
        start, start_state = env.render().copy(), SceneStates.frame_of(env)
        if name == "two_ant_bar_push":
            # At the hierarchy's action scale, as the card's planner figures.
            if not ant_push_planner(env, [0, 1], action_scale=0.6).run_episode(seed=3).success:
                raise RuntimeError("the two ants' planner did not reach the goal of seed 3")
        else:
            while env.agents:
                env.step(arm_pushers((True, True))(env))
        end, end_state = env.render().copy(), SceneStates.frame_of(env)
        env.close()
        path = images / f"{name}.png"
        write_png(strip_image([start, end], gap=0), path)
        SceneStates.of_frames([start_state, end_state], task=env.metadata["name"], seed=3, width=480,
                              height=360, gap=0).save(images / "states" / f"{name}.npz")
        print(f"wrote {path} ({path.stat().st_size // 1024} KB) and its states")


@dataclasses.dataclass
class CalibrationConfig:
    """Which measurement to print (the module docstring lists them)."""

    measurement: tyro.conf.Positional[Literal["ant", "ant-gate", "ant-v0", "arm", "images"]]
    """ant: v1's sled; ant-gate: v2's gate; ant-v0: the retired free bar; arm: the scripted pushers;
    images: the card pictures"""
    search: bool = False
    """rerun the ant gait searches"""
    episodes: int | None = None
    """episodes per controller (None: ant 10, ant-v0 50, arm 100)"""
    images_dir: Path = DOC_IMAGES
    """images: the folder to write to"""

    def __post_init__(self) -> None:
        if self.episodes is not None and self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--seeds": "--episodes", "--out": "--images-dir"}


def main(argv: list[str] | None = None) -> None:
    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(CalibrationConfig, args=argv, description=__doc__,
                        prog="python experiments/bar_push_calibration.py")
    start = time.perf_counter()
    if args.measurement == "ant":
        calibrate_ant(search=args.search, seeds=args.episodes or 10)
    elif args.measurement == "ant-gate":
        calibrate_ant_gate(search=args.search)
    elif args.measurement == "ant-v0":
        calibrate_ant_v0(search=args.search, seeds=args.episodes or 50)
    elif args.measurement == "arm":
        calibrate_arm(seeds=args.episodes or 100)
    else:
        render_images(args.images_dir)
    print(f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    run_main(main)
