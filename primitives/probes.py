"""What a meta policy can ask of a primitive: how fast its skills go, and whether z = 0 stops.

* :func:`speed_figures` (``python -m primitives.evaluate --speed``): skills of ``directions``
  evenly spread directions scaled to each length of :data:`SPEED_LENGTHS`, held for a whole
  episode from ``start_seeds`` start states of their own, in the robot's skill env. It reports the
  *travel*, the mean final displacement of what the coverage metric bins (the ant's torso, the
  arm's box, the sled with ``with_object``), per length and as a share of the travel at |z| = 1;
  and, for a primitive whose file holds its phi (those of the ball), the realised speed in phi's
  space, the mean ||phi(s_{t+1}) - phi(s_t)|| of each rollout, fitted against the commanded |z| by
  least squares (slope, intercept, R^2): a skill of the ball asks for dphi = z, so slope 1 and
  R^2 1 would be exact speed control.
* :func:`stop_figures` (``--stop``): on the robot's v2 bar task (:data:`STOP_TASKS`, with its
  skill interval), random unit skills for every robot, one interval after another, until the bar
  is moving at the end of an interval (not at rest by the task's own `RestRule`); from that state
  every robot is given z = 0, and, beside it from the same state (the episode replayed: physics
  and primitives are deterministic), zero low-level actions, the physical reference. It counts
  the cases at rest after one and after two intervals. One case per episode, so that the cases are
  independent.

The primitives act as in the hierarchy (`baselines.envs.hierarchy.SkillHierarchyEnv`): on the
proprioception, then the bar's features for one that observes an object, turned into the frame of
its heading at the skill's start for one of the heading frame, at the robot kind's action scale.
"""

from __future__ import annotations

import numpy as np

from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.object_features import object_aware_observation
from coopskill_envs.tasks.bar import at_rest
from primitives import objectives
from primitives.policy import SkillPolicy

#: The skill lengths of the speed probe: hold still, half speed, full speed.
SPEED_LENGTHS = (0.0, 0.5, 1.0)
#: Per robot kind, its v2 bar task and the skill interval (env steps) the stop probe runs at: the
#: intervals of issue 39's measurements (the arm's planner and hierarchy at d = 5, the ant's 10).
STOP_TASKS = {"arm": ("two_manipulator_bar_push_v2", 5), "ant": ("two_ant_bar_push_v2", 10)}


def probe_skills(directions: int, lengths: tuple[float, ...], skill_dim: int) -> np.ndarray:
    """``(len(lengths) * directions, skill_dim)``: for each length, ``directions`` skills evenly
    spread on the circle of the first two coordinates (the others 0), scaled to that length."""
    if skill_dim < 2:
        raise ValueError(f"the probes spread skills on a circle: skill_dim must be >= 2, got {skill_dim}")
    angles = np.linspace(0.0, 2.0 * np.pi, directions, endpoint=False)
    circle = np.zeros((directions, skill_dim))
    circle[:, 0], circle[:, 1] = np.cos(angles), np.sin(angles)
    return np.concatenate([length * circle for length in lengths]).astype(np.float32)


def line_fit(x: np.ndarray, y: np.ndarray) -> dict[str, float]:
    """Least-squares ``y = slope * x + intercept`` and its R^2 (1 - residual / total variance)."""
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    total = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float((residual ** 2).sum()) / total if total > 0 else float("nan")
    return {"slope": float(slope), "intercept": float(intercept), "r2": r2}


def speed_figures(
    policy: SkillPolicy, envs: list, *, coverage_key: str, steps: int, act=None, directions: int = 8,
    start_seeds: int = 6, seed: int = 1, lengths: tuple[float, ...] = SPEED_LENGTHS,
) -> dict:
    """The speed probe (see the module docstring) in ``envs``, copies of the skill env the policy
    acts in (its object, frame and skill input), ``steps`` env steps per rollout; ``act`` how it
    acts there (`primitives.rollout.PolicyFn`; None: the policy itself); ``seed`` draws the start
    seeds, apart from the coverage evaluation's."""
    from primitives.rollout import rollout

    base = probe_skills(directions, lengths, policy.skill_dim)
    starts = np.random.default_rng(seed).integers(0, 2**31, start_seeds)
    skills = np.repeat(base, start_seeds, axis=0)
    seeds = np.tile(starts, len(base))
    size = envs[0].skill_input_space.shape[0]
    skill_inputs = np.zeros((len(skills), steps + 1, size))
    positions = rollout(envs, policy if act is None else act, skills, steps, coverage_key, seeds,
                        skill_inputs=skill_inputs)
    travel = np.linalg.norm(positions[:, -1] - positions[:, 0], axis=1)
    length_of = np.linalg.norm(skills, axis=1)
    per_length = {f"{length:g}": float(travel[np.isclose(length_of, length)].mean()) for length in lengths}
    full = per_length[f"{max(lengths):g}"]
    figures = {
        "lengths": [float(v) for v in lengths], "directions": directions, "start_seeds": start_seeds,
        "seed": seed, "steps": steps, "travel_m": per_length,
        "travel_share_of_full": {k: (v / full if full > 0 else float("nan")) for k, v in per_length.items()},
    }
    if policy.has_phi:
        phi = policy.phi(skill_inputs.reshape(-1, size)).reshape(len(skills), steps + 1, -1)
        speed = np.linalg.norm(np.diff(phi, axis=1), axis=2).mean(axis=1)
        figures["dphi_norm_per_length"] = {
            f"{length:g}": float(speed[np.isclose(length_of, length)].mean()) for length in lengths}
        figures["dphi_fit"] = line_fit(length_of.astype(np.float64), speed)
    return figures


