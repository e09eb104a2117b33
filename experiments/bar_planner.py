"""Can the robots' own actuators solve a bar push, and can one robot do it alone? A planner with
simulator access, on the evaluation seeds.

The planner (:class:`coopskill_envs.scripted.PushPlanner`) searches over *macros*, closed-loop
pushes that read the bar's pose every step, by running each candidate on a scratch copy of the
real env's `MjData` (``mujoco.mj_copyData``), and executes the best one on the real env; then it
plans again. The robots act only through ``env.step`` actions: nothing writes forces
(``xfrc_applied``) or the bar's state. Success is the task's own, on
``baselines.run.evaluation.eval_seeds(episodes)``, the task run with termination off: each episode
gives the success once (at some step, where the task ends the episode by default) and the success
at the end (its last step). On a task whose success needs the bar at rest (v2) every choice also
has a hold (all robots still for 5 steps), tried first.

``--robots both``: both arms push from the bar's near side at once, each 0.08 m in from its end,
by its own length (0, 1, 3, 6, 12 cm or to its goal line): 35 candidates, or one arm pushes its
end face along the axis by 1, 2 or 4 cm (6), one macro ahead. ``--action-scale S`` multiplies
every arm action of the pushes by S (the hierarchy's scale: a margin for learners).
``--robots 0`` / ``1``: that arm alone, the other inert (zero action), given what a lone arm would
try: pushes of its side at 9 points from its end to the other end (those it can reach: pivoting
about the far end, or nearest the centre), from either side (push, or pull back from the goal
side); pushes of its end face along the axis; and presses on the bar's top, dragging it at full
speed (46-67 candidates in reach), and ``--beam 1``: every candidate again after the best one;
about 27 times the two arms' simulated steps per episode. A push an arm cannot get behind is
given up after 15 steps.

    python experiments/bar_planner.py [--task two_manipulator_bar_push_v2] --robots both|0|1
        [--over pushes|skills] [--episodes 20] [--beam B] [--no-press] [--action-scale S]
        [--task-kwargs "{'goal_heading_change': (0.05, 0.2)}"]
    python experiments/bar_planner.py --task two_ant_bar_push_v2 --robots both|0|1
        [--spot centre|end0|end1|walk] [--action-scale 0.6] [--amplitudes 0.6 1.0] [--skip K]
    python experiments/bar_planner.py --task two_ant_bar_push_v1 --robots both|0|1
        [--over pushes|skills] [--spot centre|end0|end1|walk]
    python experiments/bar_planner.py --task T --over skills --primitives NAME_OR_POLICY_PT
        [--action-scale S] [--speeds 0 0.25 0.5 1]

On the ant task the push macros are the ants' gaits (:func:`coopskill_envs.scripted.ant_push_planner`):
every ant plays a searched open-loop push gait for 40 steps in one of 8 ways (as it is or mirrored,
in each of its 4 quarter turns), scored by the bar's distance to the goal plus each ant's distance
to its pushing spot behind the bar. Two ants: the pair's gait, spots 0.4 of the half-length out on
each half, 64 pairs per choice. A lone ant: its own searched gait and the pair's, each also steered
by a hip offset (32 macros), ``--beam 1`` (the best one's 32 continuations too), pushing at the
bar's centre, near one end (``end0``, ``end1``: 0.8 of the half-length out) or at both ends in turn,
100 steps each (``walk``). On a task with turning goals and a rest rule (``two_ant_bar_push_v2``)
the score is the two ends' distances to the goal's ends, every pushing ant may also stand still,
every choice may hold both ants still, and a macro stops at a success step; on its gate the macros
are 10 steps long (``--macro-steps``), the pair pushes at the posts with the gate's own gait
(``ANT_GATE_GAIT``) or the slow sled gait straight ahead (121 macros per choice), and a lone ant
gets every searched gait (:func:`~coopskill_envs.scripted.ant_push_planner`). ``--gaits`` replaces
the gaits by name, ``--action-scale`` multiplies every gait action (the hierarchy's 0.6) and
``--amplitudes`` plays every gait at several fractions of its range. ``--skip K`` leaves out the
first K seeds (one run in two parts).

``--task two_manipulator_bar_push_v0`` (or ``_v1``) runs a retired version (its task class).
``--over skills``:
the macros are the shipped primitives' skills held for ``--skill-interval`` steps at the
hierarchy's action scale, 8 directions per robot (all 64 pairs) for two robots, 16 and
continuations after the best 3 for a lone one (64 per choice); they run on the ant task too (the
push macros are the arms' only). ``--speeds`` tries every direction at each of several skill
lengths (0: one z = 0 choice), for primitives of the ball (``metra_speed``), whose skill's length
is its speed: 8 directions at 3 speeds and z = 0 are 25 choices per robot, 625 pairs.

``--trace DIR`` writes every episode step by step (how it succeeded). Prints every episode
(success, final bar distance and heading error, contact shares, steps,
macros) and the summary with the search budget (env steps simulated on the scratch copy) and the
machine.
"""

