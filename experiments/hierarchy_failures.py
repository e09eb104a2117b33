"""Why does a trained meta policy fail? Per evaluation episode: success, flips, closest approach.

Runs a saved `baselines.hier_her` model (or, with ``--method flat_her``, a `baselines.flat_her`
one) on its task on the trainers' fixed evaluation seeds (deterministic actions, as a trainer's
`--model` does) and prints, for every episode:

* whether it succeeded at the end of some skill interval, and at some low-level step;
* which ants were ever on their backs (`Ant.is_flipped`, read after every skill interval, or
  every step for the flat model);
* the closest approach: on two_ant_reach_v0 the smallest ``assignment_distance`` (both goals,
  best assignment of ants to goals); on the bar pushes the smallest ``bar_distance``, with the
  ``heading_error`` there, and the robots' shares of the contact impulse at the episode's end;

then how many failed episodes had a flip.

    python experiments/hierarchy_failures.py --model runs/hier_her/two_ant_reach_v0_s0/model.zip
        [--task two_ant_reach_v0] [--episodes 20] [--action-scale A] [--method flat_her]
        [--primitives primitives/weights/arm_object.pt] [--skill-interval 10]
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Literal

import numpy as np
import tyro

import coopskill_envs
from baselines.envs.goal_env import JointActionGoalEnv
from baselines.envs.hierarchy import SkillHierarchyEnv
from baselines.run.evaluation import evaluate
from baselines.sac.sac_her import ALGORITHMS, saved_algorithm
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


@dataclasses.dataclass
class EpisodeRecord:
    """What one evaluation episode did, gathered step by step."""

    flipped: dict[str, bool]
    """per robot that can flip: whether it was ever on its back"""
    reached: bool = False
    """success at the end of some skill interval"""
    reached_low_level: bool = False
    """success at some low-level step"""
    closest: float = np.inf
    """smallest distance to the goal over the episode, m"""
    where: str = ""
    """what to print beside the closest approach"""
    shares: list[float] | None = None
    """the robots' contact-impulse shares at the episode's last step, where the task has them"""


def closest_approach(task_info: dict) -> tuple[float, str]:
    """The distance to minimise over an episode and what to print beside it."""
    if "assignment_distance" in task_info:
        return float(task_info["assignment_distance"]), ""
    return float(task_info["bar_distance"]), f", heading error {task_info['heading_error']:.2f} rad"


@dataclasses.dataclass
class FailuresConfig:
    """Which saved model to run, and on what."""

    model: Path
    """model.zip of a hier_her run (or of a flat_her run, with --method flat_her)"""
    task: str = "two_ant_reach_v0"
    """the task the model was trained on"""
    episodes: int = 20
    """how many evaluation episodes (the trainers' fixed seeds)"""
    action_scale: float | None = None
    """factor on the primitives' actions; None: the hierarchy's"""
    primitives: str | None = None
    """skill primitive (policy.pt) the hierarchy ran over; None: the shipped primitive per robot"""
    skill_interval: int = 10
    """the hierarchy's skill interval, env steps"""
    method: Literal["hier_her", "flat_her"] = "hier_her"
    """the trainer that saved the model"""

    def __post_init__(self) -> None:
        coopskill_envs.check_env_name(self.task)
        if self.episodes < 1 or self.skill_interval < 1:
            raise ValueError(f"--episodes and --skill-interval must be >= 1, got {self.episodes}, "
                             f"{self.skill_interval}")
        if self.method == "flat_her" and (self.action_scale is not None or self.primitives is not None):
            raise ValueError("--action-scale and --primitives apply to --method hier_her only, "
                             "got --method flat_her")


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(FailuresConfig, args=argv, description=__doc__,
                        prog="python experiments/hierarchy_failures.py")
    print(f"machine: {machine_line()}")
    if args.method == "hier_her":
        env = SkillHierarchyEnv(args.task, primitives=args.primitives, action_scale=args.action_scale,
                                skill_interval=args.skill_interval)
    else:
        env = JointActionGoalEnv(args.task)
    # SAC or TQC, whichever saved it.
    model = ALGORITHMS[saved_algorithm(args.model)][0].load(args.model, env=env, device="cpu")
    can_flip = [robot for robot in env.task.robots if hasattr(robot, "is_flipped")]
    records: dict[int, EpisodeRecord] = {}

    def record_step(seed: int, info: dict) -> None:
        record = records.setdefault(seed, EpisodeRecord(dict.fromkeys((r.name for r in can_flip), False)))
        record.reached |= bool(info["is_success"])
        record.reached_low_level |= bool(info["success_during_interval"])
        for robot in can_flip:
            record.flipped[robot.name] |= robot.is_flipped(env.task.data)
        distance, detail = closest_approach(info["task_info"])
        if distance < record.closest:
            record.closest, record.where = distance, detail
        record.shares = info["task_info"].get("contact_impulse_shares")

    evaluate(lambda obs: model.predict(obs, deterministic=True)[0], env, episodes=args.episodes,
             on_step=record_step)
    env.close()
    for seed, record in records.items():
        ants = [name for name, flipped in record.flipped.items() if flipped]
        print(f"seed {seed}: {'success' if record.reached else 'failure'} (at a low-level step: "
              f"{record.reached_low_level}), flipped {ants or 'none'}, closest approach "
              f"{record.closest:.3f} m{record.where}"
              + ("" if record.shares is None else f", contact shares {np.round(record.shares, 2).tolist()}"))
    failures = [r for r in records.values() if not r.reached]
    with_flip = [r for r in records.values() if any(r.flipped.values())]
    print(f"{len(records) - len(failures)}/{len(records)} successes; {len(with_flip)} episodes with a flip; "
          f"{sum(any(r.flipped.values()) for r in failures)} of {len(failures)} failures had a flip")


if __name__ == "__main__":
    run_main(main)
