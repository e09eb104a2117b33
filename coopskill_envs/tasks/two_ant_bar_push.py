"""Two ants, one long heavy sled: push it to a goal position.

![two_ant_bar_push_v1](../images/two_ant_bar_push.png)

A random-action rollout (`python -m coopskill_envs.play --task two_ant_bar_push_v1 --policy random --strip docs/images/two_ant_bar_push_strip.png`):

![two_ant_bar_push_v1 rollout](../images/two_ant_bar_push_strip.png)

*Left: the start, the bar (orange) and its goal (green). Right: the goal reached by the two ants'
planner, each ant through its own actuators (`experiments/bar_push_calibration.py images`).*

## Description
Two Gymnasium ants stand behind a long, heavy bar lying on an open floor. The bar is a **sled**: it
slides along the floor's x and y (two slide joints) but can neither turn nor tip, and the floor's
friction is the dry friction of those joints, `bar_friction * bar_mass * g` on each axis. Each
episode samples a goal straight ahead of the bar, its centre `goal_distance` away. The team
succeeds when the bar's centre is within `position_tolerance` of the goal centre (and its heading
within `heading_tolerance` of the goal's, which holds from the start: the goal heading is the start
heading and the sled keeps it). The reward is sparse and shared.

Why one ant is not enough, measured (tables below):

* **Too heavy to slide alone.** The sled's friction, 0.0255 x 30 kg x g = 7.5 N, is above the
  strongest sustained push found for one ant (6.9 N on a fixed wall, `ANT_MAX_PUSH`). One such push,
  applied at either end as an external force, does not move it; two do.
* **It cannot be walked.** v0's free bar could be turned by pushing one end (a pivot needs only
  about half the friction), so one ant could walk it to a goal by pivots at each end; the sled
  cannot turn, so a push anywhere needs the full friction.
* **Ramming and kicks do not move it far.** An ant's push is peaky (leg strokes of up to 255 N), and
  peaks above the friction slide a light bar however weak the mean push is; at 30 kg they move the
  sled little (an ant running into it at up to 3 m/s, below).

Measured with ants acting only through their own actuators (`experiments/bar_planner.py`): two ants
push it to the goal; one ant, with the other inert, does not, with either searched gait, steered,
and a longer search (its walk between the ends fails too, on the test seeds). The contact shares
(`contact_impulse_share`) near 0.5 show both pushing.

## Agents
`ant_0` (behind the bar's local -x end) and `ant_1` (behind its +x end), both present until the
episode ends.

## Action space
`Box(-1, 1, (8,), float32)` per agent: the torques of `Ant-v5`, as in `two_ant_reach_v0`. Finite
values outside `[-1, 1]` are clipped. An action may be a numpy array, a list or a torch tensor
(taken as its values: detached, on the CPU, bfloat16 as float32). A missing or unknown agent key,
a string, `None`, a mapping, a ragged nesting of lists, a wrong shape, a dtype that is not a real
number type, or a NaN/inf raises `coopskill_envs.core.ActionError` (a `ValueError`) naming the
agent, and the simulation is left as it was.

## Observation space
`Box(-inf, inf, (44,), float64)` per agent, world frame; "own" is the observing ant's torso x-y.

| index | quantity | unit |
|---|---|---|
| 0-26 | own proprioception, the layout of `coopskill_envs.robots.ant` | m, rad, m/s, rad/s |
| 27-28 | bar centre minus own x-y | m |
| 29-30 | bar heading as (cos 2h, sin 2h) | |
| 31-32 | bar's local -x end minus own x-y | m |
| 33-34 | bar's local +x end minus own x-y | m |
| 35-36 | goal centre minus own x-y | m |
| 37-38 | goal heading as (cos 2h, sin 2h) | |
| 39-40 | bar centre x-y velocity | m/s |
| 41 | bar yaw rate (0: the sled does not turn; kept for v0's layout) | rad/s |
| 42-43 | teammate torso x-y minus own x-y | m |

`state()`: `Box(-inf, inf, (66,), float64)`: `qpos` (32: `ant_0`'s free joint and 8 hinges,
`ant_1`'s, then the sled's x and y slides, its displacement from the origin), `qvel` (30, same
order), then the goal view (4). The sled's heading is not in `qpos` (it has no rotation joint):
it is the goal view's, which is the start heading.

## Goal view (for HER)
* `achieved_goal()`: `(4,)` = the bar's centre x-y and `(cos 2h, sin 2h)` of its heading h.
* `desired_goal()`: `(4,)` = the same for the goal pose. The view keeps v0's shape: the heading part
  of both is the start heading, so that only the centre decides success when the task draws the
  goal.
* The doubled angle is the same for h and h + pi and continuous in h, so relabelled goals have no
  seam at +-pi/2 (`coopskill_envs.tasks.bar`).
* `compute_reward(achieved, desired, info)` takes any leading batch shape and returns 1.0 where
  the centres are within `position_tolerance` and the heading error (half the angle between the
  doubled-angle vectors, in [0, pi/2]) is within `heading_tolerance`, else 0.0; it is exactly the
  reward the env returns.

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
The bar lies at `(0, 0)` with heading 0 (long axis along world x), plus uniform noise of
`bar_start_noise` (m, rad); the heading it starts with is the one it keeps. `ant_i` stands at
`ant_start_offsets[i]` (along the bar, behind it) facing the bar, with `Ant-v5`'s reset noise; by default each ant is 0.3 m in from its end and
1.35 m behind the bar's centre line. The goal centre lies straight ahead of the bar (its +y side,
away from the ants), along the normal of the bar's heading, with the same heading
(`goal_heading_range` 0). `reset(options={"goal": (x, y, heading)})` fixes the goal pose and
`reset(options={"bar": (x, y, heading)})` the start pose; a given goal whose heading differs from
the start's by more than `heading_tolerance` (modulo pi) cannot be reached by the sled.

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping. Keys other than the ones below are ignored (Gymnasium's convention).

| key | value |
|---|---|
| `bar` | the bar's start pose `(x, y, heading)`, real numbers (a list, tuple or array; torch tensors too), metres and radians, with `abs(heading) <= 2 pi` and the whole bar (all four corners of its footprint) within `goal_distance[1]` + sqrt 2 `bar_start_noise[0]` + the bar's half diagonal of the origin (3.65 m at the defaults: every pose the task draws lies there), and at least 0.8 m (a leg's reach along x or y) from each ant's start x-y. The start noise is then not applied. |
| `goal` | the goal pose `(x, y, heading)`, the same rules. A goal that the start already reaches is refused: its centre within `position_tolerance` and its heading within `heading_tolerance` (modulo pi) of the start pose, each widened by the start noise when `bar` is not given (`bar_start_noise`, sqrt 2 times its x-y part). |

Everything is checked before anything changes. A refused reset raises
`coopskill_envs.core.ResetError` (a `ValueError`; `ResetTypeError`, also a `TypeError`, for a
value of the wrong type, e.g. a string pose or an `options` that is not a mapping) naming the
argument or key, what was expected and what came; the env, its random generator (a refused
reset with a seed does not reseed) and the running episode are then exactly as before, and
`step` carries on with that episode.

## Episode end
* Terminated when the success condition holds and `terminate_on_success` is true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable; then
  `info[agent]["physics_unstable"]` is true.
* A flipped ant does not end the episode (`info[agent]["flipped"]` shows it).

## Info
Every `info[agent]` holds `is_success`, `bar_distance` (m), `heading_error` (rad, modulo pi, in
[0, pi/2]), `contact_impulse` (this ant's contact impulse on the bar since reset, N s, summed over
every physics step), `contact_impulse_share` (its fraction of the team's; 0 before any contact),
`contact_impulse_shares` (every ant's share, in agent order), `flipped`, `torso_xy`, `physics_unstable` and `cycle`.

## Measurements behind the defaults
Planners with simulator access, `experiments/bar_planner.py` on the evaluation seeds
(`baselines.run.evaluation.eval_seeds(20)`), the ants acting only through their own actuators: nothing
writes forces or the sled's state. The low-level planner (`coopskill_envs.scripted.ant_push_planner`)
is `PushPlanner` over *gait macros*: every ant plays a searched open-loop push gait for 40 steps,
one of 8 ways (the gait as it is or mirrored, in each of the ant's 4 quarter turns: 8 walking
directions about 45 deg apart), every combination simulated on a scratch copy of `MjData`, scored
by the bar's distance to the goal plus each ant's distance to its pushing spot behind the bar; the
best runs on the real env, then it plans again. Two ants: `ANT_SLED_GAIT`, spots 0.4 of the
half-length out from the centre on each half, 64 macros per choice. A lone ant (the other inert):
both searched gaits (its own `ANT_LONE_SLED_GAIT` and the pair's), each also steered by a hip
offset, 32 macros and the best one's 32 continuations per choice (`--beam 1`), pushing at the
centre, near either end, or walking between the ends (`--spot`). "Budget": env steps simulated per
episode. Machine: 2-core x86_64 VM (amx_tile), MuJoCo 4.0.1, shared with other jobs.

| planner, 20 episodes | command | successes | contact shares | final bar distance, median | budget per episode | wall |
|---|---|---|---|---|---|---|
| both ants, `ANT_SLED_GAIT` in 8 ways each (64 pairs per choice) | `python experiments/bar_planner.py --task two_ant_bar_push_v1 --robots both` | **19 / 20** | 0.49 / 0.51 | 0.298 m | 29,093 | 357 s |
| `ant_0` alone, both gaits, steered, `--beam 1` (64 per choice), at the centre | `python experiments/bar_planner.py --task two_ant_bar_push_v1 --robots 0` | **0 / 20** | 0.98 / 0.02 | 1.111 m (closest 0.799 m) | 62,720 | 1,299 s |
| `ant_1` alone, the same | `python experiments/bar_planner.py --task two_ant_bar_push_v1 --robots 1` | **0 / 20** | 0.03 / 0.97 | 1.085 m (closest 0.742 m) | 62,720 | 1,341 s |

Over the shipped ant primitive's skills (`--over skills`, held 10 steps at the hierarchy's action
scale 0.6, 5 episodes): both ants (8 directions each, 64 pairs per choice) 0 / 5, final distance
median 1.146 m, shares 0.76 / 0.24, 64,000 steps per episode; `ant_0` alone (16 directions and the
best 3's continuations) 0 / 5, 1.037 m (on v0: 1 / 5 each). The skills walk; they were not learnt
to push, and do not move the sled far. Not run on v1 yet: the lone ant's other spots over 20
episodes (`--spot end0|end1|walk`; the walking script fails on its test seed,
`tests/test_bar_planner.py`). The two ants' one failure (seed 1000007) ended 0.57 m short.

`python experiments/bar_push_calibration.py ant [--search]` (seeded): the sled itself, and the
gait searches behind the planners (`coopskill_envs.scripted.search_sled_gait`: cross-entropy over
open-loop gaits from `ANT_PUSH_GAIT`, scored by the sled's travel in 8 s over 2 seeded episodes;
the lone ant's search had twice the iterations). `tests/test_bar_push.py` and
`tests/test_bar_planner.py` check these claims on a few seeds.

| quantity | value |
|---|---|
| sled friction at the defaults (0.0255 x 30 kg x g, each slide joint's dry friction) | 7.50 N = 1.09 x one ant's best wall push (`ANT_MAX_PUSH`, 6.9 N, v0's measurement below) |
| friction bound of a horizontal push (ant weight x floor friction 1) | 8.9 N |
| two ants' gait search (both play one gait), seed 0, 15 iterations of 16: sled travel in 8 s | 0.326 m (`ANT_SLED_GAIT`) |
| a lone ant's gait search, seed 0, 30 iterations of 16: sled travel in 8 s | 0.088 m (`ANT_LONE_SLED_GAIT`); the pair's gait played alone: 0.064 m |
| one end pushed with 6.9 N (xfrc toward the goal) for 5 s, 10 seeded episodes, either end: sled travel, mean / largest | 0.001 / 0.001 m |
| both ends pushed with 6.9 N each, the same: mean / largest | 1.59 / 2.18 m |
| ant running into the middle of the sled at 1-3 m/s with `ANT_PUSH_GAIT`, 24 runs of 3 s: largest shift / speed / ants flipped | 0.07 m / 0.16 m/s / 0 |

The retired v0's measurements (`python experiments/bar_push_calibration.py ant-v0 [--search]`):
one ant's strongest sustained push on a fixed 0.4 m wall, the best of three seeded gait searches
(6.6, 6.9, 5.9 N), is `ANT_MAX_PUSH` = 6.9 N (peaks of 255 N in leg strokes); v0's bar friction
was 9.8 N; an ant running into v0's 4 kg bar moved it at most 0.26 m (a 0.1 kg bar 6.3 m);
external pushes of 6.9 N at both ends reached the goal in 50 of 50 episodes, at one end in 0 of 50
(the bar turned, heading error 0.45 rad). Over the shipped ant skills (5 episodes) both ants
succeeded in 1 and `ant_0` alone in 1 (docs/results.md).

Design notes, measured on the way (`/tmp` scripts, not kept): a sled on x, y and z slides resting
on the floor with contact friction let an ant that grips its face lift it and slide it alone
(1.1 m in 8 s at 7.5 N), hence the joints' dry friction; a 4 kg and a 12 kg sled of 8-10 N were
slid by one ant's leg strokes at 0.02-0.03 m/s, as fast as the friction barely mattered; at
8.8 N of friction (30 kg) the two ants' planner succeeded in 1 of 6 episodes, at 8.3 N in 6 of 6,
at 7.5 N in 6 of 6, so the two ants' combined sustained push is about 8.5 N, and the margin over
one ant (below 7.5 N) is small in force but large in what the planners reach.

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)`, `raw_env(**kwargs)` take:

| argument | default | meaning |
|---|---|---|
| `max_cycles` | 1000 | steps per episode before truncation (50 s) |
| `bar_length` | 3.0 | bar length, m |
| `bar_mass` | 30.0 | bar mass, kg |
| `bar_friction` | 0.0255 | floor friction coefficient of the bar: the sled's joints resist sliding with `bar_friction * bar_mass * g` (7.5 N); also its contact friction with the ants |
| `sled` | True | the bar slides on x and y joints and cannot turn or tip (False: v0's free bar, whose floor friction is a contact's) |
| `goal_distance` | (1.0, 2.0) | range of the goal centre's distance from the start centre, m |
| `goal_heading_range` | 0.0 | largest goal heading change, rad (a sled keeps its heading) |
| `position_tolerance` | 0.3 | success radius of the bar centre, m |
| `heading_tolerance` | 0.15 | success bound of the heading error, rad |
| `bar_start_noise` | (0.1, 0.1) | uniform start noise on the bar's x-y (m) and heading (rad) |
| `ant_start_offsets` | None | each ant's (along, behind) offset from the bar's start centre, m; None: 0.3 m in from each end, 1.35 m behind |
| `reset_noise_scale` | 0.1 | `Ant-v5`'s reset noise |
| `terminate_on_success` | True | end the episode at the first success step |
| `frame_skip` | 5 | physics steps (0.01 s each) per env step |
| `render_mode` | None | `"rgb_array"` or `"human"` |
| `render_preset` | `"default"` | `"default"` (MuJoCo's look) or `"fast"` (no shadows, reflections or multisampling: about 10x the frame rate of software rendering) |
| `width`, `height` | 480 | rendered image size, pixels |

The bar's cross-section is fixed (`BAR_WIDTH` 0.3 m, `BAR_HEIGHT` 0.4 m).

## Version history
* v1: the bar is a sled (`sled` True) of 30 kg (v0: 4 kg) with a floor friction of 0.0255 (v0: 0.25),
  7.5 N; it slides on two joints and cannot turn, and the goal heading is the start heading
  (`goal_heading_range` 0, v0: 0.3). Reason: in v0 no two ants were ever shown to move the bar to
  a goal through their own actuators, and one ant could turn it by one end (a pivot needs about
  half the friction), so walking it by pivots was a lone-ant strategy: over the shipped skills
  one ant succeeded as often as two (1 of 5 episodes each). Rules, rewards, the observation layout
  and the other defaults are unchanged; `state()` is shorter (the sled's two slides in place of
  a free joint).
* v0 (retired: `two_ant_bar_push_v0`'s entry points raise an error naming v1;
  `TwoAntBarPushV0Env` keeps its dynamics): first release, a free 4 kg bar of friction 0.25.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from coopskill_envs.arenas import floor_arena
from coopskill_envs.core.checks import check_range
from coopskill_envs.robots.ant import ANT_LEG_REACH, Ant
from coopskill_envs.tasks.bar import BarConfig, BarPushEnv, DiscRegion, RestRule, TurnGoals

#: Depth of the bar across its long axis, metres (a 0.2 m deep bar tipped over under random kicks).
BAR_WIDTH = 0.3
#: Height of the bar, metres: below the standing torso's centre (about 0.55 m).
BAR_HEIGHT = 0.4
#: The gate candidate (`TwoAntGatePushEnv`): the beam's underside above the floor (over a walking
#: ant's torso, whose top stays below 0.9 m), the gate's height and each post's length, metres.
GATE_CLEARANCE = 1.1
GATE_HEIGHT = 1.3
GATE_POST_LENGTH = 0.5
#: The gate candidate's moment of inertia about the vertical, kg m^2 (a uniform 3 kg gate's: 3.9).
YAW_INERTIA = 0.3
#: The gate candidate's ant starts, (along, behind) the bar's start centre, metres: behind the
#: posts and far enough back that a post the other ant turns back does not reach an ant standing
#: still (at 1.35 m it did, and a lone ant then walked the gate about the idle ant as a pivot).
GATE_ANT_OFFSETS = ((-1.25, 2.4), (1.25, 2.4))
#: The gate candidate's goals: heading changes of 0.15-0.35 rad either way, each end advancing
#: 0.8-2.2 m.
GOAL_HEADING_CHANGE = (0.15, 0.35)
GOAL_END_ADVANCE = (0.8, 2.2)
#: The gate candidate's rest rule: the centre under 5 cm/s and the yaw rate under 0.05 rad/s.
REST_SPEED = 0.05
REST_YAW_RATE = 0.05


def default_ant_offsets(bar_length: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Each ant 0.3 m in from one end of the bar and 1.3 m behind its centre line, metres."""
    along = bar_length / 2.0 - 0.3
    behind = BAR_WIDTH / 2.0 + 1.2
    return ((-along, behind), (along, behind))