from __future__ import annotations

import ast
import dataclasses
import itertools
import math
import pathlib
import time
from typing import Literal

import mujoco
import numpy as np
import tyro

import coopskill_envs
from baselines.run.evaluation import eval_seeds
from coopskill_envs.core.cli import run_main, usage_errors_on_one_line
from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.object_features import object_aware_observation
from coopskill_envs.scripted import (
    ANT_GATE_GAIT,
    ANT_LONE_SLED_GAIT,
    ANT_SLED_GAIT,
    MACRO_STEP_LIMIT,
    PushPlanner,
    ScaledMacro,
    ant_push_planner,
    arm_macros,
)
from primitives.precision import machine_line

#: ``--gaits``: the searched push gaits by name.
ANT_GAITS = {"sled": ANT_SLED_GAIT, "lone-sled": ANT_LONE_SLED_GAIT, "gate": ANT_GATE_GAIT}

#: ``--spot``: where a lone ant pushes, as a fraction of the bar's half-length from its centre
#: toward its +x end (on a gate, an end's spot is its post's centre), and how often it switches
#: ends (env steps; 0: never).
LONE_ANT_SPOTS = {"centre": (0.0, 0), "end0": (-0.8, 0), "end1": (0.8, 0), "walk": (0.8, 100)}


class SkillMacro:
    """Every robot holds its skill for one skill interval, its action from its primitive at the
    hierarchy's action scale as `baselines.envs.hierarchy.SkillHierarchyEnv` computes it (the primitive
    reads the robot's proprioception, then the bar's features for one that observes an object);
    a robot without a skill (``None``) is inert."""

    def __init__(self, skills, policies, scales, interval: int) -> None:
        self.skills, self.policies, self.scales, self.interval = skills, policies, scales, interval

    def runner(self, env):
        count = [0]
        headings = {}

        def act(env):
            if count[0] >= self.interval:
                return {}, True
            if count[0] == 0:  # the skills start: a primitive of the heading frame sees from here
                headings.update({robot.name: robot.heading(env.data) for robot, policy
                                 in zip(env.robots, self.policies)
                                 if getattr(policy, "frame", WORLD_FRAME) != WORLD_FRAME})
            count[0] += 1
            observations = env._observations()
            actions = {}
            for agent, z, policy, scale in zip(env.possible_agents, self.skills, self.policies, self.scales):
                if z is None:
                    actions[agent] = np.zeros(env.action_space(agent).shape)
                else:
                    robot = env.robots[env.possible_agents.index(agent)]
                    obs = (object_aware_observation(env, robot, observations[agent]) if policy.observes_object
                           else observations[agent][: policy.obs_size])
                    if agent in headings:
                        obs = type(robot).to_heading_frame(obs[None], np.array([headings[agent]]))[0]
                    actions[agent] = scale * np.asarray(policy(obs[None], z[None])[0], dtype=np.float64)
            return actions, False

        return act

    def __repr__(self) -> str:
        return f"SkillMacro({[None if z is None else np.round(z, 2).tolist() for z in self.skills]})"


