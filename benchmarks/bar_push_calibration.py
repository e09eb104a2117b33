"""The measurements behind the bar-push defaults, printed as the tables of the env cards.

    python benchmarks/bar_push_calibration.py ant            # about 3 minutes on one core
    python benchmarks/bar_push_calibration.py ant --search   # also rerun the gait search (~5 min)
    python benchmarks/bar_push_calibration.py arm            # about 1.5 minutes
    MUJOCO_GL=egl python benchmarks/bar_push_calibration.py images   # the env-card pictures
                                           (scripts/build_docs.py renders every doc image)

Everything is seeded, so a rerun prints the same numbers on the same MuJoCo version.

ant: one ant's strongest push (the gait search of :func:`coopskill_envs.scripted.search_push_gait`,
or its stored result :data:`~coopskill_envs.scripted.ANT_PUSH_GAIT`), what an ant running into the
bar does to it (default bar and a 0.1 kg one), and external pushes of that strength at one end or
at both ends (:func:`~coopskill_envs.scripted.push_bar_ends`).

arm: the scripted Fetch pushers of :func:`~coopskill_envs.scripted.arm_pushers`, both arms and
each arm alone.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from coopskill_envs import two_ant_bar_push_v0, two_manipulator_bar_push_v1
from coopskill_envs.robots.ant import ANT_XML
from coopskill_envs.scripted import (
    ANT_MAX_PUSH,
    ANT_PUSH_GAIT,
    arm_pushers,
    push_bar_ends,
    ram_bar,
    run_episode,
    search_push_gait,
    wall_push_force,
    wall_push_scene,
)

_GRAVITY = 9.81
DOC_IMAGES = Path(__file__).resolve().parent.parent / "docs" / "images"


def _row(quantity: str, value: str) -> None:
    print(f"| {quantity} | {value} |")


def calibrate_ant(*, search: bool, seeds: int) -> None:
    print(f"mujoco {mujoco.__version__}, {platform.processor() or platform.machine()}")
    print("| quantity | value |\n|---|---|")
    if search:
        for seed in range(3):
            _, force = search_push_gait(seed=seed)
            _row(f"gait search, seed {seed}: best sustained push without flipping", f"{force:.1f} N")
    env = two_ant_bar_push_v0.parallel_env()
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
        ram_env = two_ant_bar_push_v0.parallel_env(bar_mass=mass, terminate_on_success=False)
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
    print(f"mujoco {mujoco.__version__}, {platform.processor() or platform.machine()}")
    print("| controller | successes | arm_0's impulse share |\n|---|---|---|")
    env = two_manipulator_bar_push_v1.parallel_env()
    for active, label in (((True, True), "both arms push their ends"),
                          ((True, False), "`arm_0` pushes, `arm_1` idle"),
                          ((False, True), "`arm_1` pushes, `arm_0` idle")):
        runs = [run_episode(env, seed=s, actions=arm_pushers(active)) for s in range(seeds)]
        wins = sum(r["is_success"] for r in runs)
        share = np.mean([r["contact_impulse_share"] for r in runs])
        print(f"| {label} | {wins} / {seeds} | {share:.2f} |")


def render_images(images: Path = DOC_IMAGES) -> None:
    """``images/<task>.png`` (docs/images by default): the start (bar and its translucent goal)
    beside the end of a scripted success (both ends pushed)."""
    from PIL import Image

    from coopskill_envs.scripted import zero_actions

    images.mkdir(parents=True, exist_ok=True)
    tasks = {
        "two_ant_bar_push": (two_ant_bar_push_v0, {
            "before_step": lambda e: push_bar_ends(e, ends=(0, 1), max_force=ANT_MAX_PUSH),
            "actions": zero_actions,
        }),
        "two_manipulator_bar_push": (two_manipulator_bar_push_v1, {
            "before_step": None, "actions": arm_pushers((True, True)),
        }),
    }
    for name, (module, controller) in tasks.items():
        env = module.parallel_env(render_mode="rgb_array", width=480, height=360)
        env.reset(seed=3)
        start = env.render().copy()
        while env.agents:
            if controller["before_step"] is not None:
                controller["before_step"](env)
            env.step(controller["actions"](env))
        end = env.render().copy()
        env.close()
        path = images / f"{name}.png"
        Image.fromarray(np.concatenate((start, end), axis=1)).save(path, optimize=True)
        print(f"wrote {path} ({path.stat().st_size // 1024} KB)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("task", choices=["ant", "arm", "images"])
    parser.add_argument("--search", action="store_true", help="rerun the ant gait search")
    parser.add_argument("--seeds", type=int, default=None, help="episodes per controller")
    parser.add_argument("--out", type=Path, default=DOC_IMAGES, help="images: the folder to write to")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.task == "ant":
        calibrate_ant(search=args.search, seeds=args.seeds or 50)
    elif args.task == "arm":
        calibrate_arm(seeds=args.seeds or 100)
    else:
        render_images(args.out)
    print(f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
