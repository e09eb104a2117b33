"""How far do the robots move the bar? Per episode, its centre's largest travel and largest turn.

Runs the hierarchy (`baselines.envs.hierarchy.SkillHierarchyEnv`) on a bar push with uniform random
skills, a new one per robot every skill interval (or, with ``--model``, a saved `baselines.hier_her`
model's deterministic choices), on the trainers' fixed evaluation seeds, and prints per episode
the largest distance of the bar's centre from its start and the largest heading change (modulo
pi) over the episode, beside the goal's, and whether the goal was reached (the task's success at
the end of some skill interval); then the success rate and the shares of episodes past
``--travel`` metres and ``--turn`` radians. ``--goal-fraction F`` replaces the task's goals with a
goal curriculum's at fraction F (`baselines.envs.goal_curriculum`, held there; with
``--heading-lead``), to measure how often goals nearer the start are reached. It tells which
part of a goal the robots' skills produce unaided: on the ant gate the gate turns far more easily
than it travels (docs/history.md, "The goal curriculum on the v2 bar pushes").

    python experiments/bar_motion.py --task two_ant_bar_push_v2 --primitives L.pt --action-scale 0.6
        [--episodes 20] [--skill-interval 10] [--model runs/hier_her/two_ant_bar_push_v2_s0/model.zip]
        [--goal-fraction 0 --heading-lead 1]
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import tyro

import coopskill_envs
from baselines.envs.goal_curriculum import GoalCurriculum, check_task_fits
from baselines.envs.hierarchy import SkillHierarchyEnv
from baselines.run.evaluation import eval_seeds
from baselines.sac.sac_her import ALGORITHMS, saved_algorithm
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line
from coopskill_envs.tasks.bar import heading_offset


@dataclasses.dataclass
class BarMotionConfig:
    """What to run, on which bar push."""

    task: str = "two_ant_bar_push_v2"
    """a bar push (its goal is a bar pose)"""
    primitives: str | None = None
    """skill primitive (policy.pt or a shipped name) of every robot; None: the shipped one per robot"""
    action_scale: float | None = None
    """factor on the primitives' actions; None: the hierarchy's"""
    skill_interval: int = 10
    """low-level env steps per skill choice"""
    episodes: int = 20
    """episodes, on the trainers' fixed evaluation seeds"""
    model: Path | None = None
    """a hier_her model.zip to choose the skills (None: uniform random skills)"""
    travel: float = 0.45
    """the travel, metres, whose share of episodes is printed"""
    turn: float = 0.15
    """the heading change, radians, whose share of episodes is printed"""
    goal_fraction: float | None = None
    """the goals of a goal curriculum held at this fraction, in [0, 1] (None: the task's goals)"""
    heading_lead: float = 0.0
    """with --goal-fraction: how far the heading's fraction runs ahead of the centre's, in [0, 1]"""

    def __post_init__(self) -> None:
        coopskill_envs.check_env_name(self.task)
        check_task_fits(self.task)  # a bar push
        if self.episodes < 1 or self.skill_interval < 1:
            raise ValueError(f"--episodes and --skill-interval must be >= 1, got {self.episodes}, "
                             f"{self.skill_interval}")
        self.curriculum()  # a ValueError naming the bad value

    def curriculum(self) -> GoalCurriculum | None:
        """A goal curriculum that stays at --goal-fraction (its window is longer than the run, so it
        is never raised), or None."""
        if self.goal_fraction is None:
            return None
        try:
            return GoalCurriculum(start=self.goal_fraction, heading_lead=self.heading_lead, promote_at=1.0,
                                  window=self.episodes + 1)
        except ValueError as error:
            raise ValueError(f"--goal-fraction / --heading-lead: {error}") from None


def episode_motion(env: SkillHierarchyEnv, choose, seed: int) -> tuple[float, float, float, float, bool]:
    """``(largest travel, largest turn, goal distance, goal turn, reached)`` of one episode from
    ``seed``."""
    observation, _ = env.reset(seed=seed)
    start, goal = env.task.bar_pose(), env.task.goal_pose
    travel = turn = 0.0
    done = reached = False
    while not done:
        observation, reward, terminated, truncated, _ = env.step(choose(observation))
        reached |= reward > 0
        pose = env.task.bar_pose()
        travel = max(travel, math.hypot(pose[0] - start[0], pose[1] - start[1]))
        turn = max(turn, abs(heading_offset(start[2], pose[2])))
        done = terminated or truncated
    goal_distance = math.hypot(goal[0] - start[0], goal[1] - start[1])
    return travel, turn, goal_distance, heading_offset(start[2], goal[2]), reached


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(BarMotionConfig, args=argv, description=__doc__,
                        prog="python experiments/bar_motion.py")
    print(f"machine: {machine_line()}")
    env = SkillHierarchyEnv(args.task, primitives=args.primitives, action_scale=args.action_scale,
                            skill_interval=args.skill_interval, goal_curriculum=args.curriculum())
    if args.model is None:
        rng = np.random.default_rng(0)
        choose = lambda _: rng.uniform(-1.0, 1.0, env.action_space.shape)  # noqa: E731
    else:
        model = ALGORITHMS[saved_algorithm(args.model)][0].load(args.model, env=env, device="cpu")
        choose = lambda observation: model.predict(observation, deterministic=True)[0]  # noqa: E731
    motions = []
    for seed in eval_seeds(args.episodes):
        travel, turn, goal_distance, goal_turn, reached = episode_motion(env, choose, seed)
        motions.append((travel, turn, reached))
        print(f"seed {seed}: largest travel {travel:.3f} m, largest turn {turn:.3f} rad "
              f"(goal {goal_distance:.2f} m, {goal_turn:+.2f} rad){', reached' if reached else ''}")
    env.close()
    travels, turns, reached = np.array(motions).T
    chooser = "random skills" if args.model is None else args.model
    goals = ("the task's goals" if args.goal_fraction is None else
             f"goals at fraction {args.goal_fraction} (heading lead {args.heading_lead})")
    print(f"{args.task}, {chooser}, {goals}: success {reached.mean():.2f}; "
          f"mean largest travel {travels.mean():.3f} m, beyond {args.travel} m "
          f"in {np.mean(travels > args.travel):.2f} of episodes; mean largest turn {turns.mean():.3f} rad, "
          f"beyond {args.turn} rad in {np.mean(turns > args.turn):.2f}")


if __name__ == "__main__":
    run_main(main)