def skill_macros(env, robots: list[int], *, directions: int, interval: int, primitive: str | None = None,
                 action_scale: float | None = None, idle: bool = False,
                 speeds: tuple[float, ...] = (1.0,)):
    """Candidates over the primitives' skills (the shipped ones, or ``primitive``, a shipped name
    or a policy.pt, for every robot) at the hierarchy's action scale (or ``action_scale``):
    ``directions`` skills evenly spread on the circle per robot at each length of ``speeds`` (a
    length 0 is one choice, z = 0), every combination for two robots; with ``idle``, each searched
    robot may also hold still for the interval (zero action: an arm's gripper target stays where
    the gripper is). Lengths other than 1 need primitives of the ball (``skill_space``), where a
    skill's length is its speed; a primitive of the sphere was trained on unit skills only."""
    import torch

    import primitives
    from baselines.envs.hierarchy import check_action_scale

    torch.set_num_threads(1)  # one small network per step: threads cost more than they give

    cache: dict[str, object] = {}
    policies = [cache.setdefault(r.kind, primitives.load(primitive or r.kind)) for r in env.robots]
    if any(p.skill_dim != 2 for p in policies):
        raise ValueError("the skill planner spreads skills on a circle: 2-dimensional skills only")
    check_action_scale(action_scale)
    # The hierarchy's defaults unless given.
    scales = [r.spec.action_scale if action_scale is None else action_scale for r in env.robots]
    check_speeds(speeds, policies)
    angles = np.linspace(0.0, 2.0 * np.pi, directions, endpoint=False)
    circle = [np.array([np.cos(a), np.sin(a)]) for a in angles]
    skills = [length * z for length in speeds if length > 0 for z in circle]
    skills += [np.zeros(2)] if 0.0 in speeds else []
    options = [[*skills, *([None] if idle else [])] if i in robots else [None]
               for i in range(len(env.robots))]
    macros = [SkillMacro(list(combo), policies, scales, interval) for combo in itertools.product(*options)]
    return lambda _env: macros


def check_speeds(speeds, policies) -> None:
    """``--speeds``: distinct lengths in [0, 1]; other than (1,) only for primitives of the ball."""
    from primitives.skill_space import BALL_SKILLS

    if not speeds or len(set(speeds)) != len(speeds) or not all(0.0 <= v <= 1.0 for v in speeds):
        raise ValueError(f"--speeds must be distinct skill lengths in [0, 1], got {list(speeds)}")
    sphere = sorted({p.algo for p in policies if getattr(p, "skill_space", None) != BALL_SKILLS})
    if tuple(speeds) != (1.0,) and sphere:
        raise ValueError(f"--speeds {list(speeds)}: primitives of the sphere ({sphere}) were "
                         "trained on unit skills only; give --speeds 1 or primitives of the ball "
                         "(metra_speed)")


def task_kwargs(text: str) -> dict:
    """``--task-kwargs``: a dict literal of task arguments."""
    value = ast.literal_eval(text)
    if not isinstance(value, dict):
        raise ValueError(f"--task-kwargs must be a dict literal, got {text!r}")
    return value