#: The v0 defaults that v1 changed (`TwoAntBarPushV0Env` keeps them).
V0_DEFAULTS = {"sled": False, "bar_mass": 4.0, "bar_friction": 0.25, "goal_heading_range": 0.3}


def _arguments(local_variables: dict) -> dict:
    """A public ``__init__``'s arguments, for EzPickle (and the planners' scratch copies)."""
    return {k: v for k, v in local_variables.items() if k not in ("self", "__class__")}


def _check_ant_offsets(ant_start_offsets, bar_length: float) -> np.ndarray:
    offsets = np.asarray(
        default_ant_offsets(bar_length) if ant_start_offsets is None else ant_start_offsets,
        dtype=np.float64,
    )
    if offsets.shape != (2, 2) or not np.isfinite(offsets).all():
        raise ValueError(
            "ant_start_offsets must be two finite (along, behind) pairs, metres, got "
            f"{ant_start_offsets!r}"
        )
    if np.linalg.norm(offsets[0] - offsets[1]) < 2 * ANT_LEG_REACH:
        raise ValueError(
            f"ant_start_offsets must be at least {2 * ANT_LEG_REACH:.2f} m apart so the ants "
            f"start apart, got {offsets.tolist()}"
        )
    if np.any(offsets[:, 1] < BAR_WIDTH / 2.0 + ANT_LEG_REACH):
        raise ValueError(
            f"ant_start_offsets 'behind' values must be >= {BAR_WIDTH / 2 + ANT_LEG_REACH:.2f} m "
            f"so the ants start clear of the bar, got {offsets[:, 1].tolist()}"
        )
    return offsets


