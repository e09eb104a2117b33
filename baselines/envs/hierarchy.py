"""The hierarchical skill env: a meta policy picks one latent skill per robot every few steps.

`SkillHierarchyEnv` turns any coopskill task plus one frozen skill primitive per robot into a
single-agent, goal-conditioned `gymnasium.Env` (the seed paper's Algorithm 2):

* **Action**: the concatenation of one skill vector per robot, ``Box(-1, 1, (sum of skill dims,))``.
  With ``normalize_skills`` (default) each robot's part is brought to where its primitive's skills
  were trained (the policy file's ``skill_space``, `primitives.skill_space`): projected onto the
  unit sphere for METRA's and DIAYN's unit skills (a part of norm below 1e-6 is taken as-is), and
  for a primitive of the ball (``metra_speed``, whose skill's length is its speed and z = 0 holds
  still) scaled into the unit ball, a part of norm above 1 onto its surface and a shorter one
  kept, so the meta policy's action holds a direction and a speed per robot. A primitive that
  records no skill space (every file written before the record) is of the sphere.
* **Step**: holds those skills for ``skill_interval`` low-level steps; at each, every robot acts with
  its primitive on the proprioceptive part of its own per-agent observation (robots that share a
  primitive are evaluated in one batched call). The default, 10 steps (0.5 s of simulated time on
  the ant tasks), was chosen by measurement on two_ant_reach_v0 with the shipped ant skills: held
  for 100 steps, one skill moves an ant 5-11 m (8 skills x 2 ants, seed 0), so one interval at
  speed moves it 0.5-1.1 m, about the diameter of the 0.5 m goal tolerance; a planner that tries
  12 skills per choice by simulation reached 0.95 success at d = 10 (1.00 with the action scale
  below; ``experiments/skill_oracle.py``), so this interval does not keep the task out of reach.
* **Object features**: a primitive whose ``observation`` is ``"proprioception+object"`` (an
  object-aware arm primitive) gets, after the proprioception, the 6 features of the task's
  ``pushed_object`` (the bar), computed from the task's state by
  `coopskill_envs.robots.object_features.task_object_features`, the definition its skill env uses.
* **Frame**: a primitive whose ``frame`` is ``"start_heading"`` (learnt in its skill env's
  ``frame="start_heading"``) sees its observation from its robot's heading at the skill's start:
  at each skill choice the hierarchy reads every such robot's heading (`Robot.heading`) and, for
  the interval's low-level steps, turns the observation by it (`Robot.to_heading_frame`, the
  skill env's definition), so a skill means the same whichever way the robot faces.
* **Action scale**: every low-level action a primitive outputs is multiplied by a factor in
  (0, 1], by default the ``action_scale`` of the robot's spec (`coopskill_envs.robots.RobotSpec`):
  0.6 for the ant, 1.0 (none) for the arm. Measured with the shipped ant, skills switched every
  10 steps, 48 rollouts of 500 steps (``experiments/skill_flips.py``): at full scale the ant fell
  on its back in 21 rollouts, at 0.6 in none, while a skill still moves it 0.51 m instead of
  0.63 m. At full scale a flipped ant was in all 6 failed episodes of 20 of a learnt reach policy
  (``experiments/hierarchy_failures.py``); the planner of the previous item reaches 1.00 (0.90
  still on the goals at the episode's end) at 0.6, against 0.95 (0.30) at 1.0.
* **Observation**: ``Dict(observation=task.physical_state(), achieved_goal, desired_goal)`` from
  the task's goal view, the contract of Stable-Baselines3's `HerReplayBuffer`. The observation
  part leaves the goal out: HER relabels ``desired_goal`` on most training samples, and a second,
  original copy of the goal in the observation would contradict it there.
* **Reward**: ``compute_reward(achieved_goal, desired_goal, info)``, the task's own vectorised
  sparse reward evaluated at the end of the skill interval, so relabelled rewards are exact.
* **Episode end**: truncated when the task truncates (its ``max_cycles`` of low-level steps, or a
  physics blow-up). With ``terminate_on_success=True`` a success ends the episode at once. The
  default is ``False``: SB3's HER buffer keeps the original ``done`` on relabelled transitions
  (SB3 issue #627), so a terminal success step would end relabelled episodes whose new goal was
  *not* reached and bias their targets; with time-limit truncation only, SB3 bootstraps through
  every step (``TimeLimit.truncated``) and relabelling stays correct.
* **Info**: ``is_success`` (at the end of the interval), ``success_during_interval``,
  ``low_level_steps`` (since reset), ``physics_unstable``, and the task's own diagnostics of the
  first agent under ``task_info``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium
import numpy as np

from baselines.envs.goal_curriculum import GoalCurriculum
from baselines.envs.goal_env import TaskGoalEnv
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.errors import ActionError
from coopskill_envs.core.multi_robot_env import MultiRobotEnv
from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.object_features import (
    OBJECT_FEATURES_SIZE,
    OBJECT_OBSERVATION,
    PROPRIOCEPTION,
    object_aware_observation,
    task_object,
)
from primitives.skill_space import BALL_SKILLS, SPHERE_SKILLS, check_skill_space

#: Skill vectors shorter than this are not normalised (their direction is undefined).
_MIN_SKILL_NORM = 1e-6


class PrimitiveMismatchError(ValueError):
    """A primitive that does not fit its robot (observation layout, action or skill size)."""


def check_action_scale(action_scale: float | None) -> float | None:
    """``action_scale`` itself if it is ``None`` or a number in (0, 1]; else a ValueError."""
    if action_scale is not None and not (
        isinstance(action_scale, (int, float)) and 0.0 < action_scale <= 1.0
    ):
        raise ValueError(f"action_scale must be None or in (0, 1], got {action_scale!r}")
    return action_scale


def default_primitive(robot_kind: str):
    """The primitive shipped for a kind of robot (``"ant"``, ``"arm"``): its spec's default."""
    import primitives
    from primitives.robots import shipped_primitive

    path = shipped_primitive(robot_kind)
    if path is None:
        raise PrimitiveMismatchError(f"no primitive is shipped for robot kind {robot_kind!r} (its "
                                     "RobotSpec lists none); pass primitives=")
    return primitives.load(path)