class StepTrace:
    """Records, after every ``env.step`` of the real env, the bar's pose, each robot's base x-y,
    each robot's contact impulse on the bar during the step (``info["contact_impulse"]``'s
    increase: every physics step of it) and, at the step's end, the normal force of each robot's
    contacts on each of the bar's geoms (``mj_contactForce``, summed, N: which part it touches),
    and writes them as a CSV: the trace of how an episode went."""

    def __init__(self, env) -> None:
        model = env.model
        self.env, self.rows = env, []
        bar = model.body("bar").id
        self.bar_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == bar]
        self.geom_names = [model.geom(g).name or f"geom{g}" for g in self.bar_geoms]
        # A robot is the subtree under its root body, the one named bodies of its prefix hang from.
        self.bases = [int(model.body_rootid[next(b for b in range(model.nbody)
                                                 if model.body(b).name.startswith(robot.prefix))])
                      for robot in env.robots]
        self.robot_of_body = {b: self.bases.index(int(model.body_rootid[b])) for b in range(model.nbody)
                              if int(model.body_rootid[b]) in self.bases}
        self._step = env.step
        env.step = self.step

    def step(self, actions):
        result = self._step(actions)
        env, model, data = self.env, self.env.model, self.env.data
        forces = np.zeros((len(env.robots), len(self.bar_geoms)))
        force = np.zeros(6)
        for i in range(data.ncon):
            contact = data.contact[i]
            for own, other in ((contact.geom1, contact.geom2), (contact.geom2, contact.geom1)):
                robot = self.robot_of_body.get(int(model.geom_bodyid[other]))
                if own in self.bar_geoms and robot is not None:
                    mujoco.mj_contactForce(model, data, i, force)
                    forces[robot, self.bar_geoms.index(own)] += abs(force[0])
        bases = [data.xpos[root][:2] for root in self.bases]
        # The env's impulse since reset; `write` takes its increase per step.
        impulse = [result[-1][agent]["contact_impulse"] for agent in env.possible_agents]
        self.rows.append([len(self.rows) + 1, *env.bar_pose(), *np.concatenate(bases), *impulse,
                          *forces.ravel()])
        return result

    def write(self, path) -> None:
        agents = self.env.possible_agents
        header = ["step", "bar_x", "bar_y", "bar_heading",
                  *[f"{a}_{c}" for a in agents for c in ("x", "y")],
                  *[f"{a}_impulse_Ns" for a in agents],
                  *[f"{a}_on_{g}_N" for a in agents for g in self.geom_names]]
        rows = np.array(self.rows)
        impulses = slice(4 + 2 * len(agents), 4 + 3 * len(agents))
        rows[:, impulses] = np.diff(rows[:, impulses], axis=0, prepend=0.0)
        np.savetxt(path, rows, delimiter=",", header=",".join(header), comments="",
                   fmt=["%d"] + ["%.4f"] * (len(header) - 1))
        self.rows = []


def make_task(name: str, kwargs: dict):
    """The task ``name`` (a public one, or a retired one through its class) with termination off:
    an episode runs to its end, so that the success once (the step at which the task ends it by
    default) and the success at the end are both read from it."""
    return coopskill_envs.task_class(name)(**{**kwargs, "terminate_on_success": False})


