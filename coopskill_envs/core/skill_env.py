"""What every single-robot skill env shares: one robot in an arena, reward-free, Gymnasium API.

A skill env runs on the same loop as every task. :class:`NullTask` is a
`~coopskill_envs.core.multi_robot_env.MultiRobotEnv` with one robot, no goal and no reward (as
dm_control's composer ``NullTask`` wraps one entity): reset, the validated step, the instability
check, rendering and the reset checks are the task layer's own code, not a copy.
:class:`SingleRobotSkillEnv` adapts it to the Gymnasium API (one observation, one action, reward
0.0, never terminated) and holds the hooks a skill env supplies.

The robot is one of the same :class:`~coopskill_envs.core.robot.Robot` classes the multi-agent
tasks attach, and the observation is the loop's per-agent observation (the robot's
proprioception followed by the task part, which a skill env leaves empty unless it observes
objects), so it is by construction the first ``proprioception_size`` entries of that robot's
per-agent observation in every task.
A subclass names its robot and arena and says what skill discovery sees (:meth:`skill_input`);
it lives in its robot's module (`coopskill_envs.robots.ant.AntSkillEnv`), named by the robot's
``SPEC.skill_env_entry_point``.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np

from coopskill_envs.core.multi_robot_env import RENDER_MODES, MultiRobotEnv
from coopskill_envs.core.robot import Robot


class NullTask(MultiRobotEnv, name="null_task"):
    """One robot in a scene with no goal and no reward: the `MultiRobotEnv` loop with nothing on top.

    Never terminated and never truncated by time; a physics blow-up truncates the episode as in
    every task. The episode start, the task part of the observation and the info come from
    ``skill_env``, the :class:`SingleRobotSkillEnv` this task runs for; error messages name the
    action after it (``"AntSkillEnv: action has shape ..."``).

    Args:
        robot: the robot, not yet attached.
        scene: the arena (and any objects), before the robot is attached.
        skill_env: the skill env whose hooks this task calls.
        frame_skip, render_mode, width, height, camera_name: as in `MultiRobotEnv`.
    """

    terminate_on_success = False

    def __init__(
        self,
        *,
        robot: Robot,
        scene: mujoco.MjSpec,
        skill_env: SingleRobotSkillEnv,
        frame_skip: int,
        render_mode: str | None,
        width: int,
        height: int,
        camera_name: str,
    ) -> None:
        self._scene = scene
        self._skill_env = skill_env
        self._task_observation_size = skill_env.task_observation_size
        kwargs = {"robot": robot, "scene": scene, "skill_env": skill_env, "frame_skip": frame_skip,
                  "render_mode": render_mode, "width": width, "height": height,
                  "camera_name": camera_name}
        super().__init__(
            robots=(robot,), frame_skip=frame_skip, max_cycles=None, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name, ezpickle_kwargs=kwargs,
        )
        self._no_goal = np.zeros(0)

    def _build_scene(self) -> mujoco.MjSpec:
        return self._scene

    def _bind_task(self) -> None:
        self._skill_env.model, self._skill_env.data = self.model, self.data
        self._skill_env._bind_task()

    @property
    def task_observation_size(self) -> int:
        return self._task_observation_size

    @property
    def task_state_size(self) -> int:
        return 0

    def _initialize_episode(self, rng: np.random.Generator, parsed_options: None) -> None:
        self._skill_env._initialize_episode(rng)

    def _task_observations(self) -> np.ndarray:
        return self._skill_env._task_observation()[None]

    def _task_state(self) -> np.ndarray:
        return self._no_goal

    def achieved_goal(self) -> np.ndarray:
        return np.zeros(0)

    def desired_goal(self) -> np.ndarray:
        return np.zeros(0)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Always 0: there is no goal."""
        return np.zeros(np.shape(achieved_goal)[:-1])

    def _evaluate_success(self) -> bool:
        return False

    def _task_info(self) -> dict[str, Any]:
        return {}

    def _plain_infos(self) -> dict[str, dict[str, Any]]:
        # The skill envs' info is their own (no success, no cycle count): see SingleRobotSkillEnv.
        return {self.possible_agents[0]: self._skill_env._info(physics_unstable=self._outcome[1])}

    def _infos(self) -> dict[str, dict[str, Any]]:
        return self._plain_infos()

    def info(self, agent: str) -> dict[str, Any]:
        return self._plain_infos()[agent] if agent in self.possible_agents else super().info(agent)

    def _agent_label(self, agent: str) -> str:
        return type(self._skill_env).__name__


