"""Scripted controllers for the bar-push tasks: what the tests and the calibration measure with.

* :func:`ant_gait` and :data:`ANT_PUSH_GAIT`: an open-loop ant gait (one sinusoid per joint), and
  the gait that pushed hardest on a fixed wall in the seeded search of
  :func:`search_push_gait` (``experiments/bar_push_calibration.py`` reruns it).
* :func:`push_bar_ends`: external forces at the bar's ends (``xfrc_applied``), each bounded like
  one ant's push, toward that end's goal position; it stands in for ants that push perfectly.
* :func:`arm_pusher_action`: a Fetch arm that moves behind its end of the bar and pushes it toward
  the goal, the scripted pusher of the manipulator task.
* :func:`run_episode`: one episode of a bar-push env under such controllers.
* :class:`BarCarrier` (:mod:`.jaco_carrier`): the two Jaco arms' scripted carrier (grasp both
  ends, lift, carry, put down), or one arm's at its end or the bar's centre; :func:`run_carrier`.
* :class:`PushPlanner`: a planner with simulator access that searches over closed-loop macros
  (:func:`arm_macros`: pushes and presses of the Fetch arms, :class:`ArmPush`) on a scratch copy
  of the env's `MjData`, the robots acting only through ``env.step`` (``experiments/bar_planner.py``).
* The ants' planner, :func:`ant_push_planner`: the same search over :class:`AntGaitMacro` (open-loop
  gaits found by :func:`search_sled_gait`, :data:`ANT_SLED_GAIT` and :data:`ANT_LONE_SLED_GAIT`,
  played in 8 directions by the ant's symmetries, :func:`turn_ant_action` and
  :func:`mirror_ant_action`), scored by :class:`AntPushScore`.

None of this is used by the envs themselves: the package sits above the tasks and nothing below
imports it. Its modules, by concept: :mod:`.ant_gaits` (the ants' open-loop gaits, the wall
push), :mod:`.pushers` (external pushes, the floors, the arms' pushers), :mod:`.planner` (the
macros and :class:`PushPlanner`), :mod:`.ant_planner` (the ants' gait macros and planner).
"""

from __future__ import annotations

from coopskill_envs.scripted.ant_gaits import (
    ANT_GAIT_SIZE,
    ANT_GATE_GAIT,
    ANT_GATE_GAIT_TURNS,
    ANT_LONE_SLED_GAIT,
    ANT_LONE_SLED_GAIT_TURNS,
    ANT_MAX_PUSH,
    ANT_PUSH_GAIT,
    ANT_SLED_GAIT,
    ANT_SLED_GAIT_TURNS,
    ant_gait,
    search_push_gait,
    wall_push_force,
    wall_push_scene,
)
from coopskill_envs.scripted.ant_planner import (
    AntGaitMacro,
    AntPushScore,
    ant_gait_macros,
    ant_push_planner,
    gait_action,
    mirror_ant_action,
    open_loop_gait,
    search_sled_gait,
    sled_gaits,
    steered_gait,
    turn_ant_action,
)
from coopskill_envs.scripted.jaco_carrier import BarCarrier, run_carrier
from coopskill_envs.scripted.planner import (
    ARM_APPROACH_LIMIT,
    MACRO_STEP_LIMIT,
    ArmMacro,
    ArmPush,
    HoldMacro,
    PlanResult,
    PushPlanner,
    ScaledMacro,
    arm_macros,
    arm_push_reachable,
)
from coopskill_envs.scripted.pushers import (
    ARM_CLEARANCE,
    ARM_PUSH_HEIGHT,
    ARM_PUSH_INSET,
    ARM_PUSH_STEP,
    ARM_TRAVEL_HEIGHT,
    FINGER_HALF_THICKNESS,
    arm_pusher_action,
    arm_pushers,
    constant_actions,
    open_loop_push,
    push_bar_ends,
    ram_bar,
    random_actions,
    run_episode,
    travel_height,
    zero_actions,
)

__all__ = [
    "ANT_GAIT_SIZE",
    "ANT_GATE_GAIT",
    "ANT_GATE_GAIT_TURNS",
    "ANT_LONE_SLED_GAIT",
    "ANT_LONE_SLED_GAIT_TURNS",
    "ANT_MAX_PUSH",
    "ANT_PUSH_GAIT",
    "ANT_SLED_GAIT",
    "ANT_SLED_GAIT_TURNS",
    "ARM_APPROACH_LIMIT",
    "ARM_CLEARANCE",
    "ARM_PUSH_HEIGHT",
    "ARM_PUSH_INSET",
    "ARM_PUSH_STEP",
    "ARM_TRAVEL_HEIGHT",
    "AntGaitMacro",
    "AntPushScore",
    "ArmMacro",
    "ArmPush",
    "FINGER_HALF_THICKNESS",
    "HoldMacro",
    "BarCarrier",
    "MACRO_STEP_LIMIT",
    "PlanResult",
    "PushPlanner",
    "ScaledMacro",
    "ant_gait",
    "ant_gait_macros",
    "ant_push_planner",
    "arm_macros",
    "arm_push_reachable",
    "arm_pusher_action",
    "arm_pushers",
    "constant_actions",
    "gait_action",
    "mirror_ant_action",
    "open_loop_gait",
    "open_loop_push",
    "push_bar_ends",
    "ram_bar",
    "random_actions",
    "run_carrier",
    "run_episode",
    "search_push_gait",
    "search_sled_gait",
    "sled_gaits",
    "steered_gait",
    "travel_height",
    "turn_ant_action",
    "wall_push_force",
    "wall_push_scene",
    "zero_actions",
]
