"""Why does a trained reach meta policy fail? Per evaluation episode: success, flips, closest approach.

Runs a saved `baselines.hier_her` model on two_ant_reach_v0 on the trainers' fixed evaluation
seeds (deterministic actions, as `--eval` does) and prints, for every episode, whether it
succeeded at the end of some skill interval, which ants were ever on their backs (`Ant.is_flipped`,
read after every skill interval) and the smallest ``assignment_distance``
(both goals, best assignment of ants to goals), then how many failed episodes had a flip.

    python benchmarks/hierarchy_failures.py runs/hier_her/two_ant_reach_v0_s0/model.zip [--episodes 20]
        [--action-scale A]
"""

from __future__ import annotations

import argparse

import numpy as np
from stable_baselines3 import SAC

from baselines.evaluation import eval_seeds
from baselines.hierarchy import SkillHierarchyEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model", help="model.zip of a hier_her run on two_ant_reach_v0")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--action-scale", type=float, default=None,
                        help="factor on the primitives' actions (default: the hierarchy's)")
    args = parser.parse_args()
    env = SkillHierarchyEnv("two_ant_reach_v0", action_scale=args.action_scale)
    model = SAC.load(args.model, env=env, device="cpu")
    failed_with_flip = failed = flipped_episodes = 0
    for seed in eval_seeds(args.episodes):
        observation, _ = env.reset(seed=seed)
        done, reached, flipped, closest = False, False, dict.fromkeys(env.task.possible_agents, False), np.inf
        while not done:
            action = model.predict(observation, deterministic=True)[0]
            observation, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            reached |= bool(info["is_success"])
            for robot in env.task.robots:
                flipped[robot.name] |= robot.is_flipped(env.task.data)
            closest = min(closest, float(info["task_info"]["assignment_distance"]))
        any_flip = any(flipped.values())
        flipped_episodes += any_flip
        failed += not reached
        failed_with_flip += (not reached) and any_flip
        ants = [agent for agent, f in flipped.items() if f]
        print(f"seed {seed}: {'success' if reached else 'failure'}, flipped {ants or 'none'}, "
              f"closest assignment distance {closest:.2f} m")
    print(f"{args.episodes - failed}/{args.episodes} successes; {flipped_episodes} episodes with a flip; "
          f"{failed_with_flip} of {failed} failures had a flip")
    env.close()


if __name__ == "__main__":
    main()