def _bar_at_rest(task) -> bool:
    """The task's own rest rule on the bar now (its goal view's velocities)."""
    achieved = task.achieved_goal()
    return bool(at_rest(achieved[4], achieved[5], achieved[6], rule=task.rest))


class _SkillActor:
    """Every robot's low-level action from one primitive, as the hierarchy computes it."""

    def __init__(self, task, policy: SkillPolicy) -> None:
        self.task, self.policy = task, policy
        self.scales = [robot.spec.action_scale for robot in task.robots]
        self.turned = policy.frame != WORLD_FRAME
        self.headings = np.zeros(len(task.robots))

    def start(self) -> None:
        """A skill starts: a primitive of the heading frame sees the interval from here."""
        if self.turned:
            self.headings = np.array([robot.heading(self.task.data) for robot in self.task.robots])

    def actions(self, skills: np.ndarray) -> dict[str, np.ndarray]:
        task, policy = self.task, self.policy
        proprioception = task.proprioception()
        actions = {}
        for i, (agent, robot) in enumerate(zip(task.possible_agents, task.robots)):
            obs = (object_aware_observation(task, robot, proprioception[i]) if policy.observes_object
                   else proprioception[i, : policy.obs_size])
            if self.turned:
                obs = type(robot).to_heading_frame(obs[None], self.headings[i:i + 1])[0]
            actions[agent] = self.scales[i] * np.asarray(policy(obs, skills[i]), dtype=np.float64)
        return actions


def _run_interval(task, actor: _SkillActor, skills: np.ndarray | None, interval: int) -> bool:
    """Hold ``skills`` (``None``: zero low-level actions) for ``interval`` steps; False if the
    episode ended first."""
    if skills is not None:
        actor.start()
    for _ in range(interval):
        if not task.agents:
            return False
        if skills is None:
            actions = {agent: np.zeros(task.action_space(agent).shape) for agent in task.possible_agents}
        else:
            actions = actor.actions(skills)
        task.step(actions)
    return True


def stop_figures(
    policy: SkillPolicy, *, task_name: str, interval: int, cases: int = 40, seed: int = 1,
    max_episodes: int | None = None,
) -> dict:
    """The stop probe (see the module docstring) on ``task_name``: ``cases`` moving-bar states,
    found in at most ``max_episodes`` episodes (default 4 x ``cases``), drawn from ``seed``."""
    import coopskill_envs

    task = coopskill_envs.task_class(task_name)(terminate_on_success=False)
    if getattr(task, "rest", None) is None:
        raise ValueError(f"the stop probe needs a task with a rest rule (v2), got {task_name!r}")
    if any(robot.kind != policy.robot for robot in task.robots):
        raise ValueError(f"{task_name} has robots {[r.kind for r in task.robots]}, the primitive "
                         f"is the {policy.robot}'s")
    actor = _SkillActor(task, policy)
    # A task without a step limit is searched for 50 intervals an episode.
    horizon = task.max_cycles if task.max_cycles is not None else 50 * interval
    rng = np.random.default_rng(seed)
    n_robots = len(task.robots)
    zero_skill = np.zeros((n_robots, policy.skill_dim), dtype=np.float32)
    found: list[tuple[int, list[np.ndarray]]] = []
    episodes = 0
    limit = 4 * cases if max_episodes is None else max_episodes
    while len(found) < cases and episodes < limit:
        episode_seed = int(rng.integers(0, 2**31))
        episodes += 1
        task.reset(seed=episode_seed)
        history: list[np.ndarray] = []
        # Room for the two intervals after the case is left at the episode's end.
        while task.agents and (len(history) + 3) * interval <= horizon:
            skills = objectives.sample_skills(rng, n_robots, policy.skill_dim)
            if not _run_interval(task, actor, skills, interval):
                break
            history.append(skills)
            if not _bar_at_rest(task):
                found.append((episode_seed, list(history)))
                break
    counts = {"skill_zero": [0, 0], "zero_actions": [0, 0]}
    for episode_seed, history in found:
        for name, skills in (("skill_zero", zero_skill), ("zero_actions", None)):
            task.reset(seed=episode_seed)
            for past in history:
                _run_interval(task, actor, past, interval)
            for k in range(2):
                if not _run_interval(task, actor, skills, interval):
                    raise RuntimeError(f"{task_name} seed {episode_seed}: the episode ended inside "
                                       "the probe's two intervals")
                counts[name][k] += _bar_at_rest(task)
    reference = counts["zero_actions"]
    return {
        "task": task_name, "skill_interval": interval, "cases": len(found), "episodes": episodes,
        "seed": seed, "at_rest_after_intervals": {
            str(k + 1): {"skill_zero": counts["skill_zero"][k], "zero_actions": reference[k]}
            for k in range(2)},
        "ratio_to_zero_actions": {
            str(k + 1): (counts["skill_zero"][k] / reference[k] if reference[k] else float("nan"))
            for k in range(2)},
    }
