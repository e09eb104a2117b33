"""A scripted carrier for the two-Jaco bar task: grasp, lift, carry, put down, let go.

:class:`BarCarrier` is a closed-loop controller with simulator access (it reads the bar's pose,
the goal pose and each hand's grip site every step) that acts only through ``env.step`` actions,
the arms' own Cartesian commands: nothing writes forces or the bar's state. The team moves through
phases together; a phase ends when every acting hand is on its target (1 cm, 0.05 rad) or after its
step limit:

1. ``above``: each hand over its grasp point (this far in from its end, :data:`GRASP_INSET`),
   fingers open and closing across the bar;
2. ``down``: the hand lowered to :data:`GRASP_HEIGHT` above the table (the fingers' pads at the
   bar's sides);
3. ``close``: fingers closed for :data:`CLOSE_STEPS` steps;
4. ``lift``: :data:`LIFT_HEIGHT` straight up;
5. ``carry``: each grasp point of the bar (read from the bar's pose, not the hand's) to where it
   lies on the goal pose, still lifted, the hands turning to the goal heading;
6. ``lower``: down to the grasp height;
7. ``open`` and ``up``: fingers open, hands up; with ``retry``, after :data:`RETRY_STEPS` steps
   up on a bar that is not on its goal at rest, the whole plan again from ``above``.

``grasp`` says where the acting arms hold the bar: ``"ends"`` (each arm its own end, the team's
plan), ``"centre"`` (a lone arm at the bar's middle) or ``"own_end"`` (a lone arm at its end).
``active`` says which arms act; the others are given zero actions (inert). ``action_scale``
multiplies every action (a margin for learners: 0.6 is the hierarchy's scale).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from coopskill_envs.robots.jaco import JACO_ACTION_SCALE, JACO_YAW_SCALE

#: Grasp point, metres in from the bar's end (the hand's fingers 12 cm across when open).
GRASP_INSET = 0.06
#: Grip-site height above the table top while grasping, metres: the fingers' tips then close on
#: the bar's sides (lower, they touch the table and stall; higher, they close over its top).
GRASP_HEIGHT = 0.05
#: Height the bar is lifted by, metres (the task counts it lifted at 0.03 m).
LIFT_HEIGHT = 0.08
#: Height over the grasp point on the way in, metres.
APPROACH_HEIGHT = 0.08
#: Steps the fingers close for (1.25 s: the finger servos close in about 1.2 s).
CLOSE_STEPS = 25
#: Steps the fingers open for before the hands go up.
OPEN_STEPS = 15
#: Steps held up before a retry.
RETRY_STEPS = 10
#: Each phase's step limit.
PHASE_LIMITS = {"above": 40, "down": 30, "close": CLOSE_STEPS, "lift": 30, "carry": 60, "lower": 30,
                "open": OPEN_STEPS, "up": 10**9}
PHASES = ("above", "down", "close", "lift", "carry", "lower", "open", "up")
#: When a hand is on its target: position (m) and yaw (rad).
REACHED_DISTANCE = 0.01
REACHED_YAW = 0.05
GRASPS = ("ends", "centre", "own_end")


def _wrap_half_turn(angle: float) -> float:
    """``angle`` modulo pi, in ``[-pi/2, pi/2)``: the hand closes across the bar either way round."""
    return (angle + 0.5 * math.pi) % math.pi - 0.5 * math.pi


class BarCarrier:
    """The scripted carrier (see the module docstring); call it with the env for each step's actions.

    Args:
        active: which arms act, in agent order; the others get zero actions.
        grasp: ``"ends"``, ``"centre"`` or ``"own_end"``.
        action_scale: factor in (0, 1] on every action.
        retry: start again from the first phase when the bar was put down off its goal.
    """

    def __init__(self, *, active: Sequence[bool] = (True, True), grasp: str = "ends",
                 action_scale: float = 1.0, retry: bool = True) -> None:
        if grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {GRASPS}, got {grasp!r}")
        if not 0.0 < action_scale <= 1.0:
            raise ValueError(f"action_scale must be in (0, 1], got {action_scale!r}")
        self.active = tuple(bool(a) for a in active)
        self.grasp = grasp
        self.action_scale = float(action_scale)
        self.retry = bool(retry)
        self.reset()

    def reset(self) -> None:
        """Start again at the first phase (call after each ``env.reset``)."""
        self.phase, self._steps, self._hold_yaw = PHASES[0], 0, {}

    def _grasp_points(self, env, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Where arm ``index`` holds the bar now and where that point lies on the goal pose (x-y)."""
        ends, goal_ends = env.bar_ends(), env.goal_ends()
        x, y, _ = env.bar_pose()
        gx, gy, _ = env.goal_pose
        centre, goal_centre = np.array([x, y]), np.array([gx, gy])
        if self.grasp == "centre":
            return centre, goal_centre
        k = int(np.argmin(np.abs(ends[:, 1] - env.robots[index].base_pos[1])))
        inward = (centre - ends[k]) / np.linalg.norm(centre - ends[k])
        goal_inward = (goal_centre - goal_ends[k]) / np.linalg.norm(goal_centre - goal_ends[k])
        return ends[k] + GRASP_INSET * inward, goal_ends[k] + GRASP_INSET * goal_inward

    def __call__(self, env) -> dict[str, np.ndarray]:
        table = env.bar_rest_height
        heading, goal_heading = float(env.bar_pose()[2]), float(env.goal_pose[2])
        actions, on_target = {}, []
        for i, robot in enumerate(env.robots):
            if not self.active[i]:
                actions[robot.name] = np.zeros(robot.action_size)
                continue
            here = robot.grip_position(env.data)
            grasp, goal_grasp = self._grasp_points(env, i)
            phase = self.phase
            if phase in ("above", "down", "close"):
                # Fingers closing across the bar: the hand's yaw is the bar's heading plus a quarter
                # turn, the nearer way round; kept from here on, then turned with the goal.
                self._hold_yaw[i] = _wrap_half_turn(heading - 0.5 * math.pi - robot.base_yaw)
            yaw = self._hold_yaw[i]
            if phase in ("carry", "lower", "open", "up"):
                yaw += _wrap_half_turn(goal_heading - 0.5 * math.pi - robot.base_yaw - yaw)
            grip = 1.0 if phase in ("close", "lift", "carry", "lower") else -1.0
            # Carrying, the hand steers the bar's own grasp point onto its goal (the bar sits in the
            # fingers off the grip site, and slips a little): where the hand is, plus what is left.
            steer = here[:2] + goal_grasp - grasp
            target = {
                "above": (*grasp, table + GRASP_HEIGHT + APPROACH_HEIGHT),
                "down": (*grasp, table + GRASP_HEIGHT),
                "close": (*grasp, table + GRASP_HEIGHT),
                "lift": (*here[:2], table + GRASP_HEIGHT + LIFT_HEIGHT),
                "carry": (*steer, table + GRASP_HEIGHT + LIFT_HEIGHT),
                "lower": (*steer, table + GRASP_HEIGHT),
                "open": (*here[:2], table + GRASP_HEIGHT),
                "up": (*here[:2], table + GRASP_HEIGHT + APPROACH_HEIGHT),
            }[phase]
            offset = np.asarray(target) - here
            turn = (yaw - robot.hand_yaw(env.data) + math.pi) % (2.0 * math.pi) - math.pi
            action = np.zeros(robot.action_size)
            action[:3] = np.clip(robot.to_base_direction(offset) / JACO_ACTION_SCALE, -1.0, 1.0)
            action[3] = np.clip(turn / JACO_YAW_SCALE, -1.0, 1.0)
            action[4] = grip
            actions[robot.name] = self.action_scale * action
            on_target.append(np.linalg.norm(offset) < REACHED_DISTANCE and abs(turn) < REACHED_YAW)
        self._steps += 1
        timed = phase in ("close", "open")
        if phase == "up":
            solved = env.compute_reward(env.achieved_goal(), env.desired_goal(), None) > 0.0
            if self.retry and self._steps >= RETRY_STEPS and not solved:
                self.phase, self._steps = PHASES[0], 0
        elif self._steps >= PHASE_LIMITS[phase] or (not timed and all(on_target)):
            self.phase, self._steps = PHASES[PHASES.index(phase) + 1], 0
        return actions


def run_carrier(env, carrier: BarCarrier, *, seed: int, options: dict | None = None) -> dict:
    """One episode under ``carrier``: the first agent's last info plus ``"steps"`` and
    ``"success_once"`` (see `coopskill_envs.scripted.run_episode`)."""
    from coopskill_envs.scripted.pushers import run_episode

    carrier.reset()
    return run_episode(env, seed=seed, actions=carrier, options=options)
