"""Scripted pushers of the bar tasks: external pushes at the bar's ends, the floors' policies that
look at nothing, and the Fetch arms' closed-loop pushers; :func:`run_episode` plays one episode."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import mujoco
import numpy as np

from coopskill_envs.robots.ant import ANT_ACTION_DIM
from coopskill_envs.scripted.ant_gaits import ANT_PUSH_GAIT, ant_gait
from coopskill_envs.tasks.bar import BarPushEnv


# ----------------------------------------------------------------------------------------------
# External pushes at the bar's ends
# ----------------------------------------------------------------------------------------------
def push_bar_ends(
    env: BarPushEnv, *, ends: Sequence[int], max_force: float, end_inset: float = 0.1,
    speed: float = 0.3, stop_distance: float = 0.03, gain: float = 20.0,
) -> None:
    """Write one step of pushes at the bar's ends into ``env.data.xfrc_applied``.

    Each pushed end gets a horizontal force of at most ``max_force`` (N), applied ``end_inset`` (m)
    in from the end, that pushes the end toward its goal position as an ant would: along the bar's
    normal (never pulling), tilted toward the goal along the bar by no more than the friction cone
    of the bar's surface allows. Its size is the end's share of the bar's floor friction plus
    ``gain`` (N s/m) times the shortfall from the wanted speed: ``speed`` (m/s, the pace of a
    pushing ant), slowing down near the goal, zero within ``stop_distance`` (m) of the goal line.
    Ends are numbered as in :meth:`BarPushEnv.bar_ends`.
    """
    bar, goal = env.bar_ends(), env.goal_ends()
    centre = bar.mean(axis=0)
    axis = (bar[1] - bar[0]) / np.linalg.norm(bar[1] - bar[0])
    normal = np.array([-axis[1], axis[0]])
    velocity = env.data.qvel[env._bar_qvel][:2]
    yaw_rate = env.bar_yaw_rate()
    share = 0.5 * env.bar.friction * env.bar.mass * 9.81
    cone = env.bar.friction
    wrench = np.zeros(6)
    com = env.data.xipos[env._bar_body]
    for end in ends:
        error = goal[end] - bar[end]
        remaining = float(error @ normal)
        if abs(remaining) <= stop_distance:
            continue
        direction = normal if remaining > 0 else -normal
        point = bar[end] + end_inset * (centre - bar[end]) / np.linalg.norm(centre - bar[end])
        arm = point - centre
        along = float((velocity + yaw_rate * np.array([-arm[1], arm[0]])) @ direction)
        wanted = min(speed, math.sqrt(abs(remaining) - stop_distance))
        push = float(np.clip(share + gain * (wanted - along), 0.0, max_force))
        slide = float(np.clip(gain * float(error @ axis), -cone * push, cone * push))
        force = push * direction + slide * axis
        scale = min(1.0, max_force / max(np.hypot(*force), 1e-12))
        force3 = np.append(scale * force, 0.0)
        wrench[:3] += force3
        wrench[3:] += np.cross(np.append(point, com[2]) - com, force3)
    env.data.xfrc_applied[env._bar_body] = wrench


def ram_bar(
    env: BarPushEnv, *, seed: int, speed: float, gait: np.ndarray = ANT_PUSH_GAIT,
    duration: float = 3.0, setback: float = 1.3,
) -> dict:
    """``ant_0`` runs into the middle of the bar at ``speed`` (m/s) while playing ``gait``.

    ``ant_1`` is moved 10 m away. Returns the bar's largest displacement from its start (m) and
    largest speed (m/s), and whether ``ant_0`` was flipped at the end.
    """
    env.reset(seed=seed)
    ant, other = env.robots[0], env.robots[1]
    start = env.bar_pose()
    normal = np.array([-math.sin(start[2]), math.cos(start[2])])
    data = env.data
    data.qpos[ant.qpos_index[:2]] = start[:2] - setback * normal
    data.qvel[ant.qvel_index[:2]] = speed * normal
    data.qpos[other.qpos_index[:2]] = start[:2] + np.array([10.0, -10.0])
    mujoco.mj_forward(env.model, data)
    idle = np.zeros(ANT_ACTION_DIM)
    largest_shift = largest_speed = 0.0
    for k in range(round(duration / env.dt)):
        env.step({ant.name: ant_gait(gait, k * env.dt), other.name: idle})
        pose = env.bar_pose()
        largest_shift = max(largest_shift, float(np.hypot(*(pose[:2] - start[:2]))))
        largest_speed = max(largest_speed, float(np.hypot(*env.data.qvel[env._bar_qvel][:2])))
        if not env.agents:
            break
    return {"shift": largest_shift, "speed": largest_speed, "flipped": ant.is_flipped(env.data)}


def zero_actions(env: BarPushEnv) -> dict[str, np.ndarray]:
    """An all-zero action for every agent."""
    return {agent: np.zeros(env.action_space(agent).shape) for agent in env.possible_agents}


def constant_actions(
    action: Sequence[float], active: Sequence[bool]
) -> Callable[[BarPushEnv], dict[str, np.ndarray]]:
    """Every step the same ``action`` for the agents where ``active[i]``, zero elsewhere: a floor
    that looks at nothing."""
    action = np.asarray(action, dtype=np.float64)

    def actions(env: BarPushEnv) -> dict[str, np.ndarray]:
        return {agent: action if on else np.zeros_like(action)
                for agent, on in zip(env.possible_agents, active)}

    return actions


def open_loop_push(
    action: Sequence[float], steps: Sequence[int]
) -> Callable[[BarPushEnv], dict[str, np.ndarray]]:
    """Agent ``i`` plays ``action`` for the first ``steps[i]`` steps of the episode, then zero
    (holds still): an open-loop schedule, the floor of a rest rule."""
    action = np.asarray(action, dtype=np.float64)

    def actions(env: BarPushEnv) -> dict[str, np.ndarray]:
        return {agent: action if env._cycle < n else np.zeros_like(action)
                for agent, n in zip(env.possible_agents, steps)}

    return actions


def random_actions(seed: int) -> Callable[[BarPushEnv], dict[str, np.ndarray]]:
    """Uniform random actions in each agent's action box, from a generator seeded with ``seed``."""
    rng = np.random.default_rng(seed)

    def actions(env: BarPushEnv) -> dict[str, np.ndarray]:
        return {agent: rng.uniform(env.action_space(agent).low, env.action_space(agent).high)
                for agent in env.possible_agents}

    return actions


