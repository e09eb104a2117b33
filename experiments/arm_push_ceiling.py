"""How many box cells can an arm cover at all? A scripted pusher that knows the box, as a ceiling.

The issue's target for the arm primitive is a box coverage of 5x that of random actions (48
rollouts, 0.1 m cells). The gripper's target is clipped to the Fetch workspace (0.4 m x 0.4 m,
`coopskill_envs.robots.fetch.FETCH_WORKSPACE`), so the box can only be pushed a few cm beyond
it. This runs the coverage protocol of `python -m primitives.evaluate --robot arm --max-cycles 100`
(the same skills z and reset seeds) with a scripted pusher in place of the primitive: for each z
it goes behind the box (over it if needed) and pushes it along z until the episode ends. It
prints its coverage beside random actions', measured in the same run.

    python experiments/arm_push_ceiling.py [--episodes 48] [--max-cycles 100] [--seed 0]
"""

from __future__ import annotations

import dataclasses
import sys

import gymnasium
import numpy as np

import coopskill_envs
from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from primitives import objectives
from primitives.evaluate import evaluate
from primitives.rollout import coverage

#: Grip-site heights of the push (fingertips at the box's height) and of a pass over the box, m.
_LOW, _HIGH = 0.44, 0.52
#: How far behind the box centre the push starts, m; how close counts as there, m.
_BEHIND, _THERE = 0.075, 0.015


def scripted_push(box: np.ndarray, grip: np.ndarray, direction: np.ndarray, pushing: bool):
    """One action towards pushing the box along ``direction``; and whether the push has begun."""
    behind = box[:2] - _BEHIND * direction
    if pushing or np.linalg.norm(grip[:2] - behind) <= _THERE:
        target = np.array([*(grip[:2] + 0.05 * direction), _LOW])
        return np.clip((target - grip) / 0.05, -1.0, 1.0), True
    near_box = np.linalg.norm(grip[:2] - box[:2]) < 0.1
    # Near the box and low: rise first; once high (or away from the box), go to the start point.
    z = _HIGH if near_box or grip[2] > _LOW + 0.03 else _LOW
    xy = behind if grip[2] > _HIGH - 0.03 or not near_box else grip[:2]
    target = np.array([*xy, _LOW if np.linalg.norm(grip[:2] - behind) < 0.03 else z])
    return np.clip((target - grip) / 0.05, -1.0, 1.0), False


@dataclasses.dataclass
class CeilingConfig:
    """The coverage protocol of ``primitives.evaluate --robot arm``."""

    episodes: int = 48
    """how many episodes, one skill each"""
    max_cycles: int = 100
    """episode length, env steps"""
    seed: int = 0
    """seed of the skills and resets (the draws of primitives.evaluate)"""

    def __post_init__(self) -> None:
        check_seed("--seed", self.seed)
        for flag, value, unit in (("--episodes", self.episodes, "episodes"),
                                  ("--max-cycles", self.max_cycles, "env steps")):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 ({unit}), got {value}")


def main(argv: list[str] | None = None) -> None:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, {"--steps": "--max-cycles"})
    with usage_errors_on_one_line():
        args = tyro.cli(CeilingConfig, args=argv, description=__doc__,
                        prog="python experiments/arm_push_ceiling.py")
    print(f"machine: {machine_line()}")
    coopskill_envs.register_skill_envs()
    rng = np.random.default_rng(args.seed)  # the draws of primitives.evaluate, in its order
    skills = objectives.sample_skills(rng, args.episodes, 2)
    seeds = rng.integers(0, 2**31, args.episodes)
    env = gymnasium.make("coopskill/ArmSkill-v0").unwrapped
    paths = np.zeros((args.episodes, args.max_cycles + 1, 2))
    for k, (z, seed) in enumerate(zip(skills, seeds)):
        direction = np.asarray(z, dtype=np.float64) / np.linalg.norm(z)
        _, info = env.reset(seed=int(seed))
        paths[k, 0] = info["box_xy"]
        pushing = False
        for t in range(args.max_cycles):
            action, pushing = scripted_push(info["box_pos"], info["grip_pos"], direction, pushing)
            *_, info = env.step(action)
            paths[k, t + 1] = info["box_xy"]
    scripted = coverage(paths, 0.1)
    random = evaluate("arm", None, rollouts=args.episodes, steps=args.max_cycles, seed=args.seed)["coverage"]
    displacement = np.linalg.norm(paths[:, -1] - paths[:, 0], axis=1).mean()
    print(f"scripted pusher: {scripted} cells of 0.1 m (mean box displacement {displacement:.3f} m); "
          f"random actions: {random}; ratio {scripted / random:.1f}x")


if __name__ == "__main__":
    run_main(main)
