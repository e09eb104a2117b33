"""How often does an ant primitive fall on its back when its skill keeps changing?

The hierarchy switches every ant's skill every ``skill_interval`` steps; a primitive that was only
ever trained with one skill per episode may flip the ant when asked to turn at speed, and a
flipped ant ends a reach episode in practice. This runs ``--episodes`` episodes of
``--max-cycles`` env steps in the single-ant skill env, drawing a fresh skill uniformly on the circle every
``--switch-every`` steps (seeded), and prints in how many the ant flipped and when, and how far
the torso moved per skill.

    python experiments/skill_flips.py [--primitives PATH] [--switch-every 10] [--episodes 16]
        [--max-cycles 500] [--action-scale 1.0]
"""

from __future__ import annotations

import dataclasses
import sys

import gymnasium
import numpy as np

import coopskill_envs
import primitives
from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.ant import Ant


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
                heading = env.robot.heading(env.data)  # where a heading-frame skill starts
            seen = observation
            if getattr(policy, "frame", WORLD_FRAME) != WORLD_FRAME:
                seen = Ant.to_heading_frame(observation[None], np.array([heading]))[0]
            observation, _, _, _, info = env.step(action_scale * policy(seen, z))
            if info["flipped"] and first is None:
                first = t
            if (t + 1) % switch_every == 0 and first is None:
                moves.append(float(np.linalg.norm(info["torso_xy"] - segment_start)))
        firsts.append(first)
    env.close()
    return firsts, float(np.mean(moves))


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--policy": "--primitives", "--steps": "--max-cycles"}


@dataclasses.dataclass
class FlipsConfig:
    """Settings of the skill-switching rollouts."""

    primitives: str = "ant"
    """the ant's skill primitive: a policy.pt, or 'ant' for the shipped one"""
    switch_every: int = 10
    """env steps between fresh skills"""
    episodes: int = 16
    """how many episodes"""
    max_cycles: int = 500
    """episode length, env steps (reach's episode)"""
    seed: int = 0
    """seed of the skills; episode k is reset with seed + k"""
    action_scale: float = 1.0
    """factor on the primitive's actions"""

    def __post_init__(self) -> None:
        check_seed("--seed", self.seed)
        for flag, value, unit in (("--switch-every", self.switch_every, "env steps"),
                                  ("--episodes", self.episodes, "episodes"),
                                  ("--max-cycles", self.max_cycles, "env steps")):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 ({unit}), got {value}")


def main(argv: list[str] | None = None) -> None:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(FlipsConfig, args=argv, description=__doc__, prog="python experiments/skill_flips.py")
    print(f"machine: {machine_line()}")
    firsts, move = flip_steps(primitives.load(args.primitives), switch_every=args.switch_every,
                              rollouts=args.episodes, steps=args.max_cycles, seed=args.seed,
                              action_scale=args.action_scale)
    flipped = [f for f in firsts if f is not None]
    print(f"{args.primitives} (actions x {args.action_scale}): skill switched every {args.switch_every} "
          f"steps, flipped in {len(flipped)} of {args.episodes} episodes of {args.max_cycles} steps "
          f"(first flip at steps {sorted(flipped)}); mean move per skill while upright {move:.2f} m")


if __name__ == "__main__":
    run_main(main)