def run_episode(
    env: BarPushEnv,
    *,
    seed: int,
    actions: Callable[[BarPushEnv], dict[str, np.ndarray]] = zero_actions,
    before_step: Callable[[BarPushEnv], None] | None = None,
    options: dict | None = None,
) -> dict:
    """One episode: returns the final ``info`` of the first agent plus ``"steps"`` and
    ``"success_once"`` (success at some step: with ``terminate_on_success`` off, ``is_success`` is
    the success at the episode's end and this the one at which the task ends it by default).

    ``actions(env)`` gives every step's actions; ``before_step(env)`` may write forces first.
    """
    env.reset(seed=seed, options=options)
    info, steps, once = {}, 0, False
    while env.agents:
        if before_step is not None:
            before_step(env)
        _, _, _, _, infos = env.step(actions(env))
        info = infos[env.possible_agents[0]]
        once |= bool(info["is_success"])
        steps += 1
    env.data.xfrc_applied[:] = 0.0
    return {**info, "steps": steps, "success_once": once}


# ----------------------------------------------------------------------------------------------
# Fetch arms pushing their ends of the bar
# ----------------------------------------------------------------------------------------------
#: Where a scripted arm pushes: this far in from its end of the bar, metres.
ARM_PUSH_INSET = 0.08
#: Gap kept between the fingers' face and the bar while getting behind it, metres.
ARM_CLEARANCE = 0.03
#: Half-thickness of the closed fingers along the push direction, metres.
FINGER_HALF_THICKNESS = 0.0135
#: Height of the gripper link while pushing (fingertips 4 mm above the table), metres.
ARM_PUSH_HEIGHT = 0.445
#: Height of the gripper link while moving over the bar, metres.
ARM_TRAVEL_HEIGHT = 0.53
#: Largest commanded move per step while pushing, metres (0.3 of the action scale).
ARM_PUSH_STEP = 0.015


