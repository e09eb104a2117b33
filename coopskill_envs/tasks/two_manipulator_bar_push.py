"""Two Fetch arms at one table push a long bar to a goal pose, position *and* heading.

![two_manipulator_bar_push_v1](../images/two_manipulator_bar_push.png)

A random-action rollout (`python -m coopskill_envs.play --task two_manipulator_bar_push_v1 --policy random --strip docs/images/two_manipulator_bar_push_strip.png`):

![two_manipulator_bar_push_v1 rollout](../images/two_manipulator_bar_push_strip.png)

*Left: the start, seen from across the table: the bar (orange) and its goal pose (green). Right:
the goal reached by the two scripted pushers (`benchmarks/bar_push_calibration.py images`).*

## Description
Two Fetch arms from Gymnasium-Robotics (`coopskill_envs.robots.fetch`, the arm of `FetchPush`)
stand side by side at the near edge of a long table, both facing +x. A bar lies across the table
in front of them, one end in front of each arm. Each episode samples a goal pose further across
the table: its centre `goal_distance` away and its heading within `goal_heading_range` of the
start heading. The team succeeds when the bar's centre is within `position_tolerance` of the goal
centre **and** its heading within `heading_tolerance` of the goal heading, modulo pi. The reward
is sparse and shared, as in `FetchPush`.

Why one arm is not enough, measured (`benchmarks/bar_planner.py`, table below): each arm's
gripper target is clipped to its workspace (`arm_workspace`), 0.2 m to either side of its base, so
an arm reaches only its own half of the bar, and in height a slab from 0.44 to 0.48 m, so that
its closed fingertips stay under the bar's top (0.45 m): an arm pushes the bar's side and can
neither press on its top nor reach over it. A push anywhere on one half turns the bar about its
far end (it rests on its four bottom corners): about 2.7 rad per metre that its centre moves,
wherever the arm pushes, so the shortest goal distance (0.15 m) turns it far beyond
`goal_heading_range` plus `heading_tolerance` (0.16 rad). Two arms pushing their two ends move it
straight. In v0 the gripper could go down onto the bar's top: one arm pressing on its end dragged
the bar to the goal in 20 of 20 episodes, which is why v1 exists.

## Agents
`arm_0` (base at y = -0.4 m, behind the bar's local -x end) and `arm_1` (y = +0.4 m).

## Action space
`Box(-1, 1, (3,), float32)` per agent: the gripper's position change over one step in the arm's
base frame (x forward, y left, z up), times 0.05 m (`FetchPush`'s scaling), applied through a
mocap weld and clipped to `arm_workspace`; the gripper is blocked closed and points down, as in
`FetchPush`. Clipping and errors as in every coopskill task.

## Observation space
`Box(-inf, inf, (23,), float64)` per agent; "own" is the observing arm's grip site x-y, world frame.

| index | quantity | unit |
|---|---|---|
| 0-5 | own proprioception, the layout of `coopskill_envs.robots.fetch` (grip position from the base, grip velocity, base frame) | m, m/s |
| 6-7 | bar centre minus own x-y | m |
| 8-9 | bar heading as (cos 2h, sin 2h) | |
| 10-11 | bar's local -x end minus own x-y | m |
| 12-13 | bar's local +x end minus own x-y | m |
| 14-15 | goal centre minus own x-y | m |
| 16-17 | goal heading as (cos 2h, sin 2h) | |
| 18-19 | bar centre x-y velocity | m/s |
| 20 | bar yaw rate | rad/s |
| 21-22 | teammate grip x-y minus own x-y | m |

`state()`: `Box(-inf, inf, (45,), float64)`: `qpos` (21: `arm_0`'s 7 joints, `arm_1`'s 7, the bar's
free joint), `qvel` (20), then the goal view (4). The mocap targets are not state: each step sets
them from the gripper's position.

## Goal view (for HER)
As in `two_ant_bar_push_v1`: `(x, y, cos 2h, sin 2h)` of the bar and of the goal pose, and a
vectorised `compute_reward` that is exactly the env's reward (`coopskill_envs.tasks.bar`).

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
Both arms at their home pose (`arm_home`), gripper link 0.45 m ahead of the base and 0.07 m above
the table (fingertips 3 cm above it), pointing down, without noise. The bar lies on the table at
`(bar_start_x, 0) = (0.56, 0)` with heading pi/2 (along y), plus
uniform noise `bar_start_noise` (m, rad). The goal centre lies straight ahead of the bar (+x, away
from the arms), along the bar's mean heading over the turn. `reset(options={"goal": (x, y,
heading)})` and `reset(options={"bar": (x, y, heading)})` fix the poses.

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping. Keys other than the ones below are ignored (Gymnasium's convention).

| key | value |
|---|---|
| `bar` | the bar's start pose `(x, y, heading)`, real numbers (a list, tuple or array; torch tensors too), metres and radians, with `abs(heading) <= 2 pi` and the whole bar (all four corners of its footprint) on the table top (x in [0.358, 0.958] m, y within `arm_spacing / 2` + 0.5 m of 0 at the defaults). The start noise is then not applied. |
| `goal` | the goal pose `(x, y, heading)`, the same rules. A goal that the start already reaches is refused: its centre within `position_tolerance` and its heading within `heading_tolerance` (modulo pi) of the start pose, each widened by the start noise when `bar` is not given (`bar_start_noise`, sqrt 2 times its x-y part). |

Everything is checked before anything changes. A refused reset raises
`coopskill_envs.core.ResetError` (a `ValueError`; `ResetTypeError`, also a `TypeError`, for a
value of the wrong type, e.g. a string pose or an `options` that is not a mapping) naming the
argument or key, what was expected and what came; the env, its random generator (a refused
reset with a seed does not reseed) and the running episode are then exactly as before, and
`step` carries on with that episode.

## Episode end
* Terminated when the success condition holds and `terminate_on_success` is true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable.

## Info
Every `info[agent]` holds `is_success`, `bar_distance` (m), `heading_error` (rad, modulo pi),
`contact_impulse` (this arm's contact impulse on the bar since reset, N s), `contact_impulse_share`,
`contact_impulse_shares` (every arm's share, in agent order), `grip_pos` (this arm's grip site, world, m), `physics_unstable` and `cycle`.

## Measurements behind the defaults
A planner with simulator access, `benchmarks/bar_planner.py` (`coopskill_envs.scripted.PushPlanner`):
it runs candidate closed-loop macros on a scratch copy of the env's `MjData`, executes the best
and plans again, the arms acting only through their own actions; a lone arm's partner is inert
(zero action). 20 episodes on the evaluation seeds (`baselines.evaluation.eval_seeds(20)`);
"budget": env steps simulated per episode. Machine: 2-core x86_64 VM (amx_tile), MuJoCo 4.0.1,
shared with other jobs. Candidates, for two arms: both push their end from the near side, each
by its own length (35); for a lone arm: side pushes at 9 points along the bar in its reach, from
either side, end-face pushes along the axis, presses on the bar's top dragged toward or away from
the goal (46-67 in reach), with the continuations of the best first one (`--beam 1`).

| planner, 20 episodes | command | v1 successes | v0 successes | contact shares (v1) | budget per episode (v1) |
|---|---|---|---|---|---|
| both arms, pushes | `python benchmarks/bar_planner.py --robots both` | 19 / 20 | 20 / 20 | 0.49 / 0.51 | 822 |
| `arm_0` alone, pushes and presses | `python benchmarks/bar_planner.py --robots 0` | 0 / 20 | 20 / 20 | 1.00 / 0.00 | 22,470 |
| `arm_1` alone, pushes and presses | `python benchmarks/bar_planner.py --robots 1` | 0 / 20 | 19 / 20 | 0.00 / 1.00 | 22,969 |
| both arms, shipped arm skills (d = 10) | `python benchmarks/bar_planner.py --over skills --robots both` | 15 / 20 | not run | 0.53 / 0.47 | 2,035 |
| `arm_0` alone, skills | `python benchmarks/bar_planner.py --over skills --robots 0` | 0 / 20 | not run | 1.00 / 0.00 | 5,920 |
| `arm_1` alone, skills | `python benchmarks/bar_planner.py --over skills --robots 1` | 0 / 20 | not run | 0.00 / 0.90 | 5,920 |

(v0 with `--task two_manipulator_bar_push_v0`; the v0 lone-arm figures at commit f9f09ce, with
`--beam 3`.) On v0 the lone arm pressed on its end of the bar and dragged it to the goal in two or
three macros; v1's slab under the bar's top leaves it side pushes only, which turn the bar about
its far end.

`python benchmarks/bar_push_calibration.py arm` (seeded), with the scripted pushers of
`coopskill_envs.scripted.arm_pushers` (each arm moves to a point behind its end and pushes along
the bar's normal toward its end's goal line). `tests/test_bar_push.py` checks the same on 20
seeds, `tests/test_bar_planner.py` the planners on 2.

| controller, 100 seeded episodes | successes (v1) | `arm_0`'s impulse share (v1) | successes (v0) |
|---|---|---|---|
| both arms push their ends | 98 / 100 | 0.49 | 100 / 100 |
| `arm_0` pushes, `arm_1` idle | 0 / 100 | 1.00 | 0 / 100 |
| `arm_1` pushes, `arm_0` idle | 0 / 100 | 0.00 | 0 / 100 |

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)`, `raw_env(**kwargs)` take:

| argument | default | meaning |
|---|---|---|
| `max_cycles` | 100 | steps per episode before truncation (4 s) |
| `bar_length` | 0.8 | bar length, m |
| `bar_mass` | 1.0 | bar mass, kg |
| `bar_friction` | 0.5 | bar's sliding friction against the table and the grippers |
| `goal_distance` | (0.15, 0.25) | range of the goal centre's distance from the start centre, m |
| `goal_heading_range` | 0.08 | largest goal heading change, rad |
| `position_tolerance` | 0.04 | success radius of the bar centre, m |
| `heading_tolerance` | 0.08 | success bound of the heading error, rad |
| `bar_start_noise` | (0.02, 0.05) | uniform start noise on the bar's x-y (m) and heading (rad) |
| `arm_spacing` | 0.8 | distance between the two arm bases along y, m |
| `arm_workspace` | ((0.45, -0.2, 0.44), (0.85, 0.2, 0.48)) | each arm's gripper-link target box `(low, high)`, base frame, m |
| `arm_home` | (0.45, 0.0, 0.47) | each arm's gripper-link target at reset, base frame, m |
| `bar_start_x` | 0.56 | nominal x of the bar's centre at the start (the bases are at x = 0), m |
| `terminate_on_success` | True | end the episode at the first success step |
| `frame_skip` | 20 | physics steps (0.002 s each) per env step, `FetchPush`'s |
| `render_mode` | None | `"rgb_array"` or `"human"` |
| `render_preset` | `"default"` | `"default"` (MuJoCo's look) or `"fast"` (no shadows, reflections or multisampling: about 10x the frame rate of software rendering) |
| `width`, `height` | 480 | rendered image size, pixels |

The bar's cross-section is 0.05 m x 0.05 m (`FetchPush`'s block). The table is `FetchPush`'s,
widened along y: 0.6 m deep, 0.4 m high, its near edge 0.358 m ahead of the bases.

## Version history
* v1: each arm's workspace is a slab under the bar's top (`arm_workspace` z 0.44-0.48 m, v0:
  0.44-0.75 m), its home pose in that slab behind the bar (`arm_home` (0.45, 0, 0.47), v0:
  (0.55, 0, 0.6)), and the bar starts further out to make room for it (`bar_start_x` 0.56 m, v0:
  0.52 m). Reason: in v0 one arm alone solved the task by pressing on the bar's top and dragging
  it (20/20 and 19/20 planned episodes, `flat_her` 6 of its 12 successes at 450,000 steps). Rules,
  rewards, observations and the other defaults are unchanged.
* v0 (retired: `two_manipulator_bar_push_v0`'s entry points raise an error naming v1;
  `TwoManipulatorBarPushV0Env` keeps its dynamics): first release.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import math

import mujoco

from coopskill_envs.arenas import table_arena
from coopskill_envs.robots.fetch import (
    FETCH_FRAME_SKIP,
    FETCH_HOME,
    FETCH_TABLE_TOP,
    FETCH_WORKSPACE,
    Fetch,
    fetch_table_layout,
)
from coopskill_envs.tasks.bar import BarConfig, BarPushEnv, RectangleRegion, RestRule, TurnGoals

#: Cross-section of the bar, metres (``FetchPush``'s block is 0.05 m).
BAR_WIDTH = 0.05
BAR_HEIGHT = 0.05
#: Table depth along x, metres, and its half-length along y beyond the outer arm, metres.
TABLE_DEPTH = 0.6
TABLE_MARGIN = 0.5
#: Nominal start of the bar's centre along x (the arms' bases are at x = 0), metres (v0: 0.52).
BAR_START_X = 0.56
#: Each arm's gripper-link workspace, base frame, metres: a slab whose top (0.48 m) keeps the
#: closed fingertips (0.0385 m below the link) under the bar's top (0.45 m), so that an arm pushes
#: the bar's side and can neither press on its top nor reach over it (v0: `FETCH_WORKSPACE`).
ARM_WORKSPACE = ((0.45, -0.2, 0.44), (0.85, 0.2, 0.48))
#: Gripper-link target at reset, base frame, metres: in the slab, behind the bar (v0: `FETCH_HOME`).
ARM_HOME = (0.45, 0.0, 0.47)
#: v2's goals: heading changes of 0.1-0.3 rad either way, each end advancing 0.08-0.32 m.
GOAL_HEADING_CHANGE = (0.1, 0.3)
GOAL_END_ADVANCE = (0.08, 0.32)
#: v2's nominal start of the bar's centre along x, metres: 3 cm nearer the arms than v1's, so
#: that an arm's reach (gripper link x <= 0.85 m) covers an end's largest advance.
V2_BAR_START_X = 0.53
#: v2's rest rule: the bar's centre under 1 cm/s and its yaw rate under 0.05 rad/s.
REST_SPEED = 0.01
REST_YAW_RATE = 0.05
#: The v0 defaults that v1 changed (`TwoManipulatorBarPushV0Env` keeps them).
V0_DEFAULTS = {"arm_workspace": FETCH_WORKSPACE, "arm_home": FETCH_HOME, "bar_start_x": 0.52}


class _FetchBarPush(BarPushEnv):
    """The arena, the arms and the bar of every version; the versions differ in their goal and
    success rules (their public classes below)."""

    def __init__(
        self, *, bar_length: float, bar_mass: float, bar_friction: float, arm_spacing: float,
        arm_workspace, arm_home, bar_start_x: float, ezpickle_kwargs: dict, **task_kwargs,
    ) -> None:
        bar = BarConfig(
            length=bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=bar_mass,
            friction=bar_friction,
        )
        if not (isinstance(arm_spacing, (int, float)) and math.isfinite(arm_spacing)
                and arm_spacing >= 0.7):
            raise ValueError(
                f"arm_spacing must be a finite number >= 0.7 m (the Fetch bases are 0.7 m wide), "
                f"got {arm_spacing!r}"
            )
        self.arm_spacing = float(arm_spacing)
        half = self.arm_spacing / 2.0
        try:
            robots = [
                Fetch(f"arm_{i}", index=i, base_pos=(0.0, y), workspace=arm_workspace, home=arm_home)
                for i, y in enumerate((-half, half))
            ]
        except (TypeError, ValueError) as error:
            raise ValueError(f"arm_workspace / arm_home: {error}") from None
        if not (isinstance(bar_start_x, (int, float)) and math.isfinite(bar_start_x)):
            raise ValueError(f"bar_start_x must be a finite number of metres, got {bar_start_x!r}")
        self._table_center, _ = fetch_table_layout((0.0, 0.0), 0.0, table_depth=TABLE_DEPTH)
        self._table_half_size = (TABLE_DEPTH / 2.0, half + TABLE_MARGIN, FETCH_TABLE_TOP / 2.0)
        super().__init__(
            robots=robots,
            robot_root_bodies=[f"arm_{i}/robot0:base_link" for i in range(2)],
            bar=bar, bar_rest_height=FETCH_TABLE_TOP, bar_start=(float(bar_start_x), 0.0, math.pi / 2),
            push_direction=-math.pi / 2, camera_name="overview", ezpickle_kwargs=ezpickle_kwargs,
            **task_kwargs,
        )

    @property
    def pose_region(self) -> RectangleRegion:
        (x, y), (half_x, half_y, _) = self._table_center, self._table_half_size
        return RectangleRegion(low=(x - half_x, y - half_y), high=(x + half_x, y + half_y))

    def _build_scene(self) -> mujoco.MjSpec:
        scene = table_arena(
            table_center=self._table_center, table_half_size=self._table_half_size,
            view_distance=2.2,
        )
        self._add_bar(scene)
        return scene

    def _agent_infos(self) -> list[dict]:
        infos = super()._agent_infos()
        for info, robot in zip(infos, self.robots):
            info["grip_pos"] = robot.grip_position(self.data).copy()
        return infos


def _arguments(local_variables: dict) -> dict:
    """A public ``__init__``'s arguments, for EzPickle (and the planners' scratch copies)."""
    return {k: v for k, v in local_variables.items() if k not in ("self", "__class__")}


class TwoManipulatorBarPushEnv(_FetchBarPush, name="two_manipulator_bar_push_v2", render_fps=25):
    """Two Fetch arms push a long bar on a table to a goal pose and leave it at rest there; see the
    module docstring (v2)."""

    def __init__(
        self,
        *,
        max_cycles: int = 100,
        bar_length: float = 0.8,
        bar_mass: float = 1.0,
        bar_friction: float = 0.5,
        goal_heading_change: tuple[float, float] = GOAL_HEADING_CHANGE,
        goal_end_advance: tuple[float, float] = GOAL_END_ADVANCE,
        position_tolerance: float = 0.04,
        heading_tolerance: float = 0.04,
        rest_speed: float = REST_SPEED,
        rest_yaw_rate: float = REST_YAW_RATE,
        bar_start_noise: tuple[float, float] = (0.02, 0.05),
        arm_spacing: float = 0.8,
        arm_workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = ARM_WORKSPACE,
        arm_home: tuple[float, float, float] = ARM_HOME,
        bar_start_x: float = V2_BAR_START_X,
        terminate_on_success: bool = True,
        frame_skip: int = FETCH_FRAME_SKIP,
        render_mode: str | None = None,
        render_preset: str = "default",
        width: int = 480,
        height: int = 480,
    ) -> None:
        kwargs = _arguments(locals())
        try:
            goals = TurnGoals(heading_change=goal_heading_change, end_advance=goal_end_advance)
            goals.check_fits(bar_length)
        except (TypeError, ValueError) as error:
            raise ValueError(f"goal_heading_change / goal_end_advance: {error}") from None
        try:
            rest = RestRule(max_speed=rest_speed, max_yaw_rate=rest_yaw_rate)
        except (TypeError, ValueError) as error:
            raise ValueError(f"rest_speed / rest_yaw_rate: {error}") from None
        super().__init__(
            bar_length=bar_length, bar_mass=bar_mass, bar_friction=bar_friction,
            arm_spacing=arm_spacing, arm_workspace=arm_workspace, arm_home=arm_home,
            bar_start_x=bar_start_x, ezpickle_kwargs=kwargs,
            goal_distance=None, goal_heading_range=None, goals=goals, rest=rest,
            bar_start_noise=bar_start_noise, position_tolerance=position_tolerance,
            heading_tolerance=heading_tolerance, terminate_on_success=terminate_on_success,
            frame_skip=frame_skip, max_cycles=max_cycles, render_mode=render_mode,
            width=width, height=height, render_preset=render_preset,
        )


class TwoManipulatorBarPushV1Env(_FetchBarPush, name="two_manipulator_bar_push_v1", render_fps=25):
    """The retired v1 of the task: goals straight ahead (``goal_distance``, ``goal_heading_range``)
    and success at the first step on the goal pose, moving or not. Its public module raises; this
    class keeps its dynamics reproducible (its pinned rollout digest, its measurements in
    docs/results.md)."""

    def __init__(
        self,
        *,
        max_cycles: int = 100,
        bar_length: float = 0.8,
        bar_mass: float = 1.0,
        bar_friction: float = 0.5,
        goal_distance: tuple[float, float] = (0.15, 0.25),
        goal_heading_range: float = 0.08,
        position_tolerance: float = 0.04,
        heading_tolerance: float = 0.08,
        bar_start_noise: tuple[float, float] = (0.02, 0.05),
        arm_spacing: float = 0.8,
        arm_workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = ARM_WORKSPACE,
        arm_home: tuple[float, float, float] = ARM_HOME,
        bar_start_x: float = BAR_START_X,
        terminate_on_success: bool = True,
        frame_skip: int = FETCH_FRAME_SKIP,
        render_mode: str | None = None,
        render_preset: str = "default",
        width: int = 480,
        height: int = 480,
    ) -> None:
        kwargs = _arguments(locals())
        super().__init__(
            bar_length=bar_length, bar_mass=bar_mass, bar_friction=bar_friction,
            arm_spacing=arm_spacing, arm_workspace=arm_workspace, arm_home=arm_home,
            bar_start_x=bar_start_x, ezpickle_kwargs=kwargs,
            goal_distance=goal_distance, goal_heading_range=goal_heading_range,
            bar_start_noise=bar_start_noise, position_tolerance=position_tolerance,
            heading_tolerance=heading_tolerance, terminate_on_success=terminate_on_success,
            frame_skip=frame_skip, max_cycles=max_cycles, render_mode=render_mode,
            width=width, height=height, render_preset=render_preset,
        )


class TwoManipulatorBarPushV0Env(TwoManipulatorBarPushV1Env, name="two_manipulator_bar_push_v0"):
    """The retired v0 of the task (:data:`V0_DEFAULTS`): its public module raises, this class keeps
    its dynamics reproducible (its pinned rollout digest, its measurements in docs/results.md)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**{**V0_DEFAULTS, **kwargs})