@dataclasses.dataclass
class PlannerConfig:
    """Which planner, on which task, over how many evaluation episodes."""

    task: str = "two_manipulator_bar_push_v2"
    """a public task or a retired one"""
    robots: Literal["both", "0", "1"] = "both"
    """both robots, or robot 0 or 1 alone (the other inert)"""
    episodes: int = 20
    """evaluation episodes (fixed seeds)"""
    skip: int = 0
    """leave out the first SKIP of those seeds (a run split in parts)"""
    beam: int | None = None
    """first macros whose continuations are searched (default: 0 for both, 1 alone)"""
    no_press: bool = False
    """leave the presses on the bar's top out of a lone arm's candidates"""
    over: Literal["pushes", "skills"] = "pushes"
    """macros: closed-loop arm pushes or ant gaits, or the shipped primitives' skills"""
    skill_interval: int = 10
    """env steps per skill (--over skills)"""
    directions: int | None = None
    """skills per robot per choice (default: 8 for both, 16 alone)"""
    idle: bool = False
    """--over skills: each searched robot may also hold still for a skill interval (zero action: an
    arm's gripper stays where it is), beside its skills"""
    speeds: list[float] = dataclasses.field(default_factory=lambda: [1.0])
    """--over skills: the skill lengths each direction is tried at, in [0, 1] (0: one z = 0
    choice per robot), e.g. 0 0.25 0.5 1; other than 1 only for primitives of the ball
    (metra_speed), whose skill's length is its speed"""
    primitives: str | None = None
    """--over skills: a shipped primitive's name or a policy.pt for every robot (default: each
    kind's shipped one)"""
    action_scale: float | None = None
    """factor on every robot's actions: --over skills, on the primitives' (default: the robot
    kind's, as in the hierarchy); arm pushes and ant gaits, on theirs (default 1)"""
    task_kwargs: str = "{}"
    """task arguments as a Python dict literal, e.g. "{'goal_heading_change': (0.05, 0.15)}" (a level
    of the ladder)"""
    amplitudes: list[float] = dataclasses.field(default_factory=lambda: [1.0])
    """ant task, over pushes: the planner plays every gait at each of these fractions of its actions
    (before --action-scale)"""
    spot: str = "centre"
    """ant task, one ant, over pushes: where the lone ant pushes, one of LONE_ANT_SPOTS (walk: its
    two ends in turn, 5 s each)"""
    gaits: list[str] | None = None
    """ant task, over pushes: the searched gaits every pushing ant may play, names of ANT_GAITS
    (default: the planner's, ``ant_push_planner``)"""
    macro_steps: int | None = None
    """ant task, over pushes: env steps of each gait macro (default: 10 on a gate, whose gait
    pushes it about 0.3 m in 10 steps at x 0.6; else 40)"""
    trace: str | None = None
    """a folder: write every episode's steps there as ``<task>_robots<R>_<seed>.csv`` (the bar's
    pose, each robot's base x-y, its contact impulse on the bar in the step and its contact force
    on each of the bar's geoms at the step's end): how an episode succeeded"""

    def __post_init__(self) -> None:
        known = [*coopskill_envs.list_envs(), *coopskill_envs.retired_envs()]
        if self.task not in known:
            raise ValueError(f"--task must be one of {known}, got {self.task!r}")
        if self.spot not in LONE_ANT_SPOTS:
            raise ValueError(f"--spot must be one of {sorted(LONE_ANT_SPOTS)}, got {self.spot!r}")
        if self.gaits is not None and (not self.gaits or set(self.gaits) - set(ANT_GAITS)):
            raise ValueError(f"--gaits must name some of {sorted(ANT_GAITS)}, got {self.gaits}")
        if self.macro_steps is not None and not 1 <= self.macro_steps <= MACRO_STEP_LIMIT:
            raise ValueError(f"--macro-steps must be in [1, {MACRO_STEP_LIMIT}], got {self.macro_steps}")
        if self.episodes < 1 or self.skip < 0 or self.skill_interval < 1:
            raise ValueError(f"--episodes and --skill-interval must be >= 1 and --skip >= 0, got "
                             f"{self.episodes}, {self.skill_interval}, {self.skip}")


def make_planner(env, args: PlannerConfig) -> tuple[PushPlanner, int]:
    """The planner that ``args`` asks for on ``env`` (its task), and its beam: what the command
    runs, and what tests/test_card_figures.py runs for the env cards' figures."""
    arms = [0, 1] if args.robots == "both" else [int(args.robots)]
    if args.over == "skills":
        # A lone robot gets twice the directions and the best 3's continuations: 16 + 3 x 16 = 64
        # simulated skills per choice, the two robots' 8 x 8.
        directions = args.directions or (8 if len(arms) == 2 else 16)
        beam = args.beam if args.beam is not None else (0 if len(arms) == 2 else 3)
        candidates = skill_macros(env, arms, directions=directions, interval=args.skill_interval,
                                  primitive=args.primitives, action_scale=args.action_scale, idle=args.idle,
                                  speeds=tuple(args.speeds))
    elif all(robot.kind == "ant" for robot in env.robots):
        from baselines.envs.hierarchy import check_action_scale

        spot, period = LONE_ANT_SPOTS[args.spot]
        if spot and getattr(env.bar, "span_clearance", None) is not None:
            # On a gate the posts are the only pushing surfaces: an end spot is its post's centre.
            spot = math.copysign(env.bar.post_spot, spot)
        planner = ant_push_planner(
            env, arms, beam=args.beam, walk_period=period,
            spots=None if len(arms) == 2 else [spot] * len(env.robots),
            action_scale=1.0 if args.action_scale is None else check_action_scale(args.action_scale),
            amplitudes=args.amplitudes, steps=args.macro_steps,
            gaits=None if args.gaits is None else [ANT_GAITS[name] for name in args.gaits],
        )
        beam = planner.beam
    else:
        beam = args.beam if args.beam is not None else (0 if len(arms) == 2 else 1)
        from baselines.envs.hierarchy import check_action_scale

        scale = 1.0 if args.action_scale is None else check_action_scale(args.action_scale)
        candidates = lambda e: [  # noqa: E731
            ScaledMacro(m, scale) if scale != 1.0 else m for m in arm_macros(e, arms, press=not args.no_press)
        ]
    if args.over == "skills" or env.robots[0].kind == "arm":
        planner = PushPlanner(env, candidates, beam=beam)
    return planner, beam