class SkillHierarchyEnv(TaskGoalEnv):
    """A coopskill task driven through frozen skill primitives; see the module docstring.

    Args:
        task: a task name from `coopskill_envs.list_envs()` or a task instance.
        primitives: one primitive per agent: a mapping agent -> policy or path, one policy or path
            for all agents, or ``None`` for the shipped primitive of each robot's kind. A policy
            is any callable ``(observations (n, obs), skills (n, d)) -> actions (n, a)`` with
            ``robot``, ``skill_dim``, ``obs_size`` and ``action_size`` attributes (and perhaps
            ``skill_space``, ``observation``, ``frame``), such as `primitives.SkillPolicy`.
        skill_interval: low-level steps per skill choice (the paper's ``d``).
        terminate_on_success: end the episode at the first successful low-level step.
        normalize_skills: bring each robot's skill onto the unit sphere, or into the unit ball for a
            primitive of the ball (see the module docstring).
        action_scale: factor in (0, 1] on every low-level action the primitives output, or
            ``None`` for each robot kind's measured default (its spec's ``action_scale``); see
            the module docstring.
        task_kwargs: keyword arguments of the task (ignored when ``task`` is an instance).
        goal_curriculum: training goals pulled towards the bar's start
            (`baselines.envs.goal_curriculum.GoalCurriculum`; bar pushes only), or None.
        start_curriculum: training episodes started on demonstrations
            (`baselines.envs.start_curriculum.StartCurriculum`), or None.
    """

    def __init__(
        self,
        task: str | MultiRobotEnv = "two_ant_reach_v0",
        *,
        primitives: Any = None,
        skill_interval: int = 10,
        terminate_on_success: bool = False,
        normalize_skills: bool = True,
        action_scale: float | None = None,
        task_kwargs: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        goal_curriculum: GoalCurriculum | None = None,
        start_curriculum: Any = None,
    ) -> None:
        check_positive_int("skill_interval", skill_interval)
        super().__init__(
            task, steps_per_action=skill_interval, terminate_on_success=terminate_on_success,
            task_kwargs=task_kwargs, render_mode=render_mode, goal_curriculum=goal_curriculum,
            start_curriculum=start_curriculum,
        )
        self.normalize_skills = bool(normalize_skills)
        check_action_scale(action_scale)
        self.action_scales = {
            robot.name: float(robot.spec.action_scale if action_scale is None else action_scale)
            for robot in self.task.robots
        }
        self.policies = self._resolve_primitives(primitives)
        self._groups = self._group_agents_by_policy()
        self._group_objects = [self._object_robots(policy, agents) for policy, _, agents in self._groups]
        # The pushed object's box geoms, looked up once (its features are read at every step).
        self._object_boxes = next(
            (task_object(self.task, robots[0]) for robots in self._group_objects if robots is not None), None
        )
        self._group_turned = [self._turned_robots(policy, agents) for policy, _, agents in self._groups]
        self._group_headings: list[np.ndarray | None] = [None] * len(self._groups)
        self._group_scales = [self._group_scale(agents) for _, _, agents in self._groups]
        # Each group's batched call: the policy's unchecked ``act`` where it has one (the shapes
        # were checked above, the skills are checked once per skill choice), else the policy.
        self._group_calls = [getattr(policy, "act", policy) for policy, _, _ in self._groups]
        self._controls = np.zeros((len(self.task.possible_agents), self.task.robots[0].action_size))
        if self._outputs_fit_action_spaces():
            # Checked once here instead of at every low-level step: bounded outputs need no check.
            self._step_task = self.task.step_bounded_rows
        self._skill_dims = [self.policies[a].skill_dim for a in self.task.possible_agents]
        # Each agent's skill space: a callable without the record acts on the sphere as before.
        self._skill_spaces = [
            check_skill_space(f"agent {a!r}: primitive skill_space",
                              getattr(self.policies[a], "skill_space", SPHERE_SKILLS))
            for a in self.task.possible_agents
        ]
        self._skill_slices = np.cumsum([0, *self._skill_dims])
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (sum(self._skill_dims),), np.float32)

    @property
    def skill_interval(self) -> int:
        """Low-level steps per skill choice (the paper's ``d``)."""
        return self.steps_per_action

    @property
    def skill_dims(self) -> list[int]:
        """Skill size of each agent, in agent order (the action is their concatenation)."""
        return list(self._skill_dims)

    # --- set-up ---------------------------------------------------------------------------------
    def _resolve_primitives(self, primitives: Any) -> dict[str, Any]:
        agents = self.task.possible_agents
        if primitives is None:
            kinds = {robot.name: robot.kind for robot in self.task.robots}
            cache: dict[str, Any] = {}
            resolved = {a: cache.setdefault(kinds[a], default_primitive(kinds[a])) for a in agents}
        elif isinstance(primitives, Mapping):
            if set(primitives) != set(agents):
                raise PrimitiveMismatchError(
                    f"primitives must name exactly the agents {agents}, got {sorted(primitives)}"
                )
            resolved = {a: _as_policy(primitives[a]) for a in agents}
        else:
            policy = _as_policy(primitives)
            resolved = dict.fromkeys(agents, policy)
        for robot in self.task.robots:
            _check_fits(robot, resolved[robot.name])
        return resolved

    def _group_agents_by_policy(self) -> list[tuple[Any, np.ndarray, list[str]]]:
        groups: dict[int, tuple[Any, list[int]]] = {}
        for i, agent in enumerate(self.task.possible_agents):
            policy = self.policies[agent]
            groups.setdefault(id(policy), (policy, []))[1].append(i)
        return [
            (policy, np.asarray(idx), [self.task.possible_agents[i] for i in idx])
            for policy, idx in groups.values()
        ]

    def _object_robots(self, policy: Any, agents: Sequence[str]) -> list | None:
        """The robots whose object features a primitive needs (None: it sees proprioception only)."""
        if getattr(policy, "observation", PROPRIOCEPTION) != OBJECT_OBSERVATION:
            return None
        if getattr(self.task, "pushed_object", None) is None:
            raise PrimitiveMismatchError(
                f"agents {list(agents)}: primitive observes an object, and task "
                f"{type(self.task).__name__} has none to push (no pushed_object); use a primitive "
                "of the proprioception only")
        robots = {robot.name: robot for robot in self.task.robots}
        return [robots[a] for a in agents]

    def _turned_robots(self, policy: Any, agents: Sequence[str]) -> list | None:
        """The robots whose observations a primitive sees from their heading (None: world frame)."""
        if getattr(policy, "frame", WORLD_FRAME) == WORLD_FRAME:
            return None
        robots = {robot.name: robot for robot in self.task.robots}
        return [robots[a] for a in agents]

    def _group_scale(self, agents: Sequence[str]) -> float | None:
        """What the actions of agents sharing a primitive are multiplied by (None: nothing). One
        Python float: such agents are of one kind, and a float keeps the primitive's dtype."""
        scales = {self.action_scales[a] for a in agents}
        if len(scales) != 1:
            raise ValueError(f"agents {agents} share a primitive but not an action scale: {scales}")
        scale = scales.pop()
        return None if scale == 1.0 else scale

    def _outputs_fit_action_spaces(self) -> bool:
        """Whether every primitive's outputs, times its action scale, lie within its robots' action
        spaces by construction: each declares an ``action_bound`` (a `primitives.SkillPolicy`'s
        tanh: 1), so the task may step them unchecked (`MultiRobotEnv.step_bounded_rows`). A
        callable without one is checked at every step, as any user's action."""
        robots = {robot.name: robot for robot in self.task.robots}
        for (policy, _, agents), scale in zip(self._groups, self._group_scales):
            bound = getattr(policy, "action_bound", None)
            if bound is None:
                return False
            reach = float(bound) * (1.0 if scale is None else scale)
            for agent in agents:
                space = robots[agent].action_space
                if not (np.all(space.low <= -reach) and np.all(reach <= space.high)):
                    return False
        return True

    # --- internals ------------------------------------------------------------------------------
    def _prepare_action(self, action: Any) -> list[np.ndarray]:
        """Check the skill action and split it into one skill per robot (on its sphere or in its
        ball, with ``normalize_skills``), stacked for
        each group of robots that share a primitive."""
        skills = np.asarray(action)
        if skills.shape != self.action_space.shape:
            raise ActionError(
                f"skill action has shape {skills.shape}, expected {self.action_space.shape} "
                f"(one {self._skill_dims} skill per agent {self.task.possible_agents}, concatenated)"
            )
        if skills.dtype.kind not in "biuf" or not np.isfinite(skills).all():
            raise ActionError(f"skill action must be finite real numbers, got {skills.tolist()}")
        skills = np.clip(skills.astype(np.float64), -1.0, 1.0)
        parts = [skills[a:b] for a, b in zip(self._skill_slices[:-1], self._skill_slices[1:])]
        if self.normalize_skills:
            parts = [_to_unit_ball(z) if space == BALL_SKILLS else _to_unit_sphere(z)
                     for z, space in zip(parts, self._skill_spaces)]
        # The skills start here: a primitive of the heading frame sees the interval from here.
        data = self.task.data
        self._group_headings = [
            None if robots is None else np.array([robot.heading(data) for robot in robots])
            for robots in self._group_turned
        ]
        return [np.stack([parts[i] for i in indices]) for _, indices, _ in self._groups]

    def _act_one_step(self, group_skills: Sequence[np.ndarray]) -> np.ndarray:
        proprioception = self.task.proprioception()
        controls = self._controls
        for (policy, indices, _), call, scale, objects, turned, headings, z in zip(
            self._groups, self._group_calls, self._group_scales, self._group_objects,
            self._group_turned, self._group_headings, group_skills
        ):
            if objects is None:
                observations = proprioception[indices, : policy.obs_size]
            else:
                observations = np.stack([
                    object_aware_observation(self.task, robot, proprioception[i], self._object_boxes)
                    for robot, i in zip(objects, indices)
                ])
            if turned is not None:
                observations = type(turned[0]).to_heading_frame(observations, headings)
            low_level = call(observations, z)
            if scale is not None:
                low_level = low_level * scale
            controls[indices] = low_level
        return controls


