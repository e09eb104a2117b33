"""Coopskill tasks as single-agent, goal-conditioned Gymnasium envs for SB3's `HerReplayBuffer`.

`TaskGoalEnv` holds what every such view shares: the task runs with ``terminate_on_success=False``
(the goal env decides), the observation is ``Dict(observation=task.physical_state(),
achieved_goal, desired_goal)`` (the state without the goal, which HER relabels), the reward is
the task's own vectorised ``compute_reward`` at the end of the env step, and episodes end by
truncation unless ``terminate_on_success`` is set (see `baselines.envs.hierarchy` for why that is
the default). With a ``goal_curriculum`` (`baselines.envs.goal_curriculum`, a training env's
option) each episode's goal is the curriculum's pull of the task's goal, and each episode's
outcome goes back to the curriculum; the info then carries ``goal_fraction``. With a
``start_curriculum`` (`baselines.envs.start_curriculum`: demonstrations, a training env's option)
a share of the episodes start on a demonstration's way; the info then carries ``start_depth`` and
``demo_start`` (the demonstration steps replayed, None for the task's own reset).

`JointActionGoalEnv` is the flat view: the action is every agent's low-level action,
concatenated in agent order, applied for ``steps_per_action`` task steps (default 1).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium
import numpy as np

import coopskill_envs
from baselines.envs.goal_curriculum import GoalCurriculum, check_task_fits
from baselines.envs.start_curriculum import Demo, StartCurriculum, check_demos_fit_task
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.errors import ActionError
from coopskill_envs.core.multi_robot_env import MultiRobotEnv


class TaskGoalEnv(gymnasium.Env):
    """A coopskill task as a single-agent goal-conditioned env: the plumbing shared by
    `SkillHierarchyEnv` (skills as actions) and `JointActionGoalEnv` (raw joint actions).

    Subclasses set ``action_space`` and implement :meth:`_act_one_step`, which turns the agent's
    action into one low-level ``task.step`` call; this class repeats it ``steps_per_action`` times
    and provides the HER observation, reward, termination and info.

    ``goal_curriculum``: a `GoalCurriculum` for the training episodes' goals, on a task whose goal
    is a bar pose (``bar_pose()``, ``goal_pose``, the tolerances); a reset given its own
    ``options["goal"]`` keeps that goal.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(
        self,
        task: str | MultiRobotEnv,
        *,
        steps_per_action: int,
        terminate_on_success: bool,
        task_kwargs: Mapping[str, Any] | None,
        render_mode: str | None,
        goal_curriculum: GoalCurriculum | None = None,
        start_curriculum: StartCurriculum | None = None,
    ) -> None:
        self.steps_per_action = check_positive_int("steps_per_action", steps_per_action)
        self.terminate_on_success = bool(terminate_on_success)
        if isinstance(task, str):
            kwargs = dict(task_kwargs or {})
            kwargs.setdefault("terminate_on_success", False)
            if render_mode is not None:
                kwargs["render_mode"] = render_mode
            task = coopskill_envs.load_env_module(task).parallel_env(**kwargs)
        elif not isinstance(task, MultiRobotEnv):
            raise ValueError(f"task must be a task name or a coopskill task, got {type(task).__name__}")
        elif getattr(task, "terminate_on_success", False):
            raise ValueError("pass a task built with terminate_on_success=False; "
                             "the goal env decides whether success ends the episode")
        self.task = task
        #: One low-level step of the task on the rows of `_act_one_step`: the checked
        #: `MultiRobotEnv.step_rows`, or a subclass's trusted path for actions bounded by construction.
        self._step_task = task.step_rows
        self.goal_curriculum = check_curriculum_fits(goal_curriculum, task)
        if start_curriculum is not None and goal_curriculum is not None:
            raise ValueError("give a goal curriculum or a start curriculum (demonstrations), not both")
        if start_curriculum is not None:
            check_demos_fit_task(start_curriculum.demos, task)
        self.start_curriculum = start_curriculum
        self._episode_succeeded = False
        #: The demonstration steps this episode started after (None: the task's own reset).
        self._demo_start: int | None = None
        self.render_mode = task.render_mode
        self.metadata = {**self.metadata, "render_fps": task.metadata["render_fps"]}
        goal_size = task.achieved_goal().shape[0]
        self.observation_space = gymnasium.spaces.Dict(
            {
                "observation": task.physical_state_space,
                "achieved_goal": gymnasium.spaces.Box(-np.inf, np.inf, (goal_size,), np.float64),
                "desired_goal": gymnasium.spaces.Box(-np.inf, np.inf, (goal_size,), np.float64),
            }
        )
        self._low_level_steps = 0
        #: Called after every low-level step (e.g. to grab video frames at the task's frame rate).
        self.low_level_hook: Callable[[], None] | None = None

    def _act_one_step(self, action: Any) -> np.ndarray:
        """The low-level actions of every agent for one task step, given the prepared action: the
        rows of one ``(num_agents, action_size)`` array in agent order (`MultiRobotEnv.step_rows`)."""
        raise NotImplementedError

    def _prepare_action(self, action: Any) -> Any:
        """Validate the agent's action once per env step; the result goes to `_act_one_step`."""
        raise NotImplementedError

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        _, infos = self.task.reset(seed=seed, options=options)
        curriculum = self.goal_curriculum
        if curriculum is not None and not curriculum.done and "goal" not in (options or {}):
            infos = self._reset_to_curriculum_goal(options)
        self._demo_start = None
        if self.start_curriculum is not None and not options:
            drawn = self.start_curriculum.draw(self.np_random)
            if drawn is not None:
                infos = self._reset_on_demonstration(*drawn)
        self._low_level_steps = 0
        self._episode_succeeded = False
        first = infos[self.task.possible_agents[0]]
        info = self._info(first, success=first["is_success"])
        info["success_during_interval"] = False
        return self._goal_observation(), info

    def _reset_to_curriculum_goal(self, options: dict | None) -> dict:
        """Start the episode again from the bar's drawn start, on the curriculum's pull of the goal
        the task drew (the generator goes on: the robots' start noise is drawn again)."""
        task, start = self.task, self.task.bar_pose()
        goal = self.goal_curriculum.goal(start, task.goal_pose, position_tolerance=task.position_tolerance,
                                         heading_tolerance=task.heading_tolerance)
        _, infos = task.reset(options={**(options or {}), "bar": start, "goal": goal})
        return infos

    def _reset_on_demonstration(self, demo: Demo, steps: int) -> dict:
        """Start the episode on ``demo``'s way: the task reset on its seed, then its first ``steps``
        actions stepped again. The task's generator is left where the episode's own reset left it,
        so the task's resets go on drawing as without the demonstration."""
        task = self.task
        stream = task.np_random.bit_generator.state
        task.reset(seed=demo.seed)
        for rows in demo.actions[:steps]:
            task.step_rows(rows)
        task.np_random.bit_generator.state = stream
        self._demo_start = steps
        return task.infos()

    def step(self, action: Any):
        if not self.task.agents:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        prepared = self._prepare_action(action)
        success_during_interval = False
        terminated = truncated = False
        # The task's lean step: no observation or info dicts at each low-level step, only the
        # outcome; the infos of the interval's last step are built once, below.
        for _ in range(self.steps_per_action):
            success, task_terminated, task_truncated = self._step_task(self._act_one_step(prepared))
            self._low_level_steps += 1
            if self.low_level_hook is not None:
                self.low_level_hook()
            success_during_interval |= success
            if self.terminate_on_success and success:
                terminated = True
                break
            if task_truncated or task_terminated:
                truncated = True
                break
        observation = self._goal_observation()
        # Only the first agent's info is kept, so only it is built.
        info = self._info(self.task.info(self.task.possible_agents[0]), success=None)
        info["success_during_interval"] = success_during_interval
        # compute_reward of this observation's goals, which the task's last step already evaluated
        # (its fast path of the same test, equal bit for bit: tests/test_fast_paths.py).
        reward = 1.0 if self.task.goal_reached else 0.0
        info["is_success"] = reward > 0.0
        if self.goal_curriculum is not None:
            info["goal_fraction"] = self.goal_curriculum.fraction
            self._episode_succeeded |= info["is_success"]
            if terminated or truncated:
                self.goal_curriculum.episode_ended(self._episode_succeeded)
        if self.start_curriculum is not None:
            info["start_depth"] = self.start_curriculum.depth
            info["demo_start"] = self._demo_start
            self._episode_succeeded |= info["is_success"]
            if (terminated or truncated) and self._demo_start is not None:
                self.start_curriculum.episode_ended(self._episode_succeeded)
        if self.render_mode == "human":
            self.task.render()
        return observation, reward, terminated, truncated, info

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray | float:
        """The task's vectorised sparse reward (what `HerReplayBuffer` calls on relabelled goals)."""
        return self.task.compute_reward(achieved_goal, desired_goal, info)

    def render(self):
        return self.task.render()

    def close(self) -> None:
        self.task.close()

    def _goal_observation(self) -> dict[str, np.ndarray]:
        return {
            "observation": self.task.physical_state(),
            "achieved_goal": self.task.achieved_goal(),
            "desired_goal": self.task.desired_goal(),
        }

    def _info(self, first: dict[str, Any], *, success: bool | None) -> dict[str, Any]:
        """The goal env's info around the task's info of its first agent, ``first``."""
        info = {
            "low_level_steps": self._low_level_steps,
            "physics_unstable": bool(first.get("physics_unstable", False)),
            "task_info": first,
        }
        if success is not None:
            info["is_success"] = bool(success)
        return info


