"""How well could *any* meta policy do on two_ant_reach_v0 with a given set of ant primitives?

A planner with simulator access (an upper-bound reference, not a baseline a learner could be): at
each skill choice it tries ``--directions`` skills evenly spread on the unit circle, simulating
one skill interval from a copy of the current state for each (both ants holding that skill),
and gives each ant the skill that ended it closest to its own goal (goals are given to ants once
per episode, by the shorter total distance). Success is counted exactly as the trainers'
evaluation counts it (`baselines.run.evaluation.evaluate`, the same fixed seeds): the task's success
at the end of some skill interval.

It separates the two reasons a hierarchy can fail: if this planner fails too, the primitives
cannot do the task at that interval (e.g. the ants flip when skills switch); if it succeeds,
what is missing is meta-level learning.

    python experiments/skill_oracle.py [--primitives PATH] [--skill-interval 10] [--directions 12]
        [--episodes 20]
"""

from __future__ import annotations

import dataclasses
import itertools
import time

import mujoco
import numpy as np
import tyro

from baselines.envs.hierarchy import SkillHierarchyEnv
from baselines.run.evaluation import evaluate
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


class OneIntervalPlanner:
    """Greedy one-interval look-ahead over skill directions, by simulation from copies."""

    def __init__(self, env: SkillHierarchyEnv, directions: int) -> None:
        self.env = env
        (scale,) = set(env.action_scales.values())  # both ants share one primitive and its scale
        self.scratch = SkillHierarchyEnv(
            env.task.metadata["name"], skill_interval=env.skill_interval,
            primitives=dict(env.policies), action_scale=scale,
        )
        angles = np.linspace(0.0, 2.0 * np.pi, directions, endpoint=False)
        self.skills = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        self._episode_goals: bytes | None = None
        self._assignment: tuple[int, int] = (0, 1)

    def _restore_scratch(self) -> None:
        real, copy = self.env.task, self.scratch.task
        mujoco.mj_copyData(copy.data, copy.model, real.data)
        copy.goals = real.goals.copy()
        copy._cycle, copy.agents = real._cycle, list(real.agents)
        copy._warning_counts = real._warning_counts
        self.scratch._observations = {k: v.copy() for k, v in self.env._observations.items()}
        self.scratch._low_level_steps = self.env._low_level_steps

    def __call__(self, observation: dict) -> np.ndarray:
        goals = observation["desired_goal"].reshape(2, 2)
        ants = observation["achieved_goal"].reshape(2, 2)
        if goals.tobytes() != self._episode_goals:  # a new episode: give each ant a goal
            self._episode_goals = goals.tobytes()
            self._assignment = min(
                itertools.permutations(range(2)),
                key=lambda p: sum(np.linalg.norm(ants[i] - goals[p[i]]) for i in range(2)),
            )
        ends = []
        for skill in self.skills:
            self._restore_scratch()
            result, *_ = self.scratch.step(np.concatenate([skill, skill]))
            ends.append(result["achieved_goal"].reshape(2, 2))
        ends = np.stack(ends)
        choice = [
            self.skills[int(np.argmin(np.linalg.norm(ends[:, i] - goals[self._assignment[i]], axis=1)))]
            for i in range(2)
        ]
        return np.concatenate(choice)


@dataclasses.dataclass
class OracleConfig:
    """Settings of the planner's evaluation on two_ant_reach_v0."""

    primitives: str | None = None
    """the ant's skill primitive (policy.pt); None: the shipped one"""
    skill_interval: int = 10
    """env steps per skill choice"""
    directions: int = 12
    """skills tried per choice, evenly spread on the unit circle"""
    episodes: int = 20
    """how many evaluation episodes (the trainers' fixed seeds)"""
    action_scale: float | None = None
    """factor on the primitives' actions; None: the hierarchy's"""

    def __post_init__(self) -> None:
        for flag, value in (("--skill-interval", self.skill_interval), ("--directions", self.directions),
                            ("--episodes", self.episodes)):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1, got {value}")


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(OracleConfig, args=argv, description=__doc__,
                        prog="python experiments/skill_oracle.py")
    print(f"machine: {machine_line()}")
    env = SkillHierarchyEnv("two_ant_reach_v0", primitives=args.primitives,
                            skill_interval=args.skill_interval, action_scale=args.action_scale)
    planner = OneIntervalPlanner(env, args.directions)
    start = time.perf_counter()
    result = evaluate(planner, env, episodes=args.episodes)
    print(
        f"planner over {args.primitives or 'the shipped ant primitive'}, d = {args.skill_interval}, "
        f"action scale {env.action_scales[env.task.possible_agents[0]]}, "
        f"{args.directions} directions, {result.episodes} episodes: success {result.success_rate:.2f}, "
        f"at episode end {result.final_success_rate:.2f} ({time.perf_counter() - start:.0f} s)"
    )


if __name__ == "__main__":
    run_main(main)