def _as_policy(primitive: Any):
    if callable(primitive) and hasattr(primitive, "skill_dim"):
        return primitive
    import primitives

    return primitives.load(primitive)


def _check_fits(robot, policy) -> None:
    expected_obs = robot.proprioception_size
    expected_action = robot.action_space.shape[0]
    for attribute in ("skill_dim", "obs_size", "action_size"):
        if not hasattr(policy, attribute):
            raise PrimitiveMismatchError(f"agent {robot.name!r}: primitive {policy!r} has no {attribute}")
    if getattr(policy, "observation", PROPRIOCEPTION) == OBJECT_OBSERVATION:
        if not robot.spec.object_observation:
            raise PrimitiveMismatchError(
                f"agent {robot.name!r}: primitive observes an object, which robot kind "
                f"{robot.kind!r} has none of (no object features in its spec)"
            )
        expected_obs += OBJECT_FEATURES_SIZE
    frame = getattr(policy, "frame", WORLD_FRAME)
    if frame != WORLD_FRAME and not robot.spec.heading_frame:
        raise PrimitiveMismatchError(
            f"agent {robot.name!r}: primitive sees its observation in frame {frame!r}, which robot "
            f"kind {robot.kind!r} has none of (no heading_frame in its spec)"
        )
    if policy.obs_size != expected_obs:
        raise PrimitiveMismatchError(
            f"agent {robot.name!r}: primitive expects observations of size {policy.obs_size}, "
            f"the robot's proprioception has size {expected_obs}"
            + (f" with the object's {OBJECT_FEATURES_SIZE} features"
               if expected_obs != robot.proprioception_size else "")
            + " (a primitive of another robot?)"
        )
    if policy.action_size != expected_action:
        raise PrimitiveMismatchError(
            f"agent {robot.name!r}: primitive outputs actions of size {policy.action_size}, "
            f"expected {expected_action}"
        )
    if int(policy.skill_dim) <= 0:
        raise PrimitiveMismatchError(
            f"agent {robot.name!r}: primitive skill_dim must be positive, got {policy.skill_dim}"
        )


def _to_unit_sphere(z: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(z))
    return z / norm if norm > _MIN_SKILL_NORM else z


def _to_unit_ball(z: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(z))
    return z / norm if norm > 1.0 else z
