"""Coverage of skill primitives: ``python -m primitives.evaluate --robot ant [--primitives PATH]``.

Runs ``--episodes`` deterministic episodes of ``--max-cycles`` env steps, each with a skill z drawn
uniformly on the unit sphere, and counts the unique cells visited (METRA's "policy state
coverage" for the ant: 1 m x 1 m cells of the torso's x-y; CSD's object coverage for the arm:
0.1 m cells of the box's x-y; the ant's sled with ``--with-object``: 0.5 m cells of its travel from
its start, and in how many of 8 compass sectors it ended at least one cell away,
``directions_reached_of_8``, counted too for the arm's box with the object in the policy's view);
for a robot that can fall over (the ant), the fraction of episodes in which it never did,
``upright_fraction``. Writes a trajectory plot (colour = direction of z)
and, with ``--json``, the figures.

``--speed`` adds the speed probe (`primitives.probes.speed_figures`: the travel at |z| = 0, 0.5
and 1 over 8 directions and start seeds of its own, ``--probe-seed``, and for a primitive of the
ball the fit of the realised ||dphi|| against |z|), ``--stop`` the stop probe on the robot's v2 bar
task (`primitives.probes.stop_figures`: with the bar moving at the end of a skill interval, how
often z = 0 for every robot leaves it at rest after one and two intervals, against zero low-level
actions from the same state).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Literal

import numpy as np
import torch

from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.robot_spec import WORLD_FRAME
from primitives import objectives
from primitives.policy import SkillPolicy, load
from primitives.probes import STOP_TASKS, speed_figures, stop_figures
from primitives.robots import ROBOTS, robot_spec
from primitives.rollout import (
    PolicyFn,
    binned_positions,
    coverage,
    directions_reached,
    make_env,
    rollout,
)


def random_policy(action_size: int, rng: np.random.Generator) -> PolicyFn:
    """Uniform random actions, the baseline the primitives are compared with."""
    return lambda obs, z: rng.uniform(-1.0, 1.0, (len(obs), action_size))


def evaluate(
    robot: str, policy: SkillPolicy | None, *, rollouts: int = 48, steps: int = 200, seed: int = 0,
    skill_dim: int = 2, parallel: int = 16, with_object: bool | None = None,
    object_bearing_range: tuple[float, float] | None = None, object_friction: float | None = None,
    object_mass: float | None = None, start_heading: float | None = None,
    start_heading_range: tuple[float, float] | None = None, object_distance: float | None = None,
    speed: bool = False, speed_start_seeds: int = 6, probe_seed: int = 1,
) -> dict:
    """Roll out ``policy`` (None: uniform random actions) and return its coverage and paths.

    ``with_object``: run in the skill env with its object (``observe_object``), whose coverage
    bins the object (`RobotSpec.coverage_for`); None: exactly where the policy observes one. A
    policy that sees only its proprioception acts there on the observation's first entries.
    ``object_bearing_range``: where the object starts (radians around the robot; None: the skill
    env's default, the ant's sled ahead), ``object_friction`` its floor friction coefficient and
    ``object_mass`` its mass (None: the env's), with the object only; ``start_heading``: which
    way the robot faces at the start (None: the env's default), ``start_heading_range`` a range
    it is drawn from per episode (None: fixed), ``object_distance`` how far the object starts
    (None: the env's). A policy whose file records a frame other than the
    world's acts in a skill env of that frame (``frame``). ``speed``: also the speed probe
    (`primitives.probes.speed_figures`, ``speed_start_seeds`` start states drawn from
    ``probe_seed``, ``steps`` env steps each) under ``"speed"``.
    """
    spec = robot_spec(robot)
    observes = policy is not None and policy.observes_object
    with_object = observes if with_object is None else bool(with_object)
    if observes and not with_object:
        raise ValueError(f"policy observes an object: it needs the {robot}'s skill env with_object")
    if with_object and not spec.object_observation:
        raise ValueError(f"the {robot}'s skill env has no object (with_object)")
    coverage_key, cell, from_start = spec.coverage_for(with_object)
    if policy is not None and policy.robot != robot:
        raise ValueError(f"policy was trained for robot {policy.robot!r}, not {robot!r}")
    torch.set_num_threads(1)
    rng = np.random.default_rng(seed)
    dim = policy.skill_dim if policy is not None else skill_dim
    skills = objectives.sample_skills(rng, rollouts, dim)
    seeds = rng.integers(0, 2**31, rollouts)
    # The env's own skill input unless the policy's fits it (it is only logged here).
    skill_input = None if policy is None or with_object != observes else policy.skill_input
    options = {"object_bearing_range": object_bearing_range, "object_friction": object_friction,
               "object_mass": object_mass, "start_heading": start_heading,
               "start_heading_range": start_heading_range, "object_distance": object_distance,
               "frame": None if policy is None or policy.frame == WORLD_FRAME else policy.frame}
    envs = [make_env(spec, skill_input, with_object, **options) for _ in range(min(parallel, rollouts))]
    act = policy if policy is not None else random_policy(envs[0].action_space.shape[0], rng)
    if policy is not None and policy.obs_size < envs[0].observation_space.shape[0]:
        act = _first_entries(policy, policy.obs_size)
    start = time.perf_counter()
    flipped = np.zeros(rollouts, dtype=bool) if spec.flip_key is not None else None
    positions = rollout(envs, act, skills, steps, coverage_key, seeds, flipped=flipped,
                        flip_key=spec.flip_key)
    travel = {}
    if flipped is not None:  # a robot that can fall over: in how many rollouts it never did
        travel["upright_fraction"] = float(1.0 - flipped.mean())
    if from_start or with_object:  # an object's travel: in which directions it went one cell
        travel["directions_reached_of_8"] = directions_reached(positions, cell)
    if speed:
        if policy is None:
            raise ValueError("the speed probe needs a primitive (not random actions)")
        travel["speed"] = speed_figures(policy, envs, act=act, coverage_key=coverage_key,
                                        steps=steps, start_seeds=speed_start_seeds, seed=probe_seed)
    return {
        "robot": robot, "coverage": coverage(positions, cell, from_start=from_start),
        "with_object": with_object, "object_bearing_range": (
            None if object_bearing_range is None else list(object_bearing_range)),
        "object_friction": object_friction, "object_mass_kg": object_mass,
        "object_distance_m": object_distance,
        "start_heading": start_heading, "start_heading_range": (
            None if start_heading_range is None else list(start_heading_range)),
        "frame": options["frame"] or WORLD_FRAME,
        "cell_m": cell, "from_start": from_start, "rollouts": rollouts, "steps": steps, "seed": seed,
        "mean_final_displacement_m": float(np.linalg.norm(positions[:, -1] - positions[:, 0],
                                                          axis=1).mean()),
        **travel, "wall_time_s": round(time.perf_counter() - start, 1),
        "positions": positions, "skills": skills,
    }


def _first_entries(policy: SkillPolicy, size: int) -> PolicyFn:
    return lambda obs, z: policy(obs[:, :size], z)


def plot(result: dict, path: str | Path, title: str) -> None:
    """Trajectories of the binned x-y, coloured by the angle of z, over the visited cells."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    skills, cell = result["skills"], result["cell_m"]
    positions = binned_positions(result["positions"], cell, from_start=result.get("from_start", False))
    fig, ax = plt.subplots(figsize=(5.5, 5.5), dpi=110)
    cells = np.unique(np.floor(positions.reshape(-1, 2) / cell).astype(int), axis=0)
    for cx, cy in cells:
        ax.add_patch(plt.Rectangle((cx * cell, cy * cell), cell, cell, color="0.88", lw=0))
    hue = (np.arctan2(skills[:, 1], skills[:, 0]) + np.pi) / (2 * np.pi)
    for path_xy, h in zip(positions, hue):
        ax.plot(path_xy[:, 0], path_xy[:, 1], color=plt.cm.hsv(h), lw=1.2)
        ax.plot(*path_xy[-1], "o", color=plt.cm.hsv(h), ms=3)
    ax.set_aspect("equal")
    ax.autoscale_view()
    spec = ROBOTS[result["robot"]]
    label = "object" if result.get("with_object") and spec.object_coverage_key else spec.coverage_label
    ax.set_xlabel(f"{label.split()[0]} x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{title}\ncoverage {result['coverage']} cells of {cell:g} m")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--policy": "--primitives", "--steps": "--max-cycles"}


@dataclasses.dataclass
class EvaluateConfig:
    """Settings of a coverage evaluation."""

    robot: Literal[tuple(sorted(ROBOTS))]  # type: ignore[valid-type]
    """which robot"""
    primitives: str | None = None
    """the skill primitive to evaluate: a policy.pt; None: the robot's shipped primitive; 'random':
    uniform random actions"""
    episodes: int = 48
    """how many episodes, one skill each"""
    max_cycles: int = 200
    """episode length, env steps"""
    seed: int = 0
    """seed of the skills and resets"""
    with_object: bool = False
    """roll out in the skill env with its object and bin the object (the default for a primitive
    that observes one; random actions and proprioceptive primitives then act beside the object)"""
    object_bearing_range: tuple[float, float] | None = None
    """LOW HIGH: where the object starts, radians around the robot (0: ahead); None: the skill
    env's (the ant: -0.5 0.5); with the object only"""
    object_friction: float | None = None
    """the object's floor friction coefficient; None: the skill env's (the ant's sled: 0.0255);
    with the object only"""
    object_mass: float | None = None
    """the object's mass, kg; None: the skill env's (the ant's sled: 5); with the object only"""
    object_distance: float | None = None
    """how far the object's centre starts from the robot's, m; None: the skill env's (the ant's
    sled: 1.5); with the object only"""
    start_heading: float | None = None
    """which way the robot faces at the start, radians (the ant: 0, +x); None: the env's"""
    start_heading_range: tuple[float, float] | None = None
    """LOW HIGH: draw the start heading per episode in this range, radians, the object turned with
    the robot (the ant); None: fixed"""
    plot: Path | None = None
    """trajectory plot PNG to write"""
    json: Path | None = None
    """JSON file for the figures"""
    title: str | None = None
    """plot title; None: the primitive's robot and objective"""
    speed: bool = False
    """also the speed probe: the travel at |z| = 0, 0.5 and 1 (8 directions x --speed-start-seeds
    start states, --max-cycles env steps each) and, for a primitive of the ball, the fit of the
    realised ||dphi|| against |z|"""
    speed_start_seeds: int = 6
    """start states per direction and length of the speed probe"""
    stop: bool = False
    """also the stop probe on the robot's v2 bar task (its skill interval: the arm's 5 steps, the
    ant's 10): with the bar moving at the end of an interval, how often z = 0 for every robot
    leaves it at rest after one and two intervals, against zero actions from the same state"""
    stop_cases: int = 40
    """moving-bar states of the stop probe (one per episode)"""
    probe_seed: int = 1
    """seed of the probes' start states and random skills, apart from --seed's"""

    def __post_init__(self) -> None:
        check_seed("--seed", self.seed)
        for flag, value, unit in (("--episodes", self.episodes, "episodes"),
                                  ("--max-cycles", self.max_cycles, "env steps"),
                                  ("--speed-start-seeds", self.speed_start_seeds, "start states"),
                                  ("--stop-cases", self.stop_cases, "cases")):
            if value < 1:
                raise ValueError(f"{flag} must be >= 1 ({unit}), got {value}")


def main(argv: list[str] | None = None) -> int:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv, RETIRED_FLAGS)
    with usage_errors_on_one_line():
        args = tyro.cli(EvaluateConfig, args=argv, description=__doc__, prog="python -m primitives.evaluate")
    policy = None if args.primitives == "random" else load(args.primitives or args.robot)
    result = evaluate(args.robot, policy, rollouts=args.episodes, steps=args.max_cycles, seed=args.seed,
                      with_object=True if args.with_object else None,
                      object_bearing_range=args.object_bearing_range,
                      object_friction=args.object_friction, object_mass=args.object_mass,
                      object_distance=args.object_distance,
                      start_heading=args.start_heading, start_heading_range=args.start_heading_range,
                      speed=args.speed, speed_start_seeds=args.speed_start_seeds,
                      probe_seed=args.probe_seed)
    if args.stop:
        if policy is None:
            raise ValueError("--stop needs a primitive (not random actions)")
        task_name, interval = STOP_TASKS[args.robot]
        result["stop"] = stop_figures(policy, task_name=task_name, interval=interval,
                                      cases=args.stop_cases, seed=args.probe_seed)
    name = "random actions" if policy is None else f"{policy.robot} {policy.algo}"
    summary = {k: v for k, v in result.items() if k not in ("positions", "skills")}
    if policy is not None:
        summary["algo"], summary["trained"] = policy.algo, policy.trained
    print(json.dumps(summary, indent=2))
    if args.plot:
        plot(result, args.plot, args.title or name)
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    run_main(main)