class SingleRobotSkillEnv(gymnasium.Env, abc.ABC):
    """Base class of the skill envs: the Gymnasium face of a :class:`NullTask` (:attr:`task`).

    ``model``, ``data`` and the generator (``np_random``) are the task's. Bad actions raise the
    task layer's `~coopskill_envs.core.errors.ActionError`, refused resets its
    `~coopskill_envs.core.errors.ResetError`; ``info`` holds ``skill_input``,
    ``physics_unstable`` and :meth:`_extra_info`. Stepping after a truncated step (a physics
    blow-up) needs a ``reset`` first, as in every task.

    Args:
        robot: the robot, not yet attached.
        scene: the arena (and any objects), before the robot is attached.
        skill_input_size: length of :meth:`skill_input`.
        frame_skip: physics steps per env step.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        width: rendered image width, pixels.
        height: rendered image height, pixels.
        camera_name: the scene camera used for rendering.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": list(RENDER_MODES), "render_fps": 20}
    #: Length of :meth:`_task_observation`, the part of the observation after the proprioception.
    task_observation_size: int = 0

    def __init__(
        self,
        *,
        robot: Robot,
        scene: mujoco.MjSpec,
        skill_input_size: int,
        frame_skip: int,
        render_mode: str | None,
        width: int,
        height: int,
        camera_name: str = "overview",
    ) -> None:
        self.robot = robot
        self._agent = robot.name
        #: The one-robot, reward-free task this env runs on; it sets :attr:`model` and :attr:`data`.
        self.task = NullTask(
            robot=robot, scene=scene, skill_env=self, frame_skip=frame_skip, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name,
        )
        self.frame_skip = self.task.frame_skip
        self.dt = self.task.dt
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.dt)}
        self.render_mode = render_mode

        self.action_space = robot.action_space
        self.observation_space = self.task.observation_space(self._agent)
        #: Space of :meth:`skill_input`.
        self.skill_input_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (skill_input_size,), np.float64
        )

    # --- what a subclass supplies ------------------------------------------------------------
    @abc.abstractmethod
    def skill_input(self) -> np.ndarray:
        """What skill discovery (phi, the discriminator) sees, a new array."""

    def _bind_task(self) -> None:
        """Resolve the names of task objects in :attr:`model`; called once."""

    def _initialize_episode(self, rng: np.random.Generator) -> None:
        """Write the initial state of non-robot objects into :attr:`data`."""

    def _task_observation(self) -> np.ndarray:
        """What the observation holds after the proprioception, ``(task_observation_size,)``."""
        return np.zeros(self.task_observation_size)

    def _extra_info(self) -> dict[str, Any]:
        """Diagnostics added to ``info``."""
        return {}

    def _in_policy_frame(self, observation: np.ndarray) -> np.ndarray:
        """The observation as the policy sees it (a skill env with a ``frame`` turns it); as is."""
        return observation

    # --- Gymnasium API -----------------------------------------------------------------------
    # Gymnasium (its np_random property, check_env) reads the generator as ``_np_random``; the
    # task owns it, so that the robot's and the objects' start noise come from one generator.
    @property
    def _np_random(self) -> np.random.Generator:
        return self.task._np_random

    @_np_random.setter
    def _np_random(self, generator: np.random.Generator) -> None:
        self.task._np_random = generator

    @property
    def _np_random_seed(self) -> int | None:
        return self.task._np_random_seed

    @_np_random_seed.setter
    def _np_random_seed(self, seed: int | None) -> None:
        self.task._np_random_seed = seed

    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode. ``seed`` is ``None`` or an int >= 0; ``options`` is ``None`` or a
        mapping of its task's `reset_option_keys` (a skill env without an object has none: any key
        is refused, as an unknown key of every task is). Both are checked before anything changes:
        a refused reset raises a `~coopskill_envs.core.errors.ResetError` and leaves the env and its
        RNG as they were."""
        observations, infos = self.task.reset(seed=seed, options=options)
        return self._in_policy_frame(observations[self._agent]), infos[self._agent]

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        agent = self._agent
        observations, _, _, truncations, infos = self.task.step({agent: action})
        return self._in_policy_frame(observations[agent]), 0.0, False, truncations[agent], infos[agent]

    def render(self) -> np.ndarray | None:
        return self.task.render()

    def close(self) -> None:
        self.task.close()

    # --- internals ---------------------------------------------------------------------------
    def _info(self, *, physics_unstable: bool) -> dict[str, Any]:
        return {
            "skill_input": self.skill_input(),
            "physics_unstable": physics_unstable,
            **self._extra_info(),
        }