def travel_height(robot) -> float:
    """Height of the gripper link while moving to a contact point: over the bar where the arm's
    workspace reaches that high, else as high as it reaches (v1's arms stay below the bar's top)."""
    return min(ARM_TRAVEL_HEIGHT, float(robot._base[2] + robot.workspace_high[2]))


def arm_pusher_action(env: BarPushEnv, index: int, *, stop_distance: float = 0.003) -> np.ndarray:
    """One step of a scripted Fetch pusher for agent ``index`` of a manipulator bar-push env.

    The arm takes the bar end nearer to its base, moves above the bar to a point behind it (on the
    side of its base), goes down, and pushes along the bar's normal, slowing down
    near the goal, until the end is within ``stop_distance`` (m) of the goal end's line or past
    it; then it holds still. Returns the action (base frame, in ``[-1, 1]``).
    """
    from coopskill_envs.robots.fetch import FETCH_ACTION_SCALE, Fetch

    robot = env.robots[index]
    if not isinstance(robot, Fetch):
        raise TypeError(f"agent {robot.name!r} is a {type(robot).__name__}, expected a Fetch arm")
    bar, goal = env.bar_ends(), env.goal_ends()
    end = int(np.argmin(np.linalg.norm(bar - robot.base_pos[:2], axis=1)))
    centre = bar.mean(axis=0)
    inward = (centre - bar[end]) / np.linalg.norm(centre - bar[end])
    normal = np.array([-inward[1], inward[0]])
    # The arm pushes from its own side, away from its base (every goal lies that way); an end
    # past its goal line is held, never pushed back (in the v1 slab an arm cannot reach over the
    # bar, and going round it sweeps the bar off the goal).
    if float((centre - robot.base_pos[:2]) @ normal) < 0.0:
        normal = -normal
    remaining = float((goal[end] - bar[end]) @ normal)
    contact = bar[end] + ARM_PUSH_INSET * inward
    face_offset = env.bar.width / 2.0 + FINGER_HALF_THICKNESS
    gripper = env.data.xpos[robot._gripper_body].copy()
    offset = gripper[:2] - contact
    behind = float(offset @ normal) <= -face_offset + 0.005
    aligned = abs(float(offset @ inward)) <= 0.02
    low = gripper[2] <= ARM_PUSH_HEIGHT + 0.01

    if remaining <= stop_distance:
        target = gripper
    elif behind and aligned and low:
        # Advance along the normal only: following the contact point sideways would drag the bar
        # along its own axis (the fingers hold it by friction).
        step = min(ARM_PUSH_STEP, remaining)
        advance = (step - face_offset) - float(offset @ normal)
        target = np.append(gripper[:2] + advance * normal, ARM_PUSH_HEIGHT)
    elif behind:
        # Already on the far side of the bar from the goal: to the contact point at push height,
        # a straight path that stays behind the bar (lifting in v1's slab would sweep over it).
        target = np.append(contact - normal * (face_offset + ARM_CLEARANCE), ARM_PUSH_HEIGHT)
    elif gripper[2] < travel_height(robot) - 0.01:
        target = np.append(gripper[:2] - 0.02 * normal, travel_height(robot))
    else:
        target = np.append(contact - normal * (face_offset + ARM_CLEARANCE), travel_height(robot))
    delta = robot.target_in_base_frame(target) - robot.target_in_base_frame(gripper)
    return np.clip(delta / FETCH_ACTION_SCALE, -1.0, 1.0)


def arm_pushers(active: Sequence[bool]) -> Callable[[BarPushEnv], dict[str, np.ndarray]]:
    """Actions for every arm: the scripted pusher where ``active[i]``, zero (idle) elsewhere."""

    def actions(env: BarPushEnv) -> dict[str, np.ndarray]:
        return {
            agent: arm_pusher_action(env, i) if active[i] else np.zeros(3)
            for i, agent in enumerate(env.possible_agents)
        }

    return actions
