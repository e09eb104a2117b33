"""Two Kinova Jaco arms lift a long, heavy bar off a table together, carry it to a goal pose, position *and* heading, and put it down there at rest.

![two_jaco_bar_moving_v0](../images/two_jaco_bar_moving_strip.png)

*A random-action rollout (`python -m coopskill_envs.play --task two_jaco_bar_moving_v0 --policy random --seed 1 --max-cycles 30 --width 320 --height 320 --strip docs/images/two_jaco_bar_moving_strip.png --states docs/images/states/two_jaco_bar_moving_strip.npz`, as `scripts/build_docs.py` runs it), seen from across the table: the bar (orange) and its goal pose (green).*

## Description
Two Kinova Jaco arms with their three-finger hands, dm_control's models composed with PyMJCF
(`coopskill_envs.robots.jaco`), stand on a table 0.8 m apart, both facing +x. A bar 0.8 m long
and 5 kg (`bar_mass`) lies across the table in front of them, one end before each arm: its
middle is a plank 0.16 m wide, wider than the open hand (11 cm between its fingertips), and each
end is a handle 0.12 m long and 4 cm square that the hand closes on. Each episode draws a goal
pose further across the table that **turns** the bar: its heading changes by 0.1 to 0.3 rad, either way
(`goal_heading_change`), each end advancing away from the arms by 0.05 to 0.3 m
(`goal_end_advance`; the two advances differ by `bar_length * sin(turn)`,
`coopskill_envs.tasks.bar.TurnGoals`, as the Fetch bar push's goals). The team succeeds when the
bar **has been lifted** on the way (both ends at least `lift_height` above the table at some
step), and then **lies** on the table (both ends within `lie_tolerance` of where they rest) with
its centre within `position_tolerance` of the goal centre, its heading within `heading_tolerance`
(modulo pi), **and at rest** (centre slower than `rest_speed` in the table plane, yaw rate under
`rest_yaw_rate`: the rest rule of the v2 bar tasks, `coopskill_envs.tasks.bar.RestRule`). The
reward is sparse and shared. This is the bar moving of Modular-SBD (`two_jaco_pmp` in
clvrai/coordination, as issue 42 describes it: two Jacos pick up a bar, move it 0.15 m one way and
put it down; a dense reward, one fixed goal, 100 steps), with a goal drawn per episode, a turn,
the rest rule and the sparse reward.

**Why one arm is not enough, built into the physics and measured** (tables below): the hand holds
the bar only by its handles, by friction (about 25 N of grip, dm_control's finger servos), and a
three-finger pinch on one handle is a hinge about the closing direction (the bar's contacts have
no torsional friction), so a lone arm that lifts its end tips the bar about its far end, which
stays on the table: each lone arm, with 4 times the pair's episode length and retrying its whole
plan, never lifted the bar (0.00 of 20, at its own handle and trying the middle). The middle is
too wide to hold (attempt A below: on a plain 4 cm bar, one arm holding the centre lifted it in
20 of 20 episodes). The torque limits alone would not make it need two: one arm holds up 60 N at
its handle's start and 85 N nearer its base, more than the bar's 49 N, though only 35 N over the
bar's centre or out at the goals' far end (`--run strength` below); the pair carries half each.

**Why a policy that looks at nothing does not win it**: success needs the bar lifted, which
needs both hands closed on the handles at once, and then put down within 3 cm and 0.04 rad of a
goal drawn per episode; zero, random and constant actions never lift it, and the pair's own
action sequences replayed open loop on other seeds grasp and lift it in most episodes but put it
down where their own seed's goal was: at most 1 episode in 20 lands (0.05, the issue's bound).

## Agents
`jaco_0` (base at y = -0.4 m, before the bar's local -x end) and `jaco_1` (y = +0.4 m).

## Action space
`Box(-1, 1, (5,), float32)` per agent, through the arm's own actuators
(`coopskill_envs.robots.jaco`): the grip site's position change over one step in the arm's base
frame (x forward, y left, z up) times 0.015 m, clipped to `arm_workspace`; the hand's yaw change
times 0.1 rad; and the fingers (-1 open, +1 close, times 5 rad/s). The hand points down. A
resolved-rate controller (damped least squares on the grip site's Jacobian, joint speeds within
their servos' limits, a gravity feed-forward) turns each step's target into velocity commands of
the arm's six joint servos, whose torque limits (30.5 N m, 6.8 N m) are the real arm's. Why the
arms' own actuators and not a mocap weld (the Fetch arms'): a weld lifts any load, so need-two
could not be physics. Why Cartesian actions rather than joint-space ones: the Fetch tasks' learners
and primitives act in the same end-effector frame; no joint-space version was measured.

## Observation space
`Box(-inf, inf, (30,), float64)` per agent; "own" is the observing arm's grip site, world frame.

| index | quantity | unit |
|---|---|---|
| 0-10 | own proprioception, the layout of `coopskill_envs.robots.jaco` (grip position from the base and velocity, base frame; the fingers' closing direction; the three finger angles) | m, m/s, rad |
| 11-12 | bar centre minus own x-y | m |
| 13-14 | bar heading as (cos 2h, sin 2h) | |
| 15-16 | bar's local -x end minus own x-y | m |
| 17-18 | bar's local +x end minus own x-y | m |
| 19-20 | goal centre minus own x-y | m |
| 21-22 | goal heading as (cos 2h, sin 2h) | |
| 23-24 | bar centre x-y velocity | m/s |
| 25 | bar yaw rate | rad/s |
| 26-27 | teammate grip x-y minus own x-y | m |
| 28 | bar centre height minus own grip height | m |
| 29 | lifted: 1 once both ends have been `lift_height` above the table this episode | |

`state()`: `Box(-inf, inf, (54,), float64)`: `qpos` (25: `jaco_0`'s 6 arm joints and 3 fingers,
`jaco_1`'s, the bar's free joint), `qvel` (24), the goal pose view (4: `(x, y, cos 2h, sin 2h)`),
then the lifted flag (the episode's history, which `qpos` and `qvel` lack).

## Goal view (for HER)
`achieved_goal()`: `(9,)` = the bar's `(x, y, cos 2h, sin 2h)`, its centre's x-y velocity (m/s),
its yaw rate (rad/s), its higher end's height above where it rests (m), and the lifted flag.
`desired_goal()`: `(9,)` = the goal pose's `(x, y, cos 2h, sin 2h)`, zeros, 0, and 1. The
vectorised `compute_reward` is exactly the env's reward: the pose test on the first four entries,
the rest test on the achieved velocities and the lying test on the achieved height (both ignore
the desired view's entries, so a relabelled goal still asks for a bar at rest on the table), and
the lift as the desired view asks for it (achieved flag >= desired flag): the env's own goal always
asks for the lift; a goal relabelled from a state whose bar was never lifted does not.

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
Both arms at their home pose (`arm_home`: grip site 0.4 m ahead of the base and 0.15 m above
the table, hand down, fingers open), without noise. The bar lies on the table at
`(bar_start_x, 0) = (0.4, 0)` with heading pi/2 (along y), plus uniform noise `bar_start_noise`
(m, rad). The goal lies ahead of the bar (+x, away from the arms).
`reset(options={"goal": (x, y, heading)})` and `reset(options={"bar": (x, y, heading)})` fix the
poses.

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping whose keys are among the ones below. An unknown key (a typo such as `goals` for
`goal`) raises `coopskill_envs.core.ResetOptionError` listing the known keys; PettingZoo's API
tests' probe, `options={"options": 1}`, is accepted and ignored.

| key | value |
|---|---|
| `bar` | the bar's start pose `(x, y, heading)`, real numbers (a list, tuple or array; torch tensors too), metres and radians, with `abs(heading) <= 2 pi`, the whole bar (all four corners of its 0.16 m wide footprint) on the table top (x in [-0.12, 0.88] m, y within `arm_spacing / 2` + 0.5 m of 0 at the defaults) and at least 0.15 m from each arm's base. The start noise is then not applied. |
| `goal` | the goal pose `(x, y, heading)`, the same rules but the bases'. A goal that the start already reaches is refused (as in the bar pushes). |

Everything is checked before anything changes; a refused reset raises
`coopskill_envs.core.ResetError` naming the key, what was expected and what came, and the env,
its random generator and the running episode are exactly as before.

## Episode end
* Terminated when the success condition holds and `terminate_on_success` is true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable.

## Info
Every `info[agent]` holds `is_success`, `bar_distance` (m), `heading_error` (rad, modulo pi),
`bar_raise` (the bar's higher end above where it rests, m), `lifted`, `contact_impulse` (this
arm's contact impulse on the bar since reset, N s), `contact_impulse_share`,
`contact_impulse_shares`, `grip_pos` (this arm's grip site, world, m), `finger_closure` (0-1),
`physics_unstable` and `cycle`.

## Measurements behind the defaults
Every figure on the 20 evaluation seeds (`baselines.run.evaluation.eval_seeds(20)`), the task run
with termination off so that one episode gives "once" (success at some step, where the episode ends
by default) and "at the end" (at its last step); "lifted": the fraction of episodes whose bar was
lifted. Machine: AMD EPYC, 2 cores usable (shared with two other jobs), MuJoCo 4.2.0, measured on
issue 42's branch (`jaco`) with `experiments/jaco_bar_planner.py`.

**The scripted carrier** (`coopskill_envs.scripted.BarCarrier`: each hand over its handle, down,
fingers closed, both lift 8 cm, carry each handle's point of the bar to where it lies on the goal
pose, put it down, open, and again from the start if the bar is not on its goal at rest; closed
loop on the bar's pose, the arms acting only through their actions). A lone arm's partner is
inert (zero actions); a lone arm has 4 times the pair's episode length (800 steps) and retries.

| policy, 20 episodes | command | once | at the end | lifted | final distance / heading error (median) | contact shares |
|---|---|---:|---:|---:|---:|---:|
| both arms, each at its handle | `python experiments/jaco_bar_planner.py --run pair` | **0.95** | **0.95** | 1.00 | 0.006 m / 0.007 rad | 0.54 / 0.46 |
| both arms, every action scaled by 0.6 (the hierarchy's scale) | `python experiments/jaco_bar_planner.py --run pair --action-scale 0.6` | **0.95** | **0.95** | 1.00 | 0.004 m / 0.005 rad | 0.51 / 0.49 |
| `jaco_0` alone, at its handle (800 steps) | `python experiments/jaco_bar_planner.py --run lone` | **0.00** | 0.00 | 0.00 | 0.077 m / 0.232 rad | 1.00 / 0.00 |
| `jaco_0` alone, at the bar's middle (800 steps) | the same | **0.00** | 0.00 | 0.00 | 0.113 m / 0.254 rad | 1.00 / 0.00 |
| `jaco_1` alone, at its handle (800 steps) | the same | **0.00** | 0.00 | 0.00 | 0.072 m / 0.193 rad | 0.00 / 1.00 |
| `jaco_1` alone, at the bar's middle (800 steps) | the same | **0.00** | 0.00 | 0.00 | 0.122 m / 0.215 rad | 0.00 / 1.00 |

**Floors** (`python experiments/jaco_bar_planner.py --run floors`, 190 s): policies that look at
nothing. Constant actions: each of x and z in {-1, 0, 1} (y and yaw 0) with the fingers closing or
opening, both arms (18 policies); open-loop schedules: the pair carrier's whole action sequence on
a seed outside the evaluation ones (0-4), replayed step for step.

| floor (20 episodes) | once | at the end | lifted |
|---|---:|---:|---:|
| zero actions | 0.00 | 0.00 | 0.00 |
| random actions (uniform, seeded by the episode) | 0.00 | 0.00 | 0.00 |
| constant actions (18 policies), best | 0.00 | 0.00 | 0.00 (every one) |
| open-loop: the carrier's actions of seed 0 / 1 / 2 / 3 / 4 replayed | 0.00 / 0.05 / 0.05 / 0.05 / 0.00 | 0.00 / 0.05 / 0.05 / 0.00 / 0.00 | 0.80 / 0.75 / 0.80 / 0.60 / 1.00 |

The replayed schedules grasp and lift the bar in most episodes (the open hand tolerates the start
noise) and put it down where their own seed's goal was: one episode in 20 lands within the
tolerances, which is the bound (0.05) of issue 42, not below it.

**One arm's strength** (`python experiments/jaco_bar_planner.py --run strength`): the largest
downward force on the hand under which one arm keeps its grip site within 1 cm of a point at the
grasp height (base frame) for 2 s, through its torque limits; the bar weighs 49 N.

| hand at (base frame) | (0.3, 0, 0.05) m | (0.4, 0, 0.05) m, its handle at the start | (0.55, 0, 0.05) m, the goals' far end | (0.4, 0.4, 0.05) m, over the bar's centre |
|---|---:|---:|---:|---:|
| force held | 85 N | 60 N | 35 N | 35 N |

So the torque limits alone do not make the task need two: an arm holds the bar's weight near its
base, though not over the bar's centre or out at the goals' far end. What makes it need two is
the shape: only the handles can be held, and a bar held by one handle tips about the other end.

**Attempts** (issue 42: v0 is unreleased; every attempt's figures on the 20 evaluation seeds):

* A, a plain bar 0.8 m x 4 cm x 4 cm of 5 kg, friction 3, `position_tolerance` 0.04 m,
  `heading_tolerance` 0.08 rad (commit 7804fb3): the pair 1.00 once / 0.90 at the end, at scale
  0.6 0.95 / 0.95; `jaco_0` and `jaco_1` alone at their ends 0.00 (never lifted), but `jaco_0`
  alone at the bar's centre **lifted it in 20 of 20 episodes** (success 0.00, its bar ending a
  median 0.32 m from the goal): one arm could hold a plain bar in the middle. (Before A, while
  the grasp was tuned with a script outside the repository on seeds 0-11, not the evaluation
  seeds: at friction 1.0 the pair lifted a 4 kg bar and it slipped out while carried, and did not
  lift 7 kg; at friction 3, 5 kg: 12 of 12.)
* B, the bar with handles (a middle 0.16 m wide, wider than the open hand): the lone arms never
  lift it (0.00 each, at its handle and at the middle, 800 steps); the pair 1.00 / 1.00, at 0.6
  1.00 / 0.95; but an open-loop replay of the pair's actions succeeded in 0.10 of the episodes
  (seeds 0, 1 and 3's schedules), above the 0.05 bound (the carrier's schedules of that version).
* C, the default: B with `position_tolerance` 0.03 m and `heading_tolerance` 0.04 rad, and the
  carrier steering the bar's own grasp points (not the hands') onto the goal: the tables above.

The friction and the mass, on C (`python experiments/jaco_bar_planner.py --run pair --task-kwargs
"{'bar_friction': 1.0}"`, and the same with 2.0 and with `{'bar_mass': 7.0}`): at friction 1.0 the
pair never lifts the bar (0.00, lifted 0.00: the grip slips), at 2.0 it succeeds in 0.35 (lifted
1.00; the bar slips in the fingers as it is carried), at 3.0 (the default) 0.95; a 7 kg bar at
friction 3, 0.60 once and 0.55 at the end.

**What CI checks** (`tests/test_jaco_bar.py`, a stated subset of the evaluation seeds; the figures
above are on all 20, by their commands): the pair's carrier on the first 3 (1000000-1000002), and
at action scale 0.6 on the first; `jaco_0` alone at its handle and at the middle and `jaco_1` alone
at its handle on the first (twice the pair's episode length, retrying; never lifted); two floors,
zero actions and both hands down and closing, on the first 2. The random, the other constant and
the replayed floors run only by the card's command (not yet in `tests/test_card_figures.py`). The
bar's own physics (its mass
and friction) and each arm's gear are pinned by the carrier's push rollout (`"two_jaco_bar_moving_v0
push"`, `tests/test_rollout_digests.py`, `tests/test_cross_cpu.py` over its first 100 steps).

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)` and `raw_env(**kwargs)` take the fields of
`TwoJacoBarMovingArguments`, which the env keeps as `env.arguments`. A bad value raises a
`ValueError` naming the argument, what was expected and what came; an unknown name, a `TypeError`.

The bar's friction coefficient (3.0, against the table and the fingers) stands in for the hand's
rubber pads: dm_control's finger servos grip with about 25 N, and at 1.0 the pair's grip slips and
never lifts the 5 kg bar (Measurements, above).

## Version history
* v0: first release (issue 42).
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

#: The bar's height, metres, and the width of its two handles (its last `HANDLE_LENGTH` at each
#: end), narrow enough for the three-finger hand to close on.
BAR_HEIGHT = 0.04
HANDLE_WIDTH = 0.04
#: Width of the bar between its handles, metres: wider than the open hand (11 cm between its
#: fingertips), so that no arm can hold the bar at its middle (attempt A, the card: one arm held a
#: plain bar at its centre and lifted it).
MIDDLE_WIDTH = 0.16
#: Length of each handle along the bar, metres.
HANDLE_LENGTH = 0.12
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
    position_tolerance: float = 0.03
    """success radius of the bar centre, m"""
    heading_tolerance: float = 0.04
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
        bar = BarConfig(length=args.bar_length, width=MIDDLE_WIDTH, height=BAR_HEIGHT, mass=args.bar_mass,
                        friction=args.bar_friction)
        if args.bar_length < 2.0 * HANDLE_LENGTH + MIDDLE_WIDTH:
            raise ValueError(f"bar_length must be at least {2.0 * HANDLE_LENGTH + MIDDLE_WIDTH} m (two "
                             f"{HANDLE_LENGTH} m handles and a middle longer than it is wide), got "
                             f"{args.bar_length!r}")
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
        self._shape_bar(scene)
        return scene

    def _shape_bar(self, scene: mujoco.MjSpec) -> None:
        """The bar tasks' one box becomes the bar's wide middle, and a narrow handle is added at
        each end; the mass is shared by volume, the friction and collision bits are the box's."""
        body, middle = scene.body("bar"), scene.geom("bar")
        length, height = self.bar.length, self.bar.height
        middle_length = length - 2.0 * HANDLE_LENGTH
        volumes = [middle_length * MIDDLE_WIDTH * height, HANDLE_LENGTH * HANDLE_WIDTH * height]
        total = volumes[0] + 2.0 * volumes[1]
        middle.size = [middle_length / 2.0, MIDDLE_WIDTH / 2.0, height / 2.0]
        middle.mass = self.bar.mass * volumes[0] / total
        for k, sign in enumerate((-1.0, 1.0)):
            body.add_geom(
                name=f"bar_handle_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[sign * (length - HANDLE_LENGTH) / 2.0, 0.0, 0.0],
                size=[HANDLE_LENGTH / 2.0, HANDLE_WIDTH / 2.0, height / 2.0],
                mass=self.bar.mass * volumes[1] / total, friction=middle.friction, priority=middle.priority,
                condim=middle.condim, rgba=middle.rgba, contype=middle.contype,
                conaffinity=middle.conaffinity,
            )

    def _bind_task(self) -> None:
        super()._bind_task()
        self._rest_z = self.bar_rest_height + self.bar.height / 2.0

    @property
    def task_observation_size(self) -> int:
        return JACO_BAR_OBSERVATION_SIZE

    @property
    def task_state_size(self) -> int:
        return super().task_state_size + 1

    def _task_state(self) -> np.ndarray:
        # The goal pose view, then the lifted flag: the episode's history that qpos and qvel lack,
        # so that a centralised critic sees what success depends on.
        return np.concatenate((super()._task_state(), (1.0 if self._lifted else 0.0,)))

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
        # The bar task's test on the features measured for this step, then the lift part.
        f = self._features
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
    def _task_info(self) -> dict[str, Any]:
        """The bar tasks' shared info, then the bar's higher end above the table (m) and the lifted flag."""
        info = super()._task_info()
        info["bar_raise"] = float(self.bar_end_heights().max())
        info["lifted"] = self._lifted
        return info
