"""Two ants, one long heavy bar: push the bar to a goal pose, position *and* heading.

![two_ant_bar_push_v0](../images/two_ant_bar_push.png)

A random-action rollout (`python -m coopskill_envs.play --task two_ant_bar_push_v0 --policy random --strip docs/images/two_ant_bar_push_strip.png`):

![two_ant_bar_push_v0 rollout](../images/two_ant_bar_push_strip.png)

*Left: the start, the bar (orange) and its goal pose (green). Right: the goal reached by two
scripted pushes, one at each end (`benchmarks/bar_push_calibration.py images`).*

## Description
Two Gymnasium ants stand behind a long, heavy bar lying on an open floor. Each episode samples a
goal pose ahead of the bar: its centre `goal_distance` away and its heading within
`goal_heading_range` of the start heading. The team succeeds when the bar's centre is within
`position_tolerance` of the goal centre **and** its heading is within `heading_tolerance` of the
goal heading, modulo pi (a bar turned by pi is the same bar in the same place). The reward is
sparse and shared.

The defaults are chosen from measurements (below) so that one ant cannot do the job:

* **Too heavy to slide alone.** The bar's floor friction, `bar_friction * bar_mass * g` = 9.8 N,
  is 1.4 times the strongest sustained push we found for one ant (6.9 N) and above the 8.9 N at
  which a horizontal push makes the ant's own feet slip. Two ants, one near each end, out-push it.
* **Pushed at one end, it turns.** A bar pushed at one end pivots about its other end: moving the
  centre the shortest goal distance (1 m) turns a 3 m bar by about 2 * 1 / 3 = 0.67 rad, more than
  `goal_heading_range` plus `heading_tolerance` (0.45 rad). In 50 seeded episodes, a push of the
  same strength at one end never succeeded; pushes at both ends always did.
* **It neither flies off nor flips an ant.** An ant running into its middle at up to 3 m/s while
  playing its strongest pushing gait moves the 4 kg bar at most 0.26 m (a 0.1 kg bar, the light box
  of the published version, flew 6.3 m), and no ant flipped. The bar is 0.3 m deep and 0.4 m tall
  (a 0.2 m deep bar tipped over under random kicks), below the ant's torso centre (about 0.55 m).

What the defaults do not exclude: one ant that alternates between the two ends, "walking" the bar
by pivots about each end, needs only half the bar's friction at each pivot. The 3 m walk between
the ends makes this slow, and `contact_impulse_share` near 1 for one ant shows it in the logs.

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
| 41 | bar yaw rate | rad/s |
| 42-43 | teammate torso x-y minus own x-y | m |

`state()`: `Box(-inf, inf, (75,), float64)`: `qpos` (37: `ant_0`'s free joint and 8 hinges,
`ant_1`'s, then the bar's free joint), `qvel` (34, same order), then the goal view (4).

## Goal view (for HER)
* `achieved_goal()`: `(4,)` = the bar's centre x-y and `(cos 2h, sin 2h)` of its heading h.
* `desired_goal()`: `(4,)` = the same for the goal pose.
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
`bar_start_noise` (m, rad). `ant_i` stands at `ant_start_offsets[i]` (along the bar, behind it)
facing the bar, with `Ant-v5`'s reset noise; by default each ant is 0.3 m in from its end and
1.35 m behind the bar's centre line. The goal centre lies straight ahead of the bar (its +y side,
away from the ants), along the bar's mean heading over the turn. `reset(options={"goal": (x, y,
heading)})` fixes the goal pose and `reset(options={"bar": (x, y, heading)})` the start pose.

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
`python benchmarks/bar_push_calibration.py ant [--search]` (seeded; mujoco 4.0.1, x86_64, one
core). The push bound is `coopskill_envs.scripted.ANT_MAX_PUSH`, the best of three seeded
cross-entropy searches over open-loop gaits (6.6, 6.9 and 5.9 N; gaits that flip the ant do not
count). `tests/test_bar_push.py` checks these claims.

| quantity | value |
|---|---|
| one ant's strongest sustained push (best gait on a fixed 0.4 m wall, mean of the last 2 s of 4 s) | 6.9 N (peaks of 255 N in leg strokes) |
| friction bound of a horizontal push (ant weight x floor friction 1) | 8.9 N |
| bar floor friction at the defaults (0.25 x 4 kg x g) | 9.8 N |
| ant running into the middle of the default bar at 1-3 m/s with that gait, 24 runs of 3 s: largest shift / speed / ants flipped | 0.26 m / 0.71 m/s / 0 |
| the same with a 0.1 kg bar | 6.3 m / 5.1 m/s / 0 |
| both ends pushed, at most 6.9 N each (xfrc toward the goal), 50 seeded episodes: successes / mean steps / mean final heading error | 50 / 86 / 0.11 rad |
| end 0 alone, same pushes: successes / mean steps / mean final heading error | 0 / 1000 / 0.45 rad |
| end 1 alone: successes / mean steps / mean final heading error | 0 / 1000 / 0.45 rad |

Planners with simulator access over the shipped ant primitive's skills (held 10 steps at the
hierarchy's action scale 0.6), each skill choice simulated on a scratch copy of `MjData`, the ants
acting only through their own actuators (`benchmarks/bar_planner.py`, evaluation seeds; 5 episodes,
shared 2-core machine). No low-level ant planner exists yet, so neither bound of the cooperation
claim is measured on 20 episodes: one ant alone succeeded as often as two (both on seed 1000001).

| planner, 5 evaluation episodes | command | successes | contact shares | simulated steps per episode |
|---|---|---|---|---|
| both ants, 4 skill directions each (16 pairs per choice) | `python benchmarks/bar_planner.py --task two_ant_bar_push_v0 --over skills --robots both --directions 4 --episodes 5` | 1 / 5 | 0.52 / 0.48 | 14,113 |
| `ant_0` alone, 8 directions and the best one's continuations (16 per choice) | `python benchmarks/bar_planner.py --task two_ant_bar_push_v0 --over skills --robots 0 --directions 8 --beam 1 --episodes 5` | 1 / 5 | 1.00 / 0.00 | 13,531 |

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)`, `raw_env(**kwargs)` take:

| argument | default | meaning |
|---|---|---|
| `max_cycles` | 1000 | steps per episode before truncation (50 s) |
| `bar_length` | 3.0 | bar length, m |
| `bar_mass` | 4.0 | bar mass, kg |
| `bar_friction` | 0.25 | bar's sliding friction against the floor and the ants |
| `goal_distance` | (1.0, 2.0) | range of the goal centre's distance from the start centre, m |
| `goal_heading_range` | 0.3 | largest goal heading change, rad |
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
* v0: first release.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from coopskill_envs.arenas import floor_arena
from coopskill_envs.robots.ant import ANT_LEG_REACH, Ant
from coopskill_envs.tasks.bar import BarConfig, BarPushEnv, DiscRegion, check_range

#: Depth of the bar across its long axis, metres (a 0.2 m deep bar tipped over under random kicks).
BAR_WIDTH = 0.3
#: Height of the bar, metres: below the standing torso's centre (about 0.55 m).
BAR_HEIGHT = 0.4


def default_ant_offsets(bar_length: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Each ant 0.3 m in from one end of the bar and 1.3 m behind its centre line, metres."""
    along = bar_length / 2.0 - 0.3
    behind = BAR_WIDTH / 2.0 + 1.2
    return ((-along, behind), (along, behind))


