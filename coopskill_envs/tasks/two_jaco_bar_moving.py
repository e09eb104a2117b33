"""Two Kinova Jaco arms lift a long, heavy bar off a table together, carry it to a goal pose, position *and* heading, and put it down there at rest.

(Card written below once measured.)

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)` and `raw_env(**kwargs)` take the fields of
`TwoJacoBarMovingArguments`, which the env keeps as `env.arguments`. A bad value raises a
`ValueError` naming the argument, what was expected and what came; an unknown name, a `TypeError`.

## Version history
* v0: first release.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np

from coopskill_envs.arenas import table_arena
from coopskill_envs.core.checks import check_finite, check_non_negative, check_positive
from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.task_arguments import RenderArguments
from coopskill_envs.robots.jaco import (
    JACO_FRAME_SKIP,
    JACO_TABLE_TOP,
    JACO_TIMESTEP,
    Jaco,
)
from coopskill_envs.tasks.bar import (
    _F_COS2,
    _F_SIN2,
    _F_VX,
    _F_VY,
    _F_X,
    _F_Y,
    _F_YAW_RATE,
    BAR_OBSERVATION_SIZE,
    BarConfig,
    BarPushEnv,
    RectangleRegion,
    RestRule,
    TurnGoals,
    at_rest,
    pose_reached,
)

#: Cross-section of the bar, metres: narrow enough for the three-finger hand to close on.
BAR_WIDTH = 0.04
BAR_HEIGHT = 0.04
#: Table depth along x (the bases stand on its top, `TABLE_INSET` in from its near edge) and its
#: half-length along y beyond each arm, metres.
TABLE_DEPTH = 1.0
TABLE_INSET = 0.12
TABLE_MARGIN = 0.5
#: Each arm's grip-site workspace, base frame, metres: wide enough across (y +-0.5 m) that an arm
#: reaches the bar's centre as well as its own end, so that a lone arm's failure is the physics'.
ARM_WORKSPACE = ((0.2, -0.5, 0.015), (0.75, 0.5, 0.4))
#: Grip-site target at reset, base frame, metres: above the arm's end of the bar.
ARM_HOME = (0.4, 0.0, 0.15)
#: Goals: heading changes of 0.1-0.3 rad either way, each end advancing 0.05-0.3 m away from the arms.
GOAL_HEADING_CHANGE = (0.1, 0.3)
GOAL_END_ADVANCE = (0.05, 0.3)
#: Length of the goal view: the bar task's resting view (7), then how high the bar's higher end is
#: above where it rests (m) and whether the bar has been lifted (0 or 1).
JACO_BAR_GOAL_SIZE = 9
#: Length of the task part of each agent's observation: the bar tasks' 17, then the bar centre's
#: height minus the own grip site's (m), and the lifted flag.
JACO_BAR_OBSERVATION_SIZE = BAR_OBSERVATION_SIZE + 2


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoJacoBarMovingArguments(RenderArguments):
    """The arguments of v0 (`TwoJacoBarMovingEnv`): the table of its card."""

    max_cycles: int = 200
    """steps per episode before truncation (10 s)"""
    bar_length: float = 0.8
    """bar length, m"""
    bar_mass: float = 5.0
    """bar mass, kg"""
    bar_friction: float = 3.0
    """bar's sliding friction against the table and the fingers"""
    goal_heading_change: tuple[float, float] = GOAL_HEADING_CHANGE
    """range of the magnitude of the goal's heading change, either way, rad"""
    goal_end_advance: tuple[float, float] = GOAL_END_ADVANCE
    """range of each bar end's advance away from the arms (+x), m (max - min must be at least
    `bar_length * sin(max heading change)`)"""
    position_tolerance: float = 0.04
    """success radius of the bar centre, m"""
    heading_tolerance: float = 0.08
    """success bound of the heading error, rad"""
    rest_speed: float = 0.01
    """success needs the bar's centre slower than this in the table plane, m/s"""
    rest_yaw_rate: float = 0.05
    """success needs the bar's yaw rate under this in magnitude, rad/s"""
    lift_height: float = 0.03
    """the bar counts as lifted once both its ends are this far above where they rest, m"""
    lie_tolerance: float = 0.01
    """success needs both ends of the bar within this of where they rest on the table, m"""
    bar_start_noise: tuple[float, float] = (0.02, 0.05)
    """uniform start noise on the bar's x-y (m) and heading (rad)"""
    arm_spacing: float = 0.8
    """distance between the two arm bases along y, m"""
    arm_workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = ARM_WORKSPACE
    """each arm's grip-site target box `(low, high)`, base frame, m"""
    arm_home: tuple[float, float, float] = ARM_HOME
    """each arm's grip-site position at reset, base frame, m"""
    bar_start_x: float = 0.4
    """nominal x of the bar's centre at the start (the bases are at x = 0), m"""
    terminate_on_success: bool = True
    """end the episode at the first success step"""
    frame_skip: int = JACO_FRAME_SKIP
    """physics steps (0.002 s each) per env step"""

    def __post_init__(self) -> None:
        spacing = self.arm_spacing
        if not (isinstance(spacing, (int, float)) and not isinstance(spacing, bool)
                and math.isfinite(spacing) and spacing >= 0.4):
            raise ValueError(f"arm_spacing must be a finite number >= 0.4 m (two Jaco bases side by side), "
                             f"got {spacing!r}")
        check_finite("bar_start_x (m)", self.bar_start_x)
        check_positive("lift_height (m)", self.lift_height)
        check_positive("lie_tolerance (m)", self.lie_tolerance)
        if self.lie_tolerance >= self.lift_height:
            raise ValueError(f"lie_tolerance must be below lift_height (a bar lying down is not lifted), got "
                             f"lie_tolerance={self.lie_tolerance!r}, lift_height={self.lift_height!r}")
        check_non_negative("bar_friction", self.bar_friction)
        self.goal_rule()

    def goal_rule(self) -> dict[str, Any]:
        """The goals and the rest rule as `BarPushEnv` takes them (v2's rules)."""
        try:
            goals = TurnGoals(heading_change=self.goal_heading_change, end_advance=self.goal_end_advance)
            goals.check_fits(self.bar_length)
        except (TypeError, ValueError) as error:
            raise ValueError(f"goal_heading_change / goal_end_advance: {error}") from None
        try:
            rest = RestRule(max_speed=self.rest_speed, max_yaw_rate=self.rest_yaw_rate)
        except (TypeError, ValueError) as error:
            raise ValueError(f"rest_speed / rest_yaw_rate: {error}") from None
        return {"goals": goals, "rest": rest, "goal_distance": None, "goal_heading_range": None}


