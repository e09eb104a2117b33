"""Two Fetch arms at one table push a long bar to a goal pose, position *and* heading, and leave it there at rest.

![two_manipulator_bar_push_v2](../images/two_manipulator_bar_push.png)

A random-action rollout (`python -m coopskill_envs.play --task two_manipulator_bar_push_v2 --policy random --strip docs/images/two_manipulator_bar_push_strip.png`):

![two_manipulator_bar_push_v2 rollout](../images/two_manipulator_bar_push_strip.png)

*Left: the start, seen from across the table: the bar (orange) and its goal pose (green). Right:
the goal reached by the two scripted pushers (`experiments/bar_push_calibration.py images`).*

## Description
Two Fetch arms from Gymnasium-Robotics (`coopskill_envs.robots.fetch`, the arm of `FetchPush`)
stand side by side at the near edge of a long table, both facing +x. A bar lies across the table
in front of them, one end in front of each arm. Each episode samples a goal pose further across
the table that **turns** the bar: its heading changes by 0.1 to 0.3 rad, either way
(`goal_heading_change`), and each end of the bar advances along the push direction by 0.08 to
0.32 m (`goal_end_advance`), the two ends by amounts that differ by `bar_length * sin(turn)`
(`coopskill_envs.tasks.bar.TurnGoals`; goals are drawn area-uniformly over those pairs of
advances). The team succeeds when the bar's centre is within `position_tolerance` of the goal
centre, its heading within `heading_tolerance` of the goal heading (modulo pi), **and the bar is
at rest**: its centre slower than `rest_speed` and its yaw rate under `rest_yaw_rate` in
magnitude (`coopskill_envs.tasks.bar.RestRule`, ManiSkill's `is_static`). A bar pushed through the
goal pose does not succeed; one that stops on it does. The reward is sparse and shared, as in
`FetchPush`.

Why one arm is not enough, measured (`experiments/bar_planner.py`, table below: each lone arm's
planner 0/20 with 11 times the two arms' search budget): each arm's gripper target is clipped to
its workspace (`arm_workspace`), 0.2 m to either side of its base, so an arm reaches only its own
half of the bar, and in height a slab from 0.44 to 0.48 m, so that its closed fingertips stay
under the bar's top (0.45 m): an arm pushes the bar's side and can neither press on its top nor
reach over it. A push on one half turns the bar about a point near its far end (v1's planner
measured about 2.7 rad of turn per metre that the centre moves), and every goal asks the far end
to advance too, by at least 8 cm (`goal_end_advance`; the tolerances allow 4 cm of the centre plus
0.04 rad of heading, 1.6 cm at an end). Why a policy that looks at nothing does not win it,
measured (`experiments/bar_floors.py`, table below: 0.00 for every floor): a push that is the same
for both ends (a constant action of both arms, an open-loop schedule of both) leaves the heading
near where it started, and every goal turns it by at least 0.1 rad; a constant action of one arm
turns the bar without advancing its far end; and a bar that is still being pushed is not at rest.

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
free joint), `qvel` (20), then the goal pose view (4: `(x, y, cos 2h, sin 2h)`). The mocap targets
are not state: each step sets them from the gripper's position.

## Goal view (for HER)
`achieved_goal()`: `(7,)` = the bar's `(x, y, cos 2h, sin 2h)`, then its centre's x-y velocity
(m/s) and its yaw rate (rad/s). `desired_goal()`: `(7,)` = the goal pose's `(x, y, cos 2h, sin 2h)`,
then zeros. The vectorised `compute_reward` is exactly the env's reward: the pose test on the
first four entries and the rest test on the achieved velocities; it ignores the desired view's
velocity entries, so a relabelled goal still asks for rest (`coopskill_envs.tasks.bar`).

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
Both arms at their home pose (`arm_home`), gripper link 0.45 m ahead of the base and 0.07 m above
the table (fingertips 3 cm above it), pointing down, without noise. The bar lies on the table at
`(bar_start_x, 0) = (0.53, 0)` with heading pi/2 (along y), plus uniform noise `bar_start_noise`
(m, rad). The goal lies ahead of the bar (+x, away from the arms), along the chord of its turn.
`reset(options={"goal": (x, y, heading)})` and `reset(options={"bar": (x, y, heading)})` fix the
poses.

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping whose keys are among the ones below. An unknown key (a typo such as `goals` for
`goal`) raises `coopskill_envs.core.ResetOptionError` listing the known keys; until 2026-12-25
(issue 38) it was ignored, Gymnasium's convention, so a typo silently drew a random goal. PettingZoo's API tests'
probe, `options={"options": 1}`, is accepted and ignored.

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
* Terminated when the success condition holds (at rest on the goal) and `terminate_on_success` is
  true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable.

Evaluations report the **success once** (at some step: where the episode ends by default) beside
the **success at the end** (at the last step, with `terminate_on_success=False`), as ManiSkill
does (`baselines.run.evaluation`).

## Info
Every `info[agent]` holds `is_success`, `bar_distance` (m), `heading_error` (rad, modulo pi),
`contact_impulse` (this arm's contact impulse on the bar since reset, N s), `contact_impulse_share`,
`contact_impulse_shares` (every arm's share, in agent order), `grip_pos` (this arm's grip site, world, m), `physics_unstable` and `cycle`.

## Measurements behind the defaults
Every figure below on the 20 evaluation seeds (`baselines.run.evaluation.eval_seeds(20)`), the task
run with termination off so that one episode gives "once" (success at some step, where the
episode ends by default) and "at the end" (at its last step). Machine: AMD EPYC, 2 cores usable
(shared with two other jobs), AMX no, MuJoCo 4.2.0, torch 2.13.0+cpu, measured at the commit
that added this card.

**Planners** (`experiments/bar_planner.py`, `coopskill_envs.scripted.PushPlanner`): it runs
candidate closed-loop macros on a scratch copy of the env's `MjData`, executes the best and plans
again, the arms acting only through their own actions; a lone arm's partner is inert (zero
action). "budget": env steps simulated per episode. Candidates, for two arms: both push their end
from the near side, each by its own length (35), one pushes its end face along the axis (6), and
a hold (zero actions for 5 steps: lets the bar settle on the goal); for a lone arm: side pushes at
9 points along the bar in its reach, from either side (pivoting about the far end, pulling back,
pushing nearest the centre), end-face pushes along the axis, presses on the bar's top dragged
toward or away from the goal (46-67 in reach), and the hold.

| planner, 20 episodes | command | once | at the end | final distance / heading error (median) | contact shares | budget per episode | wall |
|---|---|---:|---:|---:|---:|---:|---:|
| both arms, pushes | `python experiments/bar_planner.py --robots both` | **0.95** (19/20) | **0.95** (19/20) | 0.006 m / 0.005 rad | 0.51 / 0.49 | 1,292 | 20 s |
| both arms, every action scaled by 0.6 (the hierarchy's ant scale) | `python experiments/bar_planner.py --robots both --action-scale 0.6` | **0.95** (19/20) | **0.95** (19/20) | 0.017 m / 0.002 rad | 0.48 / 0.52 | 1,997 | 34 s |
| `arm_0` alone, pushes and presses | `python experiments/bar_planner.py --robots 0 --beam 0` | **0.00** (0/20) | **0.00** (0/20) | 0.165 m / 0.033 rad | 0.54 / 0.06 | 14,532 (11x) | 457 s |
| `arm_1` alone, pushes and presses | `python experiments/bar_planner.py --robots 1 --beam 0` | **0.00** (0/20) | **0.00** (0/20) | 0.146 m / 0.030 rad | 0.04 / 0.66 | 13,899 (11x) | 456 s |
| `arm_0` alone, with every candidate's continuations (`--beam 1`), 5 episodes | `python experiments/bar_planner.py --robots 0 --beam 1 --episodes 5` | 0.00 (0/5) | 0.00 (0/5) | 0.176 m / 0.148 rad | 0.19 / 0.01 | 33,944 (26x) | 350 s |

The two arms' failure at full scale (seed 1000015) ends 4.5 cm from the goal centre with the
heading right (0.000 rad), as do the failures at the ladder's lower levels below. In 8 of `arm_0`'s 20
episodes and 6 of `arm_1`'s no lone candidate improved on holding still, so the arm never touched
the bar (with `--beam 1`, two macros ahead, 4 of 5); the inert partner's share (0.06, 0.04) is the
bar pushed into its gripper.

**Floors** (`python experiments/bar_floors.py --uneven`): policies that look at nothing. "moved":
the fraction of episodes whose bar ends >= 0.1 m or >= 0.1 rad from its start. A grid row gives
its best policy (54 constant actions: forward 0.05-1.0 times sideways -0.5, 0, 0.5, for both arms,
`arm_0` alone and `arm_1` alone; 30 schedules: both push forward at 0.1-1.0 for 5-40 steps, then
hold still). The uneven schedules (each arm pushes at 0.3 for its own 0-30 steps, then holds) are
not a floor of the issue but the best that one fixed pair of pushes does (a fixed pair turns the
bar one way only; the goals spread over both directions and over 0.24 m of advance for each end,
against a tolerance of 0.04 m and 0.04 rad): 0.25, so no single push lands most goals.

| floor (20 episodes) | success once | at the end | moved | note |
|---|---:|---:|---:|---|
| zero actions | 0.00 | 0.00 | 0.00 | |
| random actions (uniform, seeded by the episode) | 0.00 | 0.00 | 0.90 | |
| constant actions (54 policies) | 0.00 | 0.00 | 0.75 (mean) | none above 0.05 |
| open-loop schedules, both arms (30 policies) | 0.00 | 0.00 | 0.58 (mean) | none above 0.05 |
| `random_skills` (the shipped `arm` skills drawn at random every 10 steps, `baselines.random_skills`'s defaults; skill seed 0) | 0.00 | 0.00 | **1.00** | |
| the same skills at random every **5** steps, skill seeds 0 / 1 / 2 (found by the comparison of 2026-12-24; measured again 2026-12-25 with `experiments/bar_floors.random_skills_floor(..., primitives="arm", skill_interval=5, skill_seed=S)`) | **0.10** / 0.05 / 0.00 (mean 0.05) | 0.05 / 0.00 / 0.00 | 1.00 | the best floor measured |
| uneven open-loop schedules (42 policies; not a floor, see above) | 0.25 | 0.25 | 0.74 (mean) | best: `arm_0` 15 steps, `arm_1` 30; 8 above 0.05 |

(`python experiments/bar_floors.py --uneven`, 712 s beside two other jobs.)

**Difficulty ladder**: the main knob is `goal_heading_change`; the defaults are the level that
meets the need-two, margin and floor targets (issue 24).

| `goal_heading_change` (rad) | two arms, once / at the end | two arms at scale 0.6 | random actions | best constant action (54) | best schedule of both arms (30) | best uneven schedule (42) |
|---|---:|---:|---:|---:|---:|---:|
| (0.0, 0.1): nearly straight, as v1 | 0.80 / 0.80 | 0.85 / 0.85 | 0.10 / 0.00 | 0.00 / 0.00 | **0.30 / 0.30** (both at 0.5 for 10 steps; 10 of 30 above 0.05) | 0.25 / 0.25 |
| (0.05, 0.2) | 0.90 / 0.90 | 0.90 / 0.85 | 0.05 / 0.05 | 0.00 / 0.00 | 0.00 / 0.00 | 0.25 / 0.25 |
| **(0.1, 0.3), the default** | **0.95 / 0.95** | **0.95 / 0.95** | 0.00 / 0.00 | 0.00 / 0.00 | 0.00 / 0.00 | 0.25 / 0.25 |

(`python experiments/bar_planner.py --robots both [--action-scale 0.6] --task-kwargs
"{'goal_heading_change': (0.0, 0.1)}"` and `python experiments/bar_floors.py --uneven --no-skills
--task-kwargs "{'goal_heading_change': (0.0, 0.1)}"`, the same with `(0.05, 0.2)`.) At the
straight level the rest rule alone does not make the task earned: one open-loop push of both arms
lands 0.30 of the goals, as issue 24 measured on v1. Its planner does worse than at the default
(0.80): its 4 failures end 4.2-5.9 cm from the goal centre with the heading within 0.006 rad.

`python experiments/bar_push_calibration.py arm` (seeded), with the scripted pushers of
`coopskill_envs.scripted.arm_pushers` (each arm moves to a point behind its end and pushes along
the bar's normal toward its end's goal line, then holds). `tests/test_bar_push.py` checks the same
on 20 seeds, five of the floors on the 20 evaluation seeds and the rest rule.

**What CI checks** (`tests/test_card_figures.py`; `python -m pytest -m benchmark
tests/test_card_figures.py` runs every one of these checks on all 20 evaluation seeds): zero,
random and `random_skills` (the card's: the shipped `arm` skills every 10 steps; the hierarchy
recipe's: `arm_object` every 5 steps; and the best floor found later, the shipped `arm` skills
every 5 steps over skill seeds 0-2, at most its 3 of 60 plus one) on all 20 evaluation seeds;
each of the 54 constant actions and 30 open-loop schedules on the first 5 (1000000-1000004), each
at most 0.05 (none of a subset); both arms' planner on the first 5 (every one a success, both
arms pushing); each lone arm's (`--beam 0`) on the first 3 (no success).

| controller, 100 seeded episodes (seeds 0-99, termination on) | successes | `arm_0`'s impulse share |
|---|---|---|
| both arms push their ends | 100 / 100 | 0.48 |
| `arm_0` pushes, `arm_1` idle | 0 / 100 | 1.00 |
| `arm_1` pushes, `arm_0` idle | 0 / 100 | 0.00 |

(28 s; v1's: 98, 0 and 0 of 100.)

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)` and `raw_env(**kwargs)` take the fields of
`TwoManipulatorBarPushArguments`, which the env keeps as `env.arguments`. A bad value raises a
`ValueError` naming the argument, what was expected and what came; an unknown name, a `TypeError`.

The bar's cross-section is 0.05 m x 0.05 m (`FetchPush`'s block). The table is `FetchPush`'s,
widened along y: 0.6 m deep, 0.4 m high, its near edge 0.358 m ahead of the bases.

## Version history
* v2: success needs the bar at rest on the goal (`rest_speed` 0.01 m/s, `rest_yaw_rate` 0.05
  rad/s; the goal view carries the bar's velocities, 7 entries, v1: 4); goals turn the bar by
  0.1-0.3 rad either way with each end advancing 0.08-0.32 m (`goal_heading_change`,
  `goal_end_advance`; v1: `goal_distance` (0.15, 0.25) m straight ahead, `goal_heading_range`
  0.08 rad); `heading_tolerance` 0.04 rad (v1: 0.08); the bar starts 3 cm nearer the arms
  (`bar_start_x` 0.53 m, v1: 0.56 m) so that an arm reaches an end's largest advance. Reason
  (issue 24): v1 was won by policies that look at nothing: both grippers held at one constant
  forward action succeeded in 0.65 of the evaluation episodes (every goal lay straight ahead,
  within 0.08 rad of the start heading, and success counted the first step at which the moving
  bar passed the goal pose); the hierarchy's 0.75 was 0.1 above it. The observation, actions,
  arena and `state()` layout are unchanged. v1's figures are in docs/history.md, marked v1.
* v1 (retired: `two_manipulator_bar_push_v1`'s entry points raise an error naming v2;
  `TwoManipulatorBarPushV1Env` keeps its dynamics): each arm's workspace is a slab under the
  bar's top (`arm_workspace` z 0.44-0.48 m, v0: 0.44-0.75 m), its home pose in that slab behind
  the bar (`arm_home` (0.45, 0, 0.47), v0: (0.55, 0, 0.6)), and the bar starts further out to make
  room for it (`bar_start_x` 0.56 m, v0: 0.52 m). Reason: in v0 one arm alone solved the task by
  pressing on the bar's top and dragging it (20/20 and 19/20 planned episodes, `flat_her` 6 of its
  12 successes at 450,000 steps). Its planners, as its card reported them (20 evaluation
  episodes, success once): both arms 19/20, each lone arm 0/20.
* v0 (retired: `two_manipulator_bar_push_v0`'s entry points raise an error naming v1;
  `TwoManipulatorBarPushV0Env` keeps its dynamics): first release.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco

from coopskill_envs.arenas import table_arena
from coopskill_envs.core.checks import check_finite
from coopskill_envs.core.task_arguments import RenderArguments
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


@dataclasses.dataclass(frozen=True, kw_only=True)
class _FetchBarPushArguments(RenderArguments):
    """The arguments that every version takes, with v2's defaults. A version's class adds its own
    fields, declares again those whose default it changed, and gives the ``goal_rule`` that
    `_FetchBarPush` passes on to `BarPushEnv`."""

    max_cycles: int = 100
    """steps per episode before truncation (4 s)"""
    bar_length: float = 0.8
    """bar length, m"""
    bar_mass: float = 1.0
    """bar mass, kg"""
    bar_friction: float = 0.5
    """bar's sliding friction against the table and the grippers"""
    position_tolerance: float = 0.04
    """success radius of the bar centre, m"""
    heading_tolerance: float = 0.04
    """success bound of the heading error, rad"""
    bar_start_noise: tuple[float, float] = (0.02, 0.05)
    """uniform start noise on the bar's x-y (m) and heading (rad)"""
    arm_spacing: float = 0.8
    """distance between the two arm bases along y, m"""
    arm_workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = ARM_WORKSPACE
    """each arm's gripper-link target box `(low, high)`, base frame, m"""
    arm_home: tuple[float, float, float] = ARM_HOME
    """each arm's gripper-link target at reset, base frame, m"""
    bar_start_x: float = V2_BAR_START_X
    """nominal x of the bar's centre at the start (the bases are at x = 0), m"""
    terminate_on_success: bool = True
    """end the episode at the first success step"""
    frame_skip: int = FETCH_FRAME_SKIP
    """physics steps (0.002 s each) per env step, `FetchPush`'s"""

    def __post_init__(self) -> None:
        # The version's goal rule first (v2's checks its own; v1's is checked by `BarPushEnv`),
        # then the layout; the arms check their own `arm_workspace` and `arm_home`.
        self.goal_rule()
        spacing = self.arm_spacing
        if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing >= 0.7):
            raise ValueError(
                "arm_spacing must be a finite number >= 0.7 m (the Fetch bases are 0.7 m wide), got "
                f"{spacing!r}"
            )
        check_finite("bar_start_x (m)", self.bar_start_x)


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoManipulatorBarPushArguments(_FetchBarPushArguments):
    """The arguments of v2 (`TwoManipulatorBarPushEnv`): the table of its card."""

    goal_heading_change: tuple[float, float] = GOAL_HEADING_CHANGE
    """range of the magnitude of the goal's heading change, either way, rad"""
    goal_end_advance: tuple[float, float] = GOAL_END_ADVANCE
    """range of each bar end's advance along the push direction, m (max - min must be at least
    `bar_length * sin(max heading change)`)"""
    rest_speed: float = REST_SPEED
    """success needs the bar's centre slower than this, m/s"""
    rest_yaw_rate: float = REST_YAW_RATE
    """success needs the bar's yaw rate under this in magnitude, rad/s"""

    def goal_rule(self) -> dict[str, Any]:
        """v2's goals and success rule as `BarPushEnv` takes them: turning goals and the rest rule."""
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


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoManipulatorBarPushV1Arguments(_FetchBarPushArguments):
    """The arguments of the retired v1 (`TwoManipulatorBarPushV1Env`): goals straight ahead, success
    at the first step on the goal pose."""

    heading_tolerance: float = 0.08
    bar_start_x: float = BAR_START_X
    goal_distance: tuple[float, float] = (0.15, 0.25)
    """range of the goal centre's distance straight ahead of the start centre, m"""
    goal_heading_range: float = 0.08
    """largest change of the goal's heading from the start heading, either way, rad"""

    def goal_rule(self) -> dict[str, Any]:
        """v1's goals and success rule as `BarPushEnv` takes them (it checks them): straight ahead,
        no rest rule."""
        return {"goal_distance": self.goal_distance, "goal_heading_range": self.goal_heading_range}


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoManipulatorBarPushV0Arguments(TwoManipulatorBarPushV1Arguments):
    """The arguments of the retired v0 (`TwoManipulatorBarPushV0Env`): v1's, with the defaults that
    v1 changed."""

    arm_workspace: tuple[tuple[float, float, float], tuple[float, float, float]] = FETCH_WORKSPACE
    arm_home: tuple[float, float, float] = FETCH_HOME
    bar_start_x: float = 0.52