def check_curriculum_fits(curriculum: GoalCurriculum | None, task: MultiRobotEnv) -> GoalCurriculum | None:
    """``curriculum`` itself where ``task`` has what it pulls (a bar pose goal); else a ValueError."""
    if curriculum is None:
        return None
    if not isinstance(curriculum, GoalCurriculum):
        raise ValueError(f"goal_curriculum must be a GoalCurriculum or None, got {type(curriculum).__name__}")
    check_task_fits(task)
    return curriculum


class JointActionGoalEnv(TaskGoalEnv):
    """A task with all agents' low-level actions as one action (the no-skills baseline).

    Args:
        task: a task name or a task built with ``terminate_on_success=False``.
        steps_per_action: task steps each action is held for.
        terminate_on_success: end the episode at the first successful task step.
        task_kwargs: keyword arguments of the task (when ``task`` is a name).
        goal_curriculum: training goals pulled towards the bar's start (`GoalCurriculum`; bar
            pushes only), or None.
        start_curriculum: training episodes started on demonstrations (`StartCurriculum`), or None.
    """

    def __init__(
        self,
        task: str | MultiRobotEnv = "two_ant_reach_v0",
        *,
        steps_per_action: int = 1,
        terminate_on_success: bool = False,
        task_kwargs: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        goal_curriculum: GoalCurriculum | None = None,
        start_curriculum: StartCurriculum | None = None,
    ) -> None:
        super().__init__(
            task, steps_per_action=steps_per_action, terminate_on_success=terminate_on_success,
            task_kwargs=task_kwargs, render_mode=render_mode, goal_curriculum=goal_curriculum,
            start_curriculum=start_curriculum,
        )
        spaces = [self.task.action_space(a) for a in self.task.possible_agents]
        self._bounds = np.cumsum([0, *(space.shape[0] for space in spaces)])
        self.action_space = gymnasium.spaces.Box(
            np.concatenate([space.low for space in spaces]),
            np.concatenate([space.high for space in spaces]),
            dtype=np.float32,
        )

    def _prepare_action(self, action: Any) -> np.ndarray:
        joint = np.asarray(action)
        if joint.shape != self.action_space.shape:
            raise ActionError(
                f"joint action has shape {joint.shape}, expected {self.action_space.shape} "
                f"(the actions of {self.task.possible_agents}, concatenated)"
            )
        # The robots of a task share one action size, so each agent's part is one row.
        return joint.reshape(len(self.task.possible_agents), -1)

    def _act_one_step(self, actions: np.ndarray) -> np.ndarray:
        return actions