def lifted_and_lying(raise_, lifted, desired_lifted, *, lie_tolerance: float):
    """The lift part of success on the last two entries of a goal view: the bar lies on the table
    (its higher end at most ``lie_tolerance`` above where it rests) and has been lifted if the
    desired view asks for it. Only comparisons, so floats and arrays answer alike."""
    return (raise_ <= lie_tolerance) & (lifted >= desired_lifted)


class TwoJacoBarMovingEnv(
    BarPushEnv, name="two_jaco_bar_moving_v0", render_fps=20, arguments=TwoJacoBarMovingArguments,
):
    """Two Jaco arms lift, carry and put down a heavy bar on a table; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        args = self.arguments = self.Arguments(**kwargs)
        bar = BarConfig(length=args.bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=args.bar_mass,
                        friction=args.bar_friction)
        self.arm_spacing = float(args.arm_spacing)
        half = self.arm_spacing / 2.0
        try:
            robots = [
                Jaco(f"jaco_{i}", index=i, base_pos=(0.0, y, JACO_TABLE_TOP), workspace=args.arm_workspace,
                     home=args.arm_home, frame_skip=args.frame_skip)
                for i, y in enumerate((-half, half))
            ]
        except (TypeError, ValueError) as error:
            raise ValueError(f"arm_workspace / arm_home: {error}") from None
        self.lift_height = float(args.lift_height)
        self.lie_tolerance = float(args.lie_tolerance)
        self._table_center = (TABLE_DEPTH / 2.0 - TABLE_INSET, 0.0)
        self._table_half_size = (TABLE_DEPTH / 2.0, half + TABLE_MARGIN, JACO_TABLE_TOP / 2.0)
        self._lifted = False
        super().__init__(
            robots=robots, robot_root_bodies=[f"jaco_{i}/b_base" for i in range(2)],
            bar=bar, bar_rest_height=JACO_TABLE_TOP,
            bar_start=(float(args.bar_start_x), 0.0, math.pi / 2), push_direction=-math.pi / 2,
            bar_start_noise=args.bar_start_noise, **args.goal_rule(),
            position_tolerance=args.position_tolerance, heading_tolerance=args.heading_tolerance,
            terminate_on_success=args.terminate_on_success, frame_skip=args.frame_skip,
            max_cycles=args.max_cycles, render_mode=args.render_mode, width=args.width,
            height=args.height, camera_name="overview", render_preset=args.render_preset,
            ezpickle_kwargs=args.as_kwargs(),
        )

    @property
    def pose_region(self) -> RectangleRegion:
        (x, y), (half_x, half_y, _) = self._table_center, self._table_half_size
        return RectangleRegion(low=(x - half_x, y - half_y), high=(x + half_x, y + half_y))

    def _start_keep_out(self) -> list[tuple[np.ndarray, float]]:
        # A bar given in the options must not lie on an arm's base (0.1 m across) or under its
        # first links.
        return [(np.asarray(robot.base_pos[:2]), 0.15) for robot in self.robots]

    def _build_scene(self) -> mujoco.MjSpec:
        scene = table_arena(table_center=self._table_center, table_half_size=self._table_half_size,
                            view_distance=2.2, timestep=JACO_TIMESTEP)
        self._add_bar(scene)
        return scene

    def _bind_task(self) -> None:
        super()._bind_task()
        self._rest_z = self.bar_rest_height + self.bar.height / 2.0

    @property
    def task_observation_size(self) -> int:
        return JACO_BAR_OBSERVATION_SIZE

    # --- episode ----------------------------------------------------------------------------
    def _initialize_episode(self, rng: np.random.Generator, options) -> None:
        super()._initialize_episode(rng, options)
        self._lifted = False

    def _after_physics_step(self) -> None:
        super()._after_physics_step()
        if not self._lifted and self.bar_end_heights().min() >= self.lift_height:
            self._lifted = True

    def bar_end_heights(self) -> np.ndarray:
        """``(2,)``: how far each end of the bar's centre line is above where it rests on the table
        (local -x end first), metres."""
        qpos = self._bar_qpos_now
        w, x, y, z = qpos[3:7].tolist()
        # World z of the bar's local x axis (third entry of the rotation's first column).
        axis_z = 2.0 * (x * z - w * y)
        rise = float(qpos[2]) - self._rest_z
        along = self._half_length * axis_z
        return np.array([rise - along, rise + along])

    @property
    def lifted(self) -> bool:
        """Whether both ends of the bar have been ``lift_height`` above the table in this episode."""
        return self._lifted

    # --- goal view ----------------------------------------------------------------------------
    def achieved_goal(self) -> np.ndarray:
        """The bar task's resting view (pose, centre velocity, yaw rate), then its higher end's
        height above where it rests (m) and the lifted flag."""
        return np.concatenate((super().achieved_goal(),
                               (self.bar_end_heights().max(), 1.0 if self._lifted else 0.0)))

    def desired_goal(self) -> np.ndarray:
        """The goal pose view, zero velocities, zero height, and 1: lifted on the way."""
        return np.concatenate((super().desired_goal(), (0.0, 1.0)))

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        a = np.asarray(achieved_goal, dtype=np.float64)
        d = np.asarray(desired_goal, dtype=np.float64)
        reward = np.asarray(super().compute_reward(a[..., :7], d[..., :7], info), dtype=np.float64)
        # The lift is asked for by the desired view (1 in the env's own goal), as HER relabels it: a
        # goal taken from a state whose bar was never lifted does not ask for one.
        reward = reward * lifted_and_lying(a[..., 7], a[..., 8], d[..., 8], lie_tolerance=self.lie_tolerance)
        return reward if reward.ndim else float(reward)

    def _evaluate_success(self) -> bool:
        # The bar task's test on the same numbers (its features kept for this step's observations
        # and infos), then the lift part.
        f = self._features = self._bar_features()
        gx, gy, gc, gs = self._goal_list
        if not pose_reached(f[_F_X], f[_F_Y], f[_F_COS2], f[_F_SIN2], gx, gy, gc, gs,
                            squared_tolerance=self._squared_tolerance,
                            cos_double_tolerance=self._cos_tolerance, sqrt=math.sqrt):
            return False
        if not at_rest(f[_F_VX], f[_F_VY], f[_F_YAW_RATE], rule=self.rest):
            return False
        return bool(lifted_and_lying(float(self.bar_end_heights().max()), 1.0 if self._lifted else 0.0, 1.0,
                                     lie_tolerance=self.lie_tolerance))

    # --- observations -----------------------------------------------------------------------
    def _lift_columns(self) -> np.ndarray:
        """``(n_agents, 2)``: the bar centre's height minus each own grip site's, and the lifted flag."""
        centre_z = float(self._bar_qpos_now[2])
        lifted = 1.0 if self._lifted else 0.0
        return np.array([[centre_z - robot.grip_position(self.data)[2], lifted] for robot in self.robots])

    def _plain_task_observations(self) -> np.ndarray:
        """The bar tasks' task part (their card's table), then the bar centre's height above each
        arm's grip site and the lifted flag."""
        return np.concatenate((super()._plain_task_observations(), self._lift_columns()), axis=1)

    @fast_path_of("_plain_task_observations")
    def _task_observations(self) -> np.ndarray:
        return np.concatenate((super()._task_observations(), self._lift_columns()), axis=1)

    def _observations(self) -> dict[str, np.ndarray]:
        # The bar tasks' gathered rows (proprioception, then their task part), with the two lift
        # columns after them: the same numbers as _plain_observations.
        rows = np.stack(list(super()._observations().values()))
        rows = np.concatenate((rows, self._lift_columns()), axis=1)
        return dict(zip(self.possible_agents, rows))

    # --- info -----------------------------------------------------------------------------------
    def _plain_task_info(self) -> dict[str, Any]:
        """The bar tasks' shared info, then the bar's higher end above the table (m) and the lifted flag."""
        info = super()._plain_task_info()
        info["bar_raise"] = float(self.bar_end_heights().max())
        info["lifted"] = self._lifted
        return info

    @fast_path_of("_plain_task_info", exact=False)
    def _task_info(self) -> dict[str, Any]:
        info = super()._task_info()
        info["bar_raise"] = float(self.bar_end_heights().max())
        info["lifted"] = self._lifted
        return info

    @fast_path_of("_plain_infos")
    def _infos(self) -> dict[str, dict[str, Any]]:
        # _task_info and _agent_infos in one pass, in the base class's order (as the bar tasks').
        success, physics_unstable = self._outcome
        distance, heading_error, impulse, shares = self._info_numbers()
        shared = {
            "bar_distance": distance, "heading_error": heading_error,
            "contact_impulse_shares": np.array(shares), "bar_raise": float(self.bar_end_heights().max()),
            "lifted": self._lifted, "is_success": success, "physics_unstable": physics_unstable,
            "cycle": self._cycle,
        }
        return {
            agent: {"contact_impulse": value, "contact_impulse_share": share, **own, **shared}
            for agent, value, share, own in zip(
                self.possible_agents, impulse, shares, self._read_robot_infos(self.data)
            )
        }