class _AntBarPush(BarPushEnv):
    """The floor, the ants and the bar of every version; the versions differ in the bar's joints
    and in their goal and success rules (their public classes below).

    ``goal_reach``: the farthest goal centre from the start centre that the task draws, metres
    (the camera's view and the region of poses given in ``reset``'s options).
    """

    def __init__(
        self, *, bar: BarConfig, ant_start_offsets, reset_noise_scale: float, goal_reach: float,
        ezpickle_kwargs: dict, **task_kwargs,
    ) -> None:
        offsets = _check_ant_offsets(ant_start_offsets, bar.length)
        self.ant_start_offsets = offsets
        # Start layout in the world: bar at the origin along x, ants on its -y side.
        starts = np.column_stack((offsets[:, 0], -offsets[:, 1]))
        robots = [
            Ant(f"ant_{i}", index=i, base_pos=starts[i], base_yaw=math.pi / 2,
                reset_noise_scale=reset_noise_scale)
            for i in range(2)
        ]
        self._goal_reach = goal_reach
        self._view_radius = bar.length / 2.0 + goal_reach
        super().__init__(
            robots=robots,
            robot_root_bodies=[f"ant_{i}/torso" for i in range(2)],
            bar=bar, bar_rest_height=0.0, bar_start=(0.0, 0.0, 0.0), push_direction=math.pi / 2,
            camera_name="overview", ezpickle_kwargs=ezpickle_kwargs, **task_kwargs,
        )

    @property
    def pose_region(self) -> DiscRegion:
        # Every corner of every pose the task draws: the farthest goal centre, its start noise,
        # then the bar's half diagonal.
        reach = self._goal_reach + math.sqrt(2.0) * self.bar_start_noise[0]
        return DiscRegion(reach + math.hypot(self.bar.length / 2.0, self.bar.width / 2.0))

    def _start_keep_out(self) -> list[tuple[np.ndarray, float]]:
        # A leg's reach along x or y (its tip is 0.8 m out along both): a bar given closer to an
        # ant's start would start inside its legs. Every start the task draws keeps farther away.
        return [(robot.base_pos[:2], ANT_LEG_REACH / math.sqrt(2.0)) for robot in self.robots]

    def _build_scene(self) -> mujoco.MjSpec:
        scene = floor_arena(view_radius=self._view_radius)
        # Look at the middle of the push, not at the origin.
        camera = scene.camera("overview")
        camera.pos[1] += 0.3 * self._view_radius
        self._add_bar(scene)
        return scene

    def _agent_infos(self) -> list[dict]:
        infos = super()._agent_infos()
        for info, robot in zip(infos, self.robots):
            info["flipped"] = robot.is_flipped(self.data)
            info["torso_xy"] = robot.position(self.data).copy()
        return infos