def main(argv: list[str] | None = None) -> None:
    with usage_errors_on_one_line():
        args = tyro.cli(PlannerConfig, args=argv, description=__doc__,
                        prog="python experiments/bar_planner.py")
    env = make_task(args.task, task_kwargs(args.task_kwargs))
    arms = [0, 1] if args.robots == "both" else [int(args.robots)]
    planner, beam = make_planner(env, args)
    trace = None
    if args.trace is not None:
        pathlib.Path(args.trace).mkdir(parents=True, exist_ok=True)
        trace = StepTrace(env)
    start = time.perf_counter()
    results = []
    for seed in eval_seeds(args.episodes)[args.skip:]:
        result = planner.run_episode(seed=seed)
        results.append(result)
        if trace is not None:
            trace.write(pathlib.Path(args.trace) / f"{args.task}_robots{args.robots}_{seed}.csv")
        shares = np.round(result.info["contact_impulse_shares"], 2).tolist()
        print(f"seed {seed}: success once {result.success_once}, at the end {result.success}, "
              f"{result.steps} steps (first success at {result.first_success_step}), "
              f"bar distance {result.info['bar_distance']:.3f} m, heading error "
              f"{result.info['heading_error']:.3f} rad, contact shares {shares}, "
              f"{len(result.macros)} macros, {result.simulated_steps} steps simulated", flush=True)
    wall = time.perf_counter() - start
    successes = [r.success for r in results]
    once = [r.success_once for r in results]
    shares = np.array([r.info["contact_impulse_shares"] for r in results])
    ant_pushes = env.robots[0].kind == "ant" and args.over == "pushes"
    lone_ant = ant_pushes and len(arms) == 1
    print(
        f"{args.task}, robots {args.robots}, over {args.over}, beam {beam}"
        f"{f', spot {args.spot}' if lone_ant else ''}"
        f"{', no presses' if args.no_press else ''}"
        f"{f', primitives {args.primitives}' if args.primitives else ''}"
        f"{f', speeds {args.speeds}' if args.over == 'skills' else ''}"
        f"{f', action scale {args.action_scale}' if args.action_scale is not None else ''}"
        f"{f', amplitudes {args.amplitudes}' if ant_pushes else ''}: "
        f"success once {np.mean(once):.2f} ({sum(once)}/{len(results)}), at the end "
        f"{np.mean(successes):.2f} ({sum(successes)}/{len(results)}); final bar distance "
        f"median {np.median([r.info['bar_distance'] for r in results]):.3f} m, heading error median "
        f"{np.median([r.info['heading_error'] for r in results]):.3f} rad; mean contact shares "
        f"{np.round(shares.mean(axis=0), 2).tolist()}; budget {sum(r.simulated_steps for r in results):,} "
        f"simulated env steps ({np.mean([r.simulated_steps for r in results]):,.0f} per episode); "
        f"{wall:.0f} s wall on {machine_line()}"
    )
    print(f"machine: {machine_line()}")


if __name__ == "__main__":
    run_main(main)
