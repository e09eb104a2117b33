"""Two ants, two goals: every goal must have an ant on it.

![two_ant_reach_v0](../images/two_ant_reach.png)

A random-action rollout (`python -m coopskill_envs.play --task two_ant_reach_v0 --policy random --strip docs/images/two_ant_reach_strip.png`):

![two_ant_reach_v0 rollout](../images/two_ant_reach_strip.png)

## Description
Two Gymnasium ants stand on an open floor. Each episode samples two goal positions on the
floor. The team succeeds when **each goal has its own ant** within `goal_tolerance` of it; which
ant takes which goal is not fixed, so the ants must split the goals between them. The reward is
sparse and shared: nothing until both goals are covered.

The ants collide with each other (each ant's own limbs ignore one another, as in `Ant-v5`).

## Agents
`ant_0` and `ant_1`, both present until the episode ends.

## Action space
`Box(-1, 1, (8,), float32)` per agent: torques (times the gear, 150) on hip_4, ankle_4, hip_1,
ankle_1, hip_2, ankle_2, hip_3, ankle_3, the order of `Ant-v5`. Finite values outside `[-1, 1]`
are clipped. An action may be a numpy array, a list or a torch tensor (taken as its values:
detached, on the CPU, bfloat16 as float32). A missing or unknown agent key, a string, `None`, a
mapping, a ragged nesting of lists, a wrong shape, a dtype that is not a real number type, or a
NaN/inf raises `coopskill_envs.core.ActionError` (a `ValueError`) naming the agent, and the
simulation is left as it was.

## Observation space
`Box(-inf, inf, (35,), float64)` per agent. Positions are in metres in the world frame (the
floor's x, y axes); "own" is the observing ant.

| index | quantity | unit |
|---|---|---|
| 0-26 | own proprioception, the layout of `coopskill_envs.robots.ant` (torso z, quaternion, 8 joint angles, torso linear and angular velocity, 8 joint velocities) | m, rad, m/s, rad/s |
| 27-28 | goal 0 minus own torso x-y | m |
| 29-30 | goal 1 minus own torso x-y | m |
| 31-32 | teammate torso x-y minus own torso x-y | m |
| 33-34 | teammate torso x-y velocity | m/s |

`state()`: `Box(-inf, inf, (62,), float64)`: the model's `qpos` (30: `ant_0`'s free joint and 8
hinges, then `ant_1`'s), `qvel` (28, same order), then goal 0 x-y and goal 1 x-y.

## Goal view (for HER)
* `achieved_goal()`: `(4,)` = `ant_0` torso x-y, `ant_1` torso x-y.
* `desired_goal()`: `(4,)` = goal 0 x-y, goal 1 x-y.
* `compute_reward(achieved, desired, info)` takes any leading batch shape and returns 1.0 where
  some assignment of the two goals to the two ants puts each goal within `goal_tolerance` of its
  own ant, else 0.0. It is invariant to the order of the goals (and of the ants) and is exactly
  the reward the env returns.

## Rewards
1.0 for both agents on every step at which the success condition holds, else 0.0.

## Starting state
`ant_0` at `(-ant_spacing / 2, 0)` and `ant_1` at `(+ant_spacing / 2, 0)`, both facing +x, with
`Ant-v5`'s reset noise (`reset_noise_scale`). Goals are drawn uniformly in the disc of radius
`arena_radius`, rejecting draws closer than `min_start_distance` to either start or closer than
`min_goal_separation` to the other goal. `reset(options={"goals": [[x0, y0], [x1, y1]]})` sets the
goals instead (evaluation on fixed layouts).

## Reset options
`reset(seed=None, options=None)`: `seed` is `None` or an int >= 0; `options` is `None` or a
mapping whose keys are among the ones below. An unknown key (a typo such as `goal` for
`goals`) raises `coopskill_envs.core.ResetOptionError` listing the known keys; until 2026-12-25
(issue 38) it was ignored, Gymnasium's convention, so a typo silently drew a random pair of goals. PettingZoo's API tests'
probe, `options={"options": 1}`, is accepted and ignored.

| key | value |
|---|---|
| `goals` | `(2, 2)` real numbers (a nested list, tuple or array; torch tensors too), goal 0 x-y and goal 1 x-y in metres, each within `arena_radius` of the origin. They skip the sampler's `min_start_distance` and `min_goal_separation` rules, but goals that the start already reaches are refused: with each ant at its start, under the better assignment, both goals within `goal_tolerance` plus the reset noise's largest x-y shift (`reset_noise_scale` times sqrt 2). |

Everything is checked before anything changes. A refused reset raises
`coopskill_envs.core.ResetError` (a `ValueError`; `ResetTypeError`, also a `TypeError`, for a
value of the wrong type, e.g. a string goal or an `options` that is not a mapping) naming the
argument or key, what was expected and what came; the env, its random generator (a refused
reset with a seed does not reseed) and the running episode are then exactly as before, and
`step` carries on with that episode.

## Episode end
* Terminated when the success condition holds and `terminate_on_success` is true.
* Truncated after `max_cycles` steps, or at once if the physics becomes unstable (MuJoCo's bad
  qpos/qvel/qacc warnings); then `info[agent]["physics_unstable"]` is true and the next `reset`
  starts cleanly.
* An ant that falls on its back (`info[agent]["flipped"]`) does **not** end the episode. A
  flipped ant can rarely right itself, so the episode usually runs on to `max_cycles` without
  success; the flag makes such failures visible in the logs.

## Info
Every `info[agent]` holds `is_success`, `goal_distances` (each goal's distance to its nearest ant,
m), `assignment_distance` (the larger goal-ant distance under the better assignment, m: success is
`assignment_distance <= goal_tolerance`), `flipped` and `torso_xy` (this ant), `physics_unstable`
and `cycle` (steps since reset).

## Arguments
`parallel_env(**kwargs)`, `env(**kwargs)` and `raw_env(**kwargs)` take the fields of
`TwoAntReachArguments`, which the env keeps as `env.arguments`. A bad value raises a `ValueError`
naming the argument, what was expected and what came; an unknown name, a `TypeError`.

## Version history
* v0: first release.
"""  # noqa: E501  (the env card, docs/envs/: kept as written, tables cannot wrap)

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from coopskill_envs.arenas import add_goal_marker, floor_arena
from coopskill_envs.core.checks import check_non_negative, check_positive
from coopskill_envs.core.errors import ResetOptionError
from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.multi_robot_env import MultiRobotEnv
from coopskill_envs.core.reset_checks import real_array
from coopskill_envs.core.task_arguments import RenderArguments
from coopskill_envs.robots.ant import ANT_LEG_REACH, Ant

