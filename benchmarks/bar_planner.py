"""Can the robots' own actuators solve a bar push, and can one robot do it alone? A planner with
simulator access, on the evaluation seeds.

The planner (:class:`coopskill_envs.scripted.PushPlanner`) searches over *macros*, closed-loop
pushes that read the bar's pose every step, by running each candidate on a scratch copy of the
real env's `MjData` (``mujoco.mj_copyData``), and executes the best one on the real env; then it
plans again. The robots act only through ``env.step`` actions: nothing writes forces
(``xfrc_applied``) or the bar's state. Success is the task's own, at any step of the episode
(the task ends the episode there), on ``baselines.evaluation.eval_seeds(episodes)``.

``--robots both``: both arms push from the bar's near side at once, each 0.08 m in from its end,
by its own length (0, 1, 3, 6, 12 cm or to its goal line): 35 candidates, one macro ahead.
``--robots 0`` / ``1``: that arm alone, the other inert (zero action), given what a lone arm would
try: pushes of its side at 9 points from its end to the other end (those it can reach: pivoting
about the far end, or nearest the centre), from either side (push, or pull back from the goal
side), low or near the top edge; pushes of its end face along the axis; and presses on the bar's
top, dragging it at full speed. About 130 candidates, and ``--beam 3`` continuations after the 3
best: several times the two-arm search per decision.

    python benchmarks/bar_planner.py --task two_manipulator_bar_push_v0 --robots both|0|1
        [--episodes 20] [--beam B] [--no-press]

Prints every episode (success, final bar distance and heading error, contact shares, steps,
macros) and the summary with the search budget (env steps simulated on the scratch copy) and the
machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import mujoco
import numpy as np

import coopskill_envs
from baselines.evaluation import eval_seeds
from coopskill_envs.scripted import PushPlanner, arm_macros


def machine() -> str:
    flags = open("/proc/cpuinfo").read() if os.path.exists("/proc/cpuinfo") else ""
    return (f"{platform.machine()}, {os.cpu_count()} cores{' (amx_tile)' if 'amx_tile' in flags else ''}, "
            f"Python {platform.python_version()}, MuJoCo {mujoco.__version__}")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--task", default="two_manipulator_bar_push_v0", choices=coopskill_envs.list_envs())
    parser.add_argument("--robots", default="both", choices=("both", "0", "1"))
    parser.add_argument("--episodes", type=int, default=20, help="evaluation episodes (fixed seeds)")
    parser.add_argument("--beam", type=int, default=None,
                        help="first macros whose continuations are searched (default: 0 for both, 3 alone)")
    parser.add_argument("--no-press", action="store_true",
                        help="leave the presses on the bar's top out of a lone arm's candidates")
    args = parser.parse_args()
    env = coopskill_envs.load_env_module(args.task).parallel_env()
    if not all(robot.kind == "arm" for robot in env.robots):
        parser.error(f"{args.task}: the planner's macros are the Fetch arms' (the ants' are not built)")
    arms = [0, 1] if args.robots == "both" else [int(args.robots)]
    beam = args.beam if args.beam is not None else (0 if len(arms) == 2 else 3)
    planner = PushPlanner(env, lambda e: arm_macros(e, arms, press=not args.no_press), beam=beam)
    start = time.perf_counter()
    results = []
    for seed in eval_seeds(args.episodes):
        result = planner.run_episode(seed=seed)
        results.append(result)
        shares = np.round(result.info["contact_impulse_shares"], 2).tolist()
        print(f"seed {seed}: {'success' if result.success else 'failure'} after {result.steps} steps, "
              f"bar distance {result.info['bar_distance']:.3f} m, heading error "
              f"{result.info['heading_error']:.3f} rad, contact shares {shares}, "
              f"{len(result.macros)} macros, {result.simulated_steps} steps simulated", flush=True)
    wall = time.perf_counter() - start
    successes = [r.success for r in results]
    shares = np.array([r.info["contact_impulse_shares"] for r in results])
    print(
        f"{args.task}, robots {args.robots}, beam {beam}{', no presses' if args.no_press else ''}: "
        f"success {np.mean(successes):.2f} ({sum(successes)}/{len(results)}); final bar distance "
        f"median {np.median([r.info['bar_distance'] for r in results]):.3f} m, heading error median "
        f"{np.median([r.info['heading_error'] for r in results]):.3f} rad; mean contact shares "
        f"{np.round(shares.mean(axis=0), 2).tolist()}; budget {sum(r.simulated_steps for r in results):,} "
        f"simulated env steps ({np.mean([r.simulated_steps for r in results]):,.0f} per episode); "
        f"{wall:.0f} s wall on {machine()}"
    )


if __name__ == "__main__":
    main()