class TwoAntGatePushEnv(_AntBarPush):
    """A candidate for two_ant_bar_push_v2 (issue 24), not a public task: two ants push a gate on
    a turning sled to a goal pose that turns it and leave it at rest there. Measured in
    docs/results.md ("two_ant_bar_push_v2: the gate candidate"): its planners meet the issue's
    targets at their edges, but one open-loop schedule lands 0.15 of the goals (target 0.05), so
    v1 stays the current version and this class carries no task name (``experiments/bar_planner.py
    --task two_ant_gate_candidate`` runs it).

    The gate (:class:`~coopskill_envs.tasks.bar.BarConfig`'s ``span_clearance``): a post at each end
    and a beam 1.1 m up between them, so that an ant walks under it and the posts are the only
    pushing surfaces; a sled on x and y slides (``bar_friction * bar_mass * g`` each) and a hinge
    about its centre (``turn_friction``, N m) with a small moment of inertia (``yaw_inertia``): a
    push at one post turns it about its centre and moves the centre little, pushes at both posts
    move it. Goals: :class:`~coopskill_envs.tasks.bar.TurnGoals` (each end advances
    ``goal_end_advance``, heading change ``goal_heading_change``); success: the pose within
    ``position_tolerance`` / ``heading_tolerance`` and at rest
    (:class:`~coopskill_envs.tasks.bar.RestRule`, ``rest_speed``, ``rest_yaw_rate``). The ants start
    2.4 m behind the posts (:data:`GATE_ANT_OFFSETS`)."""

    def __init__(
        self,
        *,
        max_cycles: int = 700,
        bar_length: float = 3.0,
        bar_mass: float = 3.0,
        bar_friction: float = 0.2,
        turn_friction: float = 0.1,
        span_clearance: float | None = GATE_CLEARANCE,
        yaw_inertia: float | None = YAW_INERTIA,
        turn_limit: float | None = None,
        goal_heading_change: tuple[float, float] = GOAL_HEADING_CHANGE,
        goal_end_advance: tuple[float, float] = GOAL_END_ADVANCE,
        position_tolerance: float = 0.3,
        heading_tolerance: float = 0.1,
        rest_speed: float = REST_SPEED,
        rest_yaw_rate: float = REST_YAW_RATE,
        bar_start_noise: tuple[float, float] = (0.1, 0.1),
        ant_start_offsets: Sequence[Sequence[float]] | None = None,
        reset_noise_scale: float = 0.1,
        terminate_on_success: bool = True,
        frame_skip: int = 5,
        render_mode: str | None = None,
        render_preset: str = "default",
        width: int = 480,
        height: int = 480,
    ) -> None:
        kwargs = _arguments(locals())
        bar = BarConfig(
            length=bar_length, width=BAR_WIDTH,
            height=BAR_HEIGHT if span_clearance is None else GATE_HEIGHT, mass=bar_mass,
            friction=bar_friction, sled=True, turn_friction=turn_friction,
            span_clearance=span_clearance, post_length=GATE_POST_LENGTH, yaw_inertia=yaw_inertia,
            turn_limit=turn_limit,
        )
        try:
            goals = TurnGoals(heading_change=goal_heading_change, end_advance=goal_end_advance)
            goals.check_fits(bar_length)
        except (TypeError, ValueError) as error:
            raise ValueError(f"goal_heading_change / goal_end_advance: {error}") from None
        try:
            rest = RestRule(max_speed=rest_speed, max_yaw_rate=rest_yaw_rate)
        except (TypeError, ValueError) as error:
            raise ValueError(f"rest_speed / rest_yaw_rate: {error}") from None
        # The goal centre advances at most the larger end advance, along a chord that the half
        # turn tilts.
        reach = goals.end_advance[1] / math.cos(0.5 * goals.heading_change[1])
        super().__init__(
            bar=bar, reset_noise_scale=reset_noise_scale,
            ant_start_offsets=GATE_ANT_OFFSETS if ant_start_offsets is None else ant_start_offsets,
            goal_reach=reach, ezpickle_kwargs=kwargs,
            goal_distance=None, goal_heading_range=None, goals=goals, rest=rest,
            bar_start_noise=bar_start_noise, position_tolerance=position_tolerance,
            heading_tolerance=heading_tolerance, terminate_on_success=terminate_on_success,
            frame_skip=frame_skip, max_cycles=max_cycles, render_mode=render_mode,
            width=width, height=height, render_preset=render_preset,
        )