_GOAL_COLORS = ([0.95, 0.35, 0.2, 0.6], [0.2, 0.55, 0.95, 0.6])
_MAX_GOAL_DRAWS = 10_000


def squared_pairwise_distances(ants: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Squared distances ``[..., ant, goal]`` between ``(..., 2, 2)`` ant and goal x-y arrays."""
    diff = ants[..., :, None, :] - goals[..., None, :, :]
    diff *= diff
    return diff[..., 0] + diff[..., 1]


def squared_assignment_distance(squared_pairwise: np.ndarray) -> np.ndarray:
    """Square of the larger ant-goal distance under the better of the two goal-to-ant assignments."""
    d = squared_pairwise.reshape(*squared_pairwise.shape[:-2], 4)
    straight = np.maximum(d[..., 0], d[..., 3])
    crossed = np.maximum(d[..., 1], d[..., 2])
    return np.minimum(straight, crossed)


def assignment_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """The larger ant-goal distance under the better of the two goal-to-ant assignments, m.

    Args:
        achieved_goal: ``(..., 4)``, the two ants' x-y.
        desired_goal: ``(..., 4)``, the two goals' x-y.
    """
    return np.sqrt(squared_assignment_distance(_squared_pairwise_from_goal_view(achieved_goal, desired_goal)))


def _squared_pairwise_from_goal_view(achieved_goal, desired_goal) -> np.ndarray:
    ants = np.asarray(achieved_goal, dtype=np.float64)
    goals = np.asarray(desired_goal, dtype=np.float64)
    return squared_pairwise_distances(
        ants.reshape(*ants.shape[:-1], 2, 2), goals.reshape(*goals.shape[:-1], 2, 2)
    )


@dataclasses.dataclass(frozen=True, kw_only=True)
class TwoAntReachArguments(RenderArguments):
    """The arguments of `TwoAntReachEnv`: the table of its card."""

    max_cycles: int = 500
    """steps per episode before truncation (25 s of simulated time)"""
    arena_radius: float = 5.0
    """radius of the disc the goals are drawn from, m"""
    goal_tolerance: float = 0.5
    """success distance between a goal and its ant's torso, m"""
    min_goal_separation: float = 2.0
    """minimum distance between the two goals, m"""
    min_start_distance: float = 2.0
    """minimum distance from each goal to each ant's start, m"""
    ant_spacing: float = 3.0
    """distance between the two start positions, m (at least 2.26, two leg spans)"""
    reset_noise_scale: float = 0.1
    """`Ant-v5`'s reset noise on joint angles and velocities"""
    terminate_on_success: bool = True
    """end the episode at the first success step"""
    frame_skip: int = 5
    """physics steps (0.01 s each) per env step"""

    def __post_init__(self) -> None:
        check_positive("arena_radius", self.arena_radius)
        check_positive("goal_tolerance", self.goal_tolerance)
        check_non_negative("min_goal_separation", self.min_goal_separation)
        check_non_negative("min_start_distance", self.min_start_distance)
        check_positive("ant_spacing", self.ant_spacing)
        if self.ant_spacing < 2 * ANT_LEG_REACH:
            raise ValueError(
                f"ant_spacing must be at least {2 * ANT_LEG_REACH:.2f} m so the ants start apart, "
                f"got {self.ant_spacing}"
            )
        if self.min_goal_separation >= 2 * self.arena_radius:
            raise ValueError(
                f"min_goal_separation ({self.min_goal_separation} m) must be below the arena diameter "
                f"({2 * self.arena_radius} m)"
            )


class TwoAntReachEnv(MultiRobotEnv, name="two_ant_reach_v0", render_fps=20, arguments=TwoAntReachArguments):
    """Two ants must cover two goals between them; see the module docstring for the env card."""

    def __init__(self, **kwargs: Any) -> None:
        args = self.arguments = self.Arguments(**kwargs)
        self.arena_radius = float(args.arena_radius)
        self.goal_tolerance = float(args.goal_tolerance)
        self._squared_tolerance = self.goal_tolerance**2
        self.min_goal_separation = float(args.min_goal_separation)
        self.min_start_distance = float(args.min_start_distance)
        self.terminate_on_success = bool(args.terminate_on_success)
        half = args.ant_spacing / 2.0
        self.start_positions = np.array([[-half, 0.0], [half, 0.0]])
        robots = [
            Ant(f"ant_{i}", index=i, base_pos=self.start_positions[i],
                reset_noise_scale=args.reset_noise_scale)
            for i in range(2)
        ]
        self.goals = np.zeros((2, 2))
        super().__init__(
            robots=robots, frame_skip=args.frame_skip, max_cycles=args.max_cycles,
            render_mode=args.render_mode, width=args.width, height=args.height, camera_name="overview",
            render_preset=args.render_preset, ezpickle_kwargs=args.as_kwargs(),
        )

    # --- scene ----------------------------------------------------------------------------
    def _build_scene(self) -> mujoco.MjSpec:
        scene = floor_arena(view_radius=self.arena_radius)
        for i, rgba in enumerate(_GOAL_COLORS):
            add_goal_marker(scene, f"goal_{i}", radius=self.goal_tolerance, rgba=rgba)
        return scene

    def _bind_task(self) -> None:
        self._goal_sites = [self.model.site(f"goal_{i}").id for i in range(2)]
        self._xy_index = np.stack([robot.qpos_index[:2] for robot in self.robots])
        self._xy_flat = self._xy_index.ravel()
        self._velocity_xy_index = np.stack([robot.qvel_index[:2] for robot in self.robots])
        self._build_observation_gather()

    @property
    def task_observation_size(self) -> int:
        return 8

    @property
    def task_state_size(self) -> int:
        return 4

    # --- episode --------------------------------------------------------------------------
    reset_option_keys = frozenset({"goals"})

    def _parse_options(self, options: Mapping[str, Any]) -> np.ndarray | None:
        """``options["goals"]`` as a checked ``(2, 2)`` array, or ``None`` to sample the goals."""
        if "goals" not in options:
            return None
        expected = (
            "a (2, 2) array of finite real numbers (x, y in metres, within arena_radius "
            f"{self.arena_radius:g} m of the origin)"
        )
        goals = real_array("goals", options["goals"], (2, 2), expected)
        radii = np.hypot(goals[:, 0], goals[:, 1])
        if (radii > self.arena_radius).any():
            raise ResetOptionError(
                f"options['goals']: expected {expected}, got {goals.tolist()}, "
                f"{radii.max():.4g} m from the origin"
            )
        # Reset noise moves each torso by up to reset_noise_scale in x and in y from its start.
        reach = self.goal_tolerance + math.sqrt(2.0) * max(r.reset_noise_scale for r in self.robots)
        squared = squared_assignment_distance(squared_pairwise_distances(self.start_positions, goals))
        if squared <= reach * reach:
            raise ResetOptionError(
                f"options['goals']: expected goals that the ants' start does not already reach "
                f"(under the better assignment, some goal more than {reach:.4g} m, goal_tolerance plus "
                f"the reset noise, from its ant's start {self.start_positions.tolist()}), got "
                f"{goals.tolist()}: the episode would start solved"
            )
        return goals

    def _initialize_episode(self, rng: np.random.Generator, goals: np.ndarray | None) -> None:
        self.goals = self._sample_goals(rng) if goals is None else goals
        for site, goal in zip(self._goal_sites, self.goals):
            self.model.site_pos[site, :2] = goal
        self._observation_source[self._goal_slots] = self.goals.ravel()

    def _sample_goals(self, rng: np.random.Generator) -> np.ndarray:
        goals = np.zeros((2, 2))
        for i in range(2):
            for _ in range(_MAX_GOAL_DRAWS):
                radius = self.arena_radius * np.sqrt(rng.uniform())
                angle = rng.uniform(-np.pi, np.pi)
                goal = radius * np.array([np.cos(angle), np.sin(angle)])
                far_from_starts = np.all(
                    np.linalg.norm(self.start_positions - goal, axis=1) >= self.min_start_distance
                )
                far_from_other = i == 0 or np.linalg.norm(goal - goals[0]) >= self.min_goal_separation
                if far_from_starts and far_from_other:
                    goals[i] = goal
                    break
            else:
                raise ValueError(
                    "could not place the goals: arena_radius too small for min_start_distance "
                    f"{self.min_start_distance} and min_goal_separation {self.min_goal_separation}"
                )
        return goals

    # --- observations -----------------------------------------------------------------------
    def _task_observations(self) -> np.ndarray:
        ants = self.data.qpos[self._xy_index]
        velocities = self.data.qvel[self._velocity_xy_index]
        out = np.empty((2, 8))
        out[:, 0:4] = (self.goals[None, :, :] - ants[:, None, :]).reshape(2, 4)
        out[:, 4:6] = ants[::-1] - ants
        out[:, 6:8] = velocities[::-1]
        return out

    def _observations(self) -> dict[str, np.ndarray]:
        # Every slot is a difference of two entries of [qpos, qvel, goals, 0], so both agents'
        # observations are two gathers and one subtraction (see _build_observation_gather): a fast
        # path of the base class's _plain_observations, checked against it (core.fast_paths).
        source = self._observation_source
        source[self._qpos_slots] = self.data.qpos
        source[self._qvel_slots] = self.data.qvel
        rows = source[self._gather_plus] - source[self._gather_minus]
        return {"ant_0": rows[0], "ant_1": rows[1]}

    def _build_observation_gather(self) -> None:
        nq, nv = self.model.nq, self.model.nv
        goal_slots = nq + nv + np.arange(4)
        zero = nq + nv + 4
        # [qpos, qvel, goals, 0]: the goals are written at reset, the state at every step.
        self._observation_source = np.zeros(nq + nv + 5)
        self._qpos_slots, self._qvel_slots = slice(0, nq), slice(nq, nq + nv)
        self._goal_slots = slice(nq + nv, nq + nv + 4)
        plus, minus = [], []
        for own, mate in zip(self.robots, self.robots[::-1]):
            own_xy, mate_xy = own.qpos_index[:2], mate.qpos_index[:2]
            proprio = np.concatenate((own.qpos_index[2:], nq + own.qvel_index))
            plus.append(np.concatenate((proprio, goal_slots, mate_xy, nq + mate.qvel_index[:2])))
            minus.append(np.concatenate((
                np.full(len(proprio), zero), np.tile(own_xy, 2), own_xy, np.full(2, zero)
            )))
        self._gather_plus, self._gather_minus = np.stack(plus), np.stack(minus)

    def _task_state(self) -> np.ndarray:
        return self.goals.ravel().copy()

    # --- goal view ----------------------------------------------------------------------------
    def achieved_goal(self) -> np.ndarray:
        return self.data.qpos[self._xy_index.ravel()]

    def desired_goal(self) -> np.ndarray:
        return self.goals.ravel().copy()

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        squared = _squared_pairwise_from_goal_view(achieved_goal, desired_goal)
        reward = (squared_assignment_distance(squared) <= self._squared_tolerance).astype(np.float64)
        return reward if reward.ndim else float(reward)

    def _measure(self) -> None:
        # The arithmetic of squared_pairwise_distances and squared_assignment_distance on Python
        # floats (numpy's overhead on 2x2 arrays was a quarter of a step's Python time); the same
        # IEEE operations in the same order, so success equals compute_reward's bit for bit (a
        # fast path of _plain_success, checked against it). Success and the infos read them.
        ax0, ay0, ax1, ay1 = self.data.qpos[self._xy_flat].tolist()
        gx0, gy0, gx1, gy1 = self.goals.ravel().tolist()
        dx, dy = ax0 - gx0, ay0 - gy0
        d00 = dx * dx + dy * dy
        dx, dy = ax0 - gx1, ay0 - gy1
        d01 = dx * dx + dy * dy
        dx, dy = ax1 - gx0, ay1 - gy0
        d10 = dx * dx + dy * dy
        dx, dy = ax1 - gx1, ay1 - gy1
        d11 = dx * dx + dy * dy
        self._ant_positions = (ax0, ay0, ax1, ay1)
        self._squared_pairwise = (d00, d01, d10, d11)
        straight = d00 if d00 >= d11 else d11
        crossed = d01 if d01 >= d10 else d10
        self._squared_assignment = straight if straight <= crossed else crossed

    def _evaluate_success(self) -> bool:
        return self._squared_assignment <= self._squared_tolerance

    # --- info -----------------------------------------------------------------------------------
    def _plain_task_info(self) -> dict[str, Any]:
        """The definition of the shared info: each goal's distance to its nearer ant, and the
        assignment distance that success compares with ``goal_tolerance``, metres."""
        ants, goals = self.data.qpos[self._xy_index], self.goals
        return {
            "goal_distances": np.sqrt(squared_pairwise_distances(ants, goals).min(axis=0)),
            "assignment_distance": float(assignment_distance(self.achieved_goal(), self.desired_goal())),
        }

    @fast_path_of("_plain_task_info")
    def _task_info(self) -> dict[str, Any]:
        # From the distances measured for this step.
        d00, d01, d10, d11 = self._squared_pairwise
        return {
            "goal_distances": np.array((math.sqrt(min(d00, d10)), math.sqrt(min(d01, d11)))),
            "assignment_distance": math.sqrt(self._squared_assignment),
        }

