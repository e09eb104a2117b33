"""Why does a trained meta policy fail? Per evaluation episode: success, flips, closest approach.

Runs a saved `baselines.hier_her` model on its task on the trainers' fixed evaluation seeds
(deterministic actions, as `--eval` does) and prints, for every episode:

* whether it succeeded at the end of some skill interval, and at some low-level step;
* which ants were ever on their backs (`Ant.is_flipped`, read after every skill interval);
* the closest approach: on two_ant_reach_v0 the smallest ``assignment_distance`` (both goals,
  best assignment of ants to goals); on the bar pushes the smallest ``bar_distance``, with the
  ``heading_error`` there, and the robots' shares of the contact impulse at the episode's end;

then how many failed episodes had a flip.

    python benchmarks/hierarchy_failures.py runs/hier_her/two_ant_reach_v0_s0/model.zip
        [--task two_ant_reach_v0] [--episodes 20] [--action-scale A]
"""

from __future__ import annotations

import argparse

import numpy as np
from stable_baselines3 import SAC

from baselines.evaluation import eval_seeds
from baselines.hierarchy import SkillHierarchyEnv


def closest_approach(task_info: dict) -> tuple[float, str]:
    """The distance to minimise over an episode and what to print beside it."""
    if "assignment_distance" in task_info:
        return float(task_info["assignment_distance"]), ""
    return float(task_info["bar_distance"]), f", heading error {task_info['heading_error']:.2f} rad"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model", help="model.zip of a hier_her run")
    parser.add_argument("--task", default="two_ant_reach_v0", help="the task the model was trained on")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--action-scale", type=float, default=None,
                        help="factor on the primitives' actions (default: the hierarchy's)")
    args = parser.parse_args()
    env = SkillHierarchyEnv(args.task, action_scale=args.action_scale)
    model = SAC.load(args.model, env=env, device="cpu")
    can_flip = [robot for robot in env.task.robots if hasattr(robot, "is_flipped")]
    failed_with_flip = failed = flipped_episodes = 0
    for seed in eval_seeds(args.episodes):
        observation, _ = env.reset(seed=seed)
        done, reached, reached_low_level = False, False, False
        flipped = dict.fromkeys((robot.name for robot in can_flip), False)
        closest, where = np.inf, ""
        while not done:
            action = model.predict(observation, deterministic=True)[0]
            observation, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            reached |= bool(info["is_success"])
            reached_low_level |= bool(info["success_during_interval"])
            for robot in can_flip:
                flipped[robot.name] |= robot.is_flipped(env.task.data)
            distance, detail = closest_approach(info["task_info"])
            if distance < closest:
                closest, where = distance, detail
        any_flip = any(flipped.values())
        flipped_episodes += any_flip
        failed += not reached
        failed_with_flip += (not reached) and any_flip
        ants = [name for name, f in flipped.items() if f]
        shares = info["task_info"].get("contact_impulse_shares")
        print(f"seed {seed}: {'success' if reached else 'failure'} (at a low-level step: "
              f"{reached_low_level}), flipped {ants or 'none'}, closest approach {closest:.3f} m{where}"
              + ("" if shares is None else f", contact shares {np.round(shares, 2).tolist()}"))
    print(f"{args.episodes - failed}/{args.episodes} successes; {flipped_episodes} episodes with a flip; "
          f"{failed_with_flip} of {failed} failures had a flip")
    env.close()


if __name__ == "__main__":
    main()
