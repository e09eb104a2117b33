"""Record the two robots' planner's successful episodes on training-side seeds, as demonstrations
for the learners' start curriculum (`baselines.envs.start_curriculum`, ``--demos`` of the SAC + HER
trainers).

Each episode is planned as ``experiments/bar_planner.py --robots both`` plans it (the same
planner, `make_planner`, over its pushes or the primitives' skills), on the seeds
``DEMO_SEED_BASE + i`` (no evaluation or validation seed among them), and stopped at its first
success. A successful one is kept as its seed and every robot's low-level actions up to that step,
after a check that stepping them again from the seed's reset (``task.step_rows``, as the start
curriculum does) succeeds at that very step. The file records the command, the planner's settings
and the machine.

    python experiments/record_demos.py --task two_manipulator_bar_push_v2 --episodes 50 \\
        --demos demos/two_manipulator_bar_push_v2.zip
    python experiments/record_demos.py --task two_ant_bar_push_v2 --episodes 10 --action-scale 0.6 \\
        --demos demos/two_ant_bar_push_v2.zip
"""

from __future__ import annotations

import dataclasses
import pathlib
import sys
import time
from typing import Literal

import numpy as np
import tyro
from bar_planner import PlannerConfig, make_planner, make_task  # the sibling script: the same planner

from baselines.envs.start_curriculum import DEMO_SEED_BASE, Demo, DemoSet, save_demos
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.machine import machine_line


@dataclasses.dataclass
class RecordConfig:
    """Which planner records how many episodes of which task, into which file."""

    demos: pathlib.Path
    """the demonstrations file to write (a zip; baselines.envs.start_curriculum.save_demos)"""
    task: str = "two_manipulator_bar_push_v2"
    """a bar task"""
    episodes: int = 20
    """episodes planned, on seeds DEMO_SEED_BASE + 0 .. episodes - 1 (the successful ones are kept)"""
    over: Literal["pushes", "skills"] = "pushes"
    """the planner's macros: pushes (the arms' pushes, the ants' gaits) or skills (the primitives')"""
    action_scale: float | None = None
    """factor on every robot's actions (the planner's --action-scale; the ant gate's card uses 0.6)"""
    beam: int | None = None
    """the planner's --beam (default: its own)"""

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes must be >= 1, got {self.episodes}")


class _Recorder:
    """Records the real env's actions, in agent order, and ends its episode at the first success
    (the planner's loops run while the env has agents)."""

    def __init__(self, env) -> None:
        self.env, self.rows, self.success_step = env, [], None
        self._step = env.step
        env.step = self.step

    def start(self) -> None:
        self.rows, self.success_step = [], None

    def step(self, actions):
        env = self.env
        self.rows.append(np.stack([np.asarray(actions[a], dtype=np.float64) for a in env.possible_agents]))
        result = self._step(actions)
        if result[-1][env.possible_agents[0]]["is_success"] and self.success_step is None:
            self.success_step = len(self.rows)
            env.agents = []
        return result


def replays_to_success(task, demo: Demo) -> bool:
    """Whether stepping ``demo``'s actions from its seed's reset succeeds first at its last step."""
    task.reset(seed=demo.seed)
    for i, rows in enumerate(demo.actions):
        success, _, _ = task.step_rows(rows)
        if success:
            return i == len(demo.actions) - 1
    return False


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(RecordConfig, args=argv, description=__doc__,
                          prog="python experiments/record_demos.py")
    planner_args = PlannerConfig(task=config.task, robots="both", over=config.over, episodes=config.episodes,
                                 action_scale=config.action_scale, beam=config.beam)
    env = make_task(config.task, {})
    planner, beam = make_planner(env, planner_args)
    recorder = _Recorder(env)
    check = make_task(config.task, {})
    demos, start = [], time.perf_counter()
    for seed in range(DEMO_SEED_BASE, DEMO_SEED_BASE + config.episodes):
        recorder.start()
        result = planner.run_episode(seed=seed)
        kept = False
        if recorder.success_step is not None:
            demo = Demo(seed, np.array(recorder.rows[: recorder.success_step]))
            kept = replays_to_success(check, demo)
            if kept:
                demos.append(demo)
        print(f"seed {seed}: success at step {recorder.success_step}, replayed {'yes' if kept else 'no'}, "
              f"{result.simulated_steps} steps simulated", flush=True)
    wall = time.perf_counter() - start
    given = sys.argv[1:] if argv is None else argv
    source = {"command": " ".join(["python", "experiments/record_demos.py", *given]),
              "planner": dataclasses.asdict(planner_args) | {"beam": beam}, "machine": machine_line(),
              "episodes_planned": config.episodes, "wall_time_s": round(wall, 1)}
    config.demos.parent.mkdir(parents=True, exist_ok=True)
    save_demos(config.demos, DemoSet(config.task, {}, tuple(demos), source))
    print(f"{config.task}: {len(demos)} of {config.episodes} planned episodes kept as demonstrations "
          f"(median success step {np.median([d.success_step for d in demos]) if demos else None}) in "
          f"{wall:.0f} s; written to {config.demos}")


if __name__ == "__main__":
    run_main(main)