class TwoAntBarPushEnv(_AntBarPush, name="two_ant_bar_push_v1", render_fps=20):
    """Two ants push a long bar to a goal pose; see the module docstring for the env card."""

    def __init__(
        self,
        *,
        max_cycles: int = 1000,
        bar_length: float = 3.0,
        bar_mass: float = 30.0,
        bar_friction: float = 0.0255,
        sled: bool = True,
        goal_distance: tuple[float, float] = (1.0, 2.0),
        goal_heading_range: float = 0.0,
        position_tolerance: float = 0.3,
        heading_tolerance: float = 0.15,
        bar_start_noise: tuple[float, float] = (0.1, 0.1),
        ant_start_offsets: Sequence[Sequence[float]] | None = None,
        reset_noise_scale: float = 0.1,
        terminate_on_success: bool = True,
        frame_skip: int = 5,
        render_mode: str | None = None,
        render_preset: str = "default",
        width: int = 480,
        height: int = 480,
    ) -> None:
        kwargs = _arguments(locals())
        bar = BarConfig(
            length=bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=bar_mass,
            friction=bar_friction, sled=bool(sled),
        )
        goal_distance = check_range("goal_distance", goal_distance, minimum=0.0)
        super().__init__(
            bar=bar, ant_start_offsets=ant_start_offsets, reset_noise_scale=reset_noise_scale,
            goal_reach=goal_distance[1], ezpickle_kwargs=kwargs,
            goal_distance=goal_distance, goal_heading_range=goal_heading_range,
            bar_start_noise=bar_start_noise, position_tolerance=position_tolerance,
            heading_tolerance=heading_tolerance, terminate_on_success=terminate_on_success,
            frame_skip=frame_skip, max_cycles=max_cycles, render_mode=render_mode,
            width=width, height=height, render_preset=render_preset,
        )


class TwoAntBarPushV0Env(TwoAntBarPushEnv, name="two_ant_bar_push_v0"):
    """The retired v0 of the task (:data:`V0_DEFAULTS`: a free 4 kg bar that turns): its public
    module raises, this class keeps its dynamics reproducible (its pinned rollout digest, its
    measurements in docs/results.md)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**{**V0_DEFAULTS, **kwargs})