#: The v0 defaults that v1 changed (`TwoAntBarPushV0Env` keeps them).
V0_DEFAULTS = {"sled": False, "bar_mass": 4.0, "bar_friction": 0.25, "goal_heading_range": 0.3}


class TwoAntBarPushEnv(BarPushEnv, name="two_ant_bar_push_v1", render_fps=20):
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
        kwargs = dict(locals())
        kwargs.pop("self")
        kwargs.pop("__class__", None)
        bar = BarConfig(
            length=bar_length, width=BAR_WIDTH, height=BAR_HEIGHT, mass=bar_mass,
            friction=bar_friction, sled=bool(sled),
        )
        offsets = np.asarray(
            default_ant_offsets(bar.length) if ant_start_offsets is None else ant_start_offsets,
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
        self.ant_start_offsets = offsets
        # Start layout in the world: bar at the origin along x, ants on its -y side.
        starts = np.column_stack((offsets[:, 0], -offsets[:, 1]))
        robots = [
            Ant(f"ant_{i}", index=i, base_pos=starts[i], base_yaw=math.pi / 2,
                reset_noise_scale=reset_noise_scale)
            for i in range(2)
        ]
        goal_distance = check_range("goal_distance", goal_distance)
        self._view_radius = bar.length / 2.0 + goal_distance[1]
        super().__init__(
            robots=robots,
            robot_root_bodies=[f"ant_{i}/torso" for i in range(2)],
            bar=bar, bar_rest_height=0.0, bar_start=(0.0, 0.0, 0.0),
            bar_start_noise=bar_start_noise, push_direction=math.pi / 2,
            goal_distance=goal_distance, goal_heading_range=goal_heading_range,
            position_tolerance=position_tolerance, heading_tolerance=heading_tolerance,
            terminate_on_success=terminate_on_success,
            frame_skip=frame_skip, max_cycles=max_cycles, render_mode=render_mode,
            width=width, height=height, camera_name="overview", render_preset=render_preset,
            ezpickle_kwargs=kwargs,
        )

    @property
    def pose_region(self) -> DiscRegion:
        # Every corner of every pose the task draws: the farthest goal centre, its start noise,
        # then the bar's half diagonal.
        reach = self.goal_distance[1] + math.sqrt(2.0) * self.bar_start_noise[0]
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


class TwoAntBarPushV0Env(TwoAntBarPushEnv, name="two_ant_bar_push_v0"):
    """The retired v0 of the task (:data:`V0_DEFAULTS`: a free 4 kg bar that turns): its public
    module raises, this class keeps its dynamics reproducible (its pinned rollout digest, its
    measurements in docs/results.md)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**{**V0_DEFAULTS, **kwargs})
