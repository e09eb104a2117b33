"""What every single-robot skill env shares: one robot in an arena, reward-free, Gymnasium API.

The robot is one of the same :class:`~coopskill_envs.robots.base.Robot` classes the multi-agent
tasks attach, so the observation here (``robot.proprioception``) is by construction the first
``proprioception_size`` entries of that robot's per-agent observation in every task.
A subclass names its robot and arena and says what skill discovery sees (:meth:`skill_input`).
"""

from __future__ import annotations

import abc
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np

from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.multi_robot_env import (
    RENDER_MODES,
    instability_warning_count,
    render_in_own_context,
)
from coopskill_envs.robots.base import Robot


class SingleRobotSkillEnv(gymnasium.Env, abc.ABC):
    """Base class of the skill envs.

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
        check_positive_int("frame_skip", frame_skip)
        check_positive_int("width", width)
        check_positive_int("height", height)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, got {render_mode!r}")
        self.robot = robot
        robot.attach(scene)
        self.model = scene.compile()
        self.data = mujoco.MjData(self.model)
        robot.bind(self.model)
        self._bind_task()
        self.frame_skip = int(frame_skip)
        self.dt = self.model.opt.timestep * self.frame_skip
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.dt)}
        self.render_mode = render_mode
        self._width, self._height, self._camera_name = int(width), int(height), camera_name
        self._renderer = None

        self.action_space = robot.action_space
        self.observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (robot.proprioception_size,), np.float64
        )
        #: Space of :meth:`skill_input`.
        self.skill_input_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (skill_input_size,), np.float64
        )
        self._low = self.action_space.low.astype(np.float64)
        self._high = self.action_space.high.astype(np.float64)
        self._warning_numbers = self.data.warning.number
        self._warning_counts = instability_warning_count(self._warning_numbers)

    # --- what a subclass supplies ------------------------------------------------------------
    @abc.abstractmethod
    def skill_input(self) -> np.ndarray:
        """What skill discovery (phi, the discriminator) sees, a new array."""

    def _bind_task(self) -> None:
        """Resolve the names of task objects in :attr:`model`; called once."""

    def _initialize_episode(self, rng: np.random.Generator) -> None:
        """Write the initial state of non-robot objects into :attr:`data`."""

    def _extra_info(self) -> dict[str, Any]:
        """Diagnostics added to ``info``."""
        return {}

    def _observation(self) -> np.ndarray:
        """The policy's observation: the proprioception, unless a subclass adds to it (and sets
        :attr:`observation_space` to match)."""
        return self.robot.proprioception(self.data)

    # --- Gymnasium API -----------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        self.robot.reset(self.model, self.data, self.np_random)
        self._initialize_episode(self.np_random)
        mujoco.mj_forward(self.model, self.data)
        self._warning_counts = self._instability_warning_count()
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info(physics_unstable=False)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"{type(self).__name__}: action has shape {action.shape}, "
                f"expected {self.action_space.shape}"
            )
        if not np.isfinite(action).all():
            raise ValueError(
                f"{type(self).__name__}: action has non-finite values {action.tolist()}, "
                "expected finite numbers"
            )
        self.robot.apply_action(self.data, np.clip(action, self._low, self._high))
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        warnings = self._instability_warning_count()
        physics_unstable = warnings != self._warning_counts
        self._warning_counts = warnings
        if self.render_mode == "human":
            self.render()
        obs = self._observation()
        return obs, 0.0, False, physics_unstable, self._info(physics_unstable=physics_unstable)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; pass render_mode=...")
            return None
        if self._renderer is None:
            from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

            self._renderer = MujocoRenderer(
                self.model, self.data, width=self._width, height=self._height,
                camera_name=self._camera_name, max_geom=2000,
            )
        return render_in_own_context(self._renderer, self.render_mode)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- internals ---------------------------------------------------------------------------
    def _info(self, *, physics_unstable: bool) -> dict[str, Any]:
        return {
            "skill_input": self.skill_input(),
            "physics_unstable": physics_unstable,
            **self._extra_info(),
        }

    def _instability_warning_count(self) -> int:
        return instability_warning_count(self._warning_numbers)
