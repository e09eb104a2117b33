"""How often does an ant primitive fall on its back when its skill keeps changing?

The hierarchy switches every ant's skill every ``skill_interval`` steps; a primitive that was only
ever trained with one skill per episode may flip the ant when asked to turn at speed, and a
flipped ant ends a reach episode in practice. This runs ``--rollouts`` episodes of ``--steps``
steps in the single-ant skill env, drawing a fresh skill uniformly on the circle every
``--switch-every`` steps (seeded), and prints in how many the ant flipped and when, and how far
the torso moved per skill.

    python experiments/skill_flips.py [--policy PATH] [--switch-every 10] [--rollouts 16] [--steps 500]
        [--action-scale 1.0]
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import coopskill_envs
import primitives
from coopskill_envs.core.machine import machine_line


def flip_steps(policy, *, switch_every: int, rollouts: int, steps: int, seed: int,
               action_scale: float = 1.0) -> tuple[list[int | None], float]:
    """The first step at which the ant was flipped in each rollout (None: never), and the mean
    distance the torso moved over one skill's ``switch_every`` steps while upright, metres. The
    policy's actions are multiplied by ``action_scale`` (as `baselines.envs.hierarchy` can)."""
    coopskill_envs.register_skill_envs()
    env = gymnasium.make("coopskill/AntSkill-v0", max_episode_steps=steps + 1).unwrapped
    rng = np.random.default_rng(seed)
    firsts: list[int | None] = []
    moves: list[float] = []
    for episode in range(rollouts):
        observation, info = env.reset(seed=seed + episode)
        first = None
        for t in range(steps):
            if t % switch_every == 0:
                z = rng.standard_normal(2)
                z /= np.linalg.norm(z)
                segment_start = info["torso_xy"]
            observation, _, _, _, info = env.step(action_scale * policy(observation, z))
            if info["flipped"] and first is None:
                first = t
            if (t + 1) % switch_every == 0 and first is None:
                moves.append(float(np.linalg.norm(info["torso_xy"] - segment_start)))
        firsts.append(first)
    env.close()
    return firsts, float(np.mean(moves))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--policy", default="ant", help="policy.pt, or 'ant' for the shipped one")
    parser.add_argument("--switch-every", type=int, default=10, help="steps between fresh skills")
    parser.add_argument("--rollouts", type=int, default=16)
    parser.add_argument("--steps", type=int, default=500, help="steps per rollout (reach's episode)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--action-scale", type=float, default=1.0, help="factor on the policy's actions")
    args = parser.parse_args()
    print(f"machine: {machine_line()}")
    firsts, move = flip_steps(primitives.load(args.policy), switch_every=args.switch_every,
                              rollouts=args.rollouts, steps=args.steps, seed=args.seed,
                              action_scale=args.action_scale)
    flipped = [f for f in firsts if f is not None]
    print(f"{args.policy} (actions x {args.action_scale}): skill switched every {args.switch_every} "
          f"steps, flipped in {len(flipped)} of {args.rollouts} rollouts of {args.steps} steps "
          f"(first flip at steps {sorted(flipped)}); mean move per skill while upright {move:.2f} m")


if __name__ == "__main__":
    main()