class _FetchBarPush(BarPushEnv):
    """The arena, the arms and the bar of every version; the versions differ in their goal and
    success rules (their arguments' ``goal_rule``) and their defaults (their public classes below)."""

    def __init__(self, **kwargs: Any) -> None:
        args = self.arguments = self.Arguments(**kwargs)
        bar = BarConfig(
            length=args.bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=args.bar_mass,
            friction=args.bar_friction,
        )
        self.arm_spacing = float(args.arm_spacing)
        half = self.arm_spacing / 2.0
        try:
            robots = [
                Fetch(f"arm_{i}", index=i, base_pos=(0.0, y), workspace=args.arm_workspace,
                      home=args.arm_home)
                for i, y in enumerate((-half, half))
            ]
        except (TypeError, ValueError) as error:
            raise ValueError(f"arm_workspace / arm_home: {error}") from None
        self._table_center, _ = fetch_table_layout((0.0, 0.0), 0.0, table_depth=TABLE_DEPTH)
        self._table_half_size = (TABLE_DEPTH / 2.0, half + TABLE_MARGIN, FETCH_TABLE_TOP / 2.0)
        super().__init__(
            robots=robots,
            robot_root_bodies=[f"arm_{i}/robot0:base_link" for i in range(2)],
            bar=bar, bar_rest_height=FETCH_TABLE_TOP,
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

    def _build_scene(self) -> mujoco.MjSpec:
        scene = table_arena(
            table_center=self._table_center, table_half_size=self._table_half_size,
            view_distance=2.2,
        )
        self._add_bar(scene)
        return scene


class TwoManipulatorBarPushEnv(
    _FetchBarPush, name="two_manipulator_bar_push_v2", render_fps=25,
    arguments=TwoManipulatorBarPushArguments,
):
    """Two Fetch arms push a long bar on a table to a goal pose and leave it at rest there; see the
    module docstring (v2)."""


class TwoManipulatorBarPushV1Env(
    _FetchBarPush, name="two_manipulator_bar_push_v1", render_fps=25,
    arguments=TwoManipulatorBarPushV1Arguments,
):
    """The retired v1 of the task: goals straight ahead (``goal_distance``, ``goal_heading_range``)
    and success at the first step on the goal pose, moving or not. Its public module raises; this
    class keeps its dynamics reproducible (its pinned rollout digest, its measurements in
    docs/history.md)."""


class TwoManipulatorBarPushV0Env(
    TwoManipulatorBarPushV1Env, name="two_manipulator_bar_push_v0",
    arguments=TwoManipulatorBarPushV0Arguments,
):
    """The retired v0 of the task (`TwoManipulatorBarPushV0Arguments`: v1's with v0's defaults): its
    public module raises, this class keeps its dynamics reproducible (its pinned rollout digest, its
    measurements in docs/history.md)."""
