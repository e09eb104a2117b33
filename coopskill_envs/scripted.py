"""Scripted controllers for the bar-push tasks: what the tests and the calibration measure with.

* :func:`ant_gait` and :data:`ANT_PUSH_GAIT`: an open-loop ant gait (one sinusoid per joint), and
  the gait that pushed hardest on a fixed wall in the seeded search of
  :func:`search_push_gait` (``benchmarks/bar_push_calibration.py`` reruns it).
* :func:`push_bar_ends`: external forces at the bar's ends (``xfrc_applied``), each bounded like
  one ant's push, toward that end's goal position; it stands in for ants that push perfectly.
* :func:`arm_pusher_action`: a Fetch arm that moves behind its end of the bar and pushes it toward
  the goal, the scripted pusher of the manipulator task.
* :func:`run_episode`: one episode of a bar-push env under such controllers.
* :class:`PushPlanner`: a planner with simulator access that searches over closed-loop macros
  (:func:`arm_macros`: pushes and presses of the Fetch arms, :class:`ArmPush`) on a scratch copy
  of the env's `MjData`, the robots acting only through ``env.step`` (``benchmarks/bar_planner.py``).
* The ants' planner, :func:`ant_push_planner`: the same search over :class:`AntGaitMacro` (open-loop
  gaits found by :func:`search_sled_gait`, :data:`ANT_SLED_GAIT` and :data:`ANT_LONE_SLED_GAIT`,
  played in 8 directions by the ant's symmetries, :func:`turn_ant_action` and
  :func:`mirror_ant_action`), scored by :class:`AntPushScore`.

None of this is used by the envs themselves.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from coopskill_envs.robots.ant import ANT_ACTION_DIM, Ant
from coopskill_envs.tasks.bar import BarPushEnv

#: One ant's strongest sustained push that we found, N (:data:`ANT_PUSH_GAIT` on the wall); the
#: bound on each external push in the tests and the calibration.
ANT_MAX_PUSH = 6.9

#: Number of parameters of :func:`ant_gait`: frequency, then 8 amplitudes, phases and offsets.
ANT_GAIT_SIZE = 1 + 3 * ANT_ACTION_DIM

#: The strongest sustained push found on a fixed 0.4 m wall without flipping, the best of
#: ``search_push_gait(seed=s)`` for s = 0, 1, 2 (6.6, 6.9, 5.9 N): seed 1, a mean force of 6.9 N
#: over its last 2 s. Frequency (Hz), 8 amplitudes, 8 phases (rad), 8 offsets. The ant's motion
#: is chaotic: these are the search's float64 values in full, rounding them changes the push.
ANT_PUSH_GAIT = np.array([
    4.461790868084335, 0.4810747725040042, 1.1580497420820326,
    -0.3837948497762614, 0.1644309670518721, 2.212597857207093,
    0.0038477267622080147, -0.6242982870611633, 0.13436227277561247,
    -0.8819764158995784, -0.8326541355777035, 2.2275788714147287,
    4.7604445196965095, 1.3747886843650017, -0.15328762482294406,
    -2.133917761861909, -1.5662780306774917, -1.3604918288696204,
    -0.37686373569405973, -0.47878630234600733, -0.5256366430058499,
    0.8033010961054903, 2.066915312022104, -1.8171206168892389,
    0.8225200044690623,
])


#: Two ants' push gait on v1's sled (`two_ant_bar_push_v1`), played by both ants at once: the best
#: of ``search_sled_gait(env, ants=(0, 1), seed=0, iterations=15)`` (the sled moved 0.33 m in 8 s),
#: with ``ANT_SLED_GAIT_TURNS`` quarter turns. Full float64 values, as for `ANT_PUSH_GAIT`.
ANT_SLED_GAIT = np.array([
    5.445898015901839, 0.3501605814588831, 0.7075413466456371, -0.913149495780496,
    -0.05457253750780788, 1.9949808384390721, -0.4915170358462243, -0.8988367044257275,
    -0.21795808086161966, -0.78673826342647, -1.338307973945667, 1.8225859276136913,
    4.892338450458106, 1.2503038726385083, 0.036161833810006816, -2.2715498782330803,
    -0.926567120400616, -0.6668018403042705, -0.42194808763148967, -0.27899396794244546,
    -0.5970245472890037, 1.1794293274748922, 2.4830355576145555, -1.3229105683110751,
    0.9519626584947207,
])
ANT_SLED_GAIT_TURNS = 1
#: A lone ant's push gait on the sled, with the other ant inert: the best of
#: ``search_sled_gait(env, ants=(0,), seed=0, iterations=30)``, twice the two ants' search (the sled
#: moved 0.09 m in 8 s), with ``ANT_LONE_SLED_GAIT_TURNS`` quarter turns.
ANT_LONE_SLED_GAIT = np.array([
    4.147463772160368, 0.44450441916504807, 1.0602434635333369, -0.7096067618272979,
    0.12934636619626994, 1.9914414775377014, -0.30740965247134083, -0.778882774820648,
    0.2865449179221287, -0.8894123440564735, -1.3533537432629534, 2.827765995568798,
    5.045449536200438, 1.5190257238937765, -0.14789992447438471, -2.817507783531344,
    -1.8539952737473768, -1.3848690136746602, -0.6884594005811494, -0.2243350555099487,
    -0.949351478498271, 1.020959774583038, 2.559838998174864, -1.59015910775365,
    0.6767198639718298,
])
ANT_LONE_SLED_GAIT_TURNS = 1


def ant_gait(params: np.ndarray, time: float) -> np.ndarray:
    """Ant action at ``time`` (s): ``clip(A * sin(2 pi f t + phi) + b, -1, 1)`` per joint."""
    f, amp = params[0], params[1:9]
    phase, offset = params[9:17], params[17:25]
    return np.clip(amp * np.sin(2.0 * math.pi * f * time + phase) + offset, -1.0, 1.0)


# ----------------------------------------------------------------------------------------------
# Measuring one ant's push
# ----------------------------------------------------------------------------------------------
def wall_push_scene(wall_height: float, wall_friction: float) -> tuple[mujoco.MjModel, mujoco.MjData, Ant]:
    """One ant facing a fixed wall 1 m ahead (+x), with a sensor of its contact force on the wall."""
    from coopskill_envs.arenas import floor_arena
    from coopskill_envs.tasks.bar import add_contact_sensor

    scene = floor_arena(view_radius=3.0)
    wall = scene.worldbody.add_body(name="bar", pos=[1.1, 0.0, wall_height / 2.0])
    wall.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 2.0, wall_height / 2.0], priority=1,
        friction=[wall_friction, 0.005, 0.0001], contype=1, conaffinity=0x1FF,
    )
    ant = Ant("ant_0", index=0, base_pos=[0.0, 0.0])
    ant.attach(scene)
    add_contact_sensor(scene, "push", "ant_0/torso", history=0)
    model = scene.compile()
    data = mujoco.MjData(model)
    ant.bind(model)
    return model, data, ant


def wall_push_force(
    model: mujoco.MjModel, data: mujoco.MjData, ant: Ant, params: np.ndarray,
    *, duration: float = 4.0, start_x: float = -0.2,
) -> tuple[float, float, bool]:
    """Run one gait against the wall: (mean push over the second half, peak push, flipped)."""
    mujoco.mj_resetData(model, data)
    data.qpos[ant.qpos_index] = model.qpos0[ant.qpos_index]
    data.qpos[ant.qpos_index[0]] = start_x
    steps = round(duration / model.opt.timestep)
    push = np.empty(steps)
    flipped = False
    for k in range(steps):
        data.ctrl[ant.ctrl_index] = ant_gait(params, k * model.opt.timestep)
        mujoco.mj_step(model, data)
        push[k] = data.sensordata[0]
        flipped |= ant.is_flipped(data)
    return float(push[steps // 2:].mean()), float(push.max()), flipped


def search_push_gait(
    *, seed: int, iterations: int = 40, population: int = 32, elite: int = 6,
    wall_height: float = 0.4, wall_friction: float = 0.25,
) -> tuple[np.ndarray, float]:
    """Cross-entropy search for the gait with the largest sustained push on a fixed wall.

    Gaits that flip the ant score nothing. Returns the best gait and its mean push force over the
    last 2 s of a 4 s run, N.
    """
    model, data, ant = wall_push_scene(wall_height, wall_friction)
    rng = np.random.default_rng(seed)
    mean = std = None
    best, best_force = None, -math.inf
    for _ in range(iterations):
        if mean is None:
            candidates = np.column_stack((
                rng.uniform(0.3, 4.0, population), rng.uniform(0, 2, (population, 8)),
                rng.uniform(-math.pi, math.pi, (population, 8)), rng.uniform(-1, 1, (population, 8)),
            ))
        else:
            candidates = mean + std * rng.standard_normal((population, ANT_GAIT_SIZE))
        candidates[:, 0] = np.clip(candidates[:, 0], 0.2, 6.0)
        runs = [wall_push_force(model, data, ant, c) for c in candidates]
        # A gait that flips the ant does not count: the push of a flipped ant is not repeatable.
        forces = np.array([-math.inf if flipped else mean for mean, _, flipped in runs])
        if forces.max() > best_force:
            best_force, best = float(forces.max()), candidates[int(forces.argmax())].copy()
        top = candidates[np.argsort(forces)[-elite:]]
        mean, std = top.mean(axis=0), top.std(axis=0) + 0.05
    return best, best_force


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
_ARM_CLEARANCE = 0.03
#: Half-thickness of the closed fingers along the push direction, metres.
_FINGER_HALF_THICKNESS = 0.0135
#: Height of the gripper link while pushing (fingertips 4 mm above the table), metres.
_ARM_PUSH_HEIGHT = 0.445
#: Height of the gripper link while moving over the bar, metres.
_ARM_TRAVEL_HEIGHT = 0.53
#: Largest commanded move per step while pushing, metres (0.3 of the action scale).
_ARM_PUSH_STEP = 0.015


def _travel_height(robot) -> float:
    """Height of the gripper link while moving to a contact point: over the bar where the arm's
    workspace reaches that high, else as high as it reaches (v1's arms stay below the bar's top)."""
    return min(_ARM_TRAVEL_HEIGHT, float(robot._base[2] + robot.workspace_high[2]))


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
    face_offset = env.bar.width / 2.0 + _FINGER_HALF_THICKNESS
    gripper = env.data.xpos[robot._gripper_body].copy()
    offset = gripper[:2] - contact
    behind = float(offset @ normal) <= -face_offset + 0.005
    aligned = abs(float(offset @ inward)) <= 0.02
    low = gripper[2] <= _ARM_PUSH_HEIGHT + 0.01

    if remaining <= stop_distance:
        target = gripper
    elif behind and aligned and low:
        # Advance along the normal only: following the contact point sideways would drag the bar
        # along its own axis (the fingers hold it by friction).
        step = min(_ARM_PUSH_STEP, remaining)
        advance = (step - face_offset) - float(offset @ normal)
        target = np.append(gripper[:2] + advance * normal, _ARM_PUSH_HEIGHT)
    elif behind:
        # Already on the far side of the bar from the goal: to the contact point at push height,
        # a straight path that stays behind the bar (lifting in v1's slab would sweep over it).
        target = np.append(contact - normal * (face_offset + _ARM_CLEARANCE), _ARM_PUSH_HEIGHT)
    elif gripper[2] < _travel_height(robot) - 0.01:
        target = np.append(gripper[:2] - 0.02 * normal, _travel_height(robot))
    else:
        target = np.append(contact - normal * (face_offset + _ARM_CLEARANCE), _travel_height(robot))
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


# ----------------------------------------------------------------------------------------------
# Planning over pushes on copies of the simulator state
# ----------------------------------------------------------------------------------------------
#: Steps one macro may last at most, env steps (1.6 s on the arm task).
MACRO_STEP_LIMIT = 40
#: Steps an arm may take to get to its contact point before its push is given up, env steps: from
#: anywhere in the workspace it gets there in under 10.
ARM_APPROACH_LIMIT = 15


@dataclass(frozen=True)
class ArmPush:
    """One push of one Fetch arm on the bar, the unit that :class:`PushPlanner` searches over."""

    along: float
    """Contact point's distance from the bar centre along the bar, toward the arm's own end (the
    end nearer its base), metres; negative values lie on the other arm's half."""
    side: int
    """+1: from the bar's side away from the goal, pushing toward it; -1: from the goal side,
    pulling the bar back."""
    distance: float | None
    """Travel of the contact point along the push, metres; ``None``: until the arm's end reaches
    the goal end's line (the scripted pusher's rule, :func:`arm_pusher_action`)."""
    axial: bool = False
    """Push the face of the arm's own end along the bar's axis, toward the other end (``along``
    and ``side`` unused), instead of the bar's side along its normal."""
    press: float | None = None
    """Press down on the bar's top this far across its centre line (toward the push), metres, and
    drag it at full speed, instead of pushing its side (``None``)."""


class _ArmPushRunner:
    """Closed-loop execution of one :class:`ArmPush`: over the bar to behind its contact point,
    down, then along the bar's normal; every step reads the bar's pose anew."""

    def __init__(self, env: BarPushEnv, index: int, push: ArmPush) -> None:
        self.index, self.push = index, push
        self.start: float | None = None
        self.done = False
        self.approach_steps = 0

    def _give_up(self) -> bool:
        """Count one approach step; True (and done) once the contact point is out of reach."""
        self.approach_steps += 1
        self.done = self.approach_steps > ARM_APPROACH_LIMIT
        return self.done

    def _frame(self, env: BarPushEnv):
        robot = env.robots[self.index]
        bar = env.bar_ends()
        own = int(np.argmin(np.linalg.norm(bar - robot.base_pos[:2], axis=1)))
        centre = bar.mean(axis=0)
        toward_end = (bar[own] - centre) / np.linalg.norm(bar[own] - centre)
        normal = np.array([-toward_end[1], toward_end[0]])
        if float((env.goal_pose[:2] - centre) @ normal) < 0.0:
            normal = -normal
        return robot, bar, own, centre, toward_end, normal

    def _geometry(self, env: BarPushEnv, centre, toward_end, toward_goal):
        """(push direction, contact point, the direction across the push, the distance from the
        contact point at which the gripper link's centre touches the bar)."""
        push = self.push
        if push.axial:
            contact = centre + 0.5 * env.bar.length * toward_end
            return -toward_end, contact, toward_goal, _FINGER_HALF_THICKNESS
        normal = push.side * toward_goal
        contact = centre + push.along * toward_end
        return normal, contact, toward_end, env.bar.width / 2.0 + _FINGER_HALF_THICKNESS

    def action(self, env: BarPushEnv) -> np.ndarray:
        from coopskill_envs.robots.fetch import FETCH_ACTION_SCALE

        if self.done:
            return np.zeros(3)
        robot, bar, own, centre, toward_end, toward_goal = self._frame(env)
        push = self.push
        normal, contact, lateral, face_offset = self._geometry(env, centre, toward_end, toward_goal)
        height = _ARM_PUSH_HEIGHT
        gripper = env.data.xpos[robot._gripper_body].copy()
        offset = gripper[:2] - contact
        behind = float(offset @ normal) <= -face_offset + 0.005
        aligned = abs(float(offset @ lateral)) <= 0.02
        low = gripper[2] <= height + 0.01
        progress = float(contact @ normal)
        if self.start is not None:
            if push.distance is None:
                remaining = float((env.goal_ends()[own] - bar[own]) @ normal)
                self.done = remaining <= 0.003
            else:
                remaining = push.distance - (progress - self.start)
                self.done = remaining <= 0.0
            if self.done:
                return np.zeros(3)
            step = min(_ARM_PUSH_STEP, remaining)
            advance = (step - face_offset) - float(offset @ normal)
            target = np.append(gripper[:2] + advance * normal, height)
        elif behind and aligned and low:
            self.start = progress
            return self.action(env)
        elif self._give_up():
            return np.zeros(3)
        elif behind and aligned:
            target = np.append(contact - normal * (face_offset + _ARM_CLEARANCE), height)
        elif gripper[2] < _travel_height(robot) - 0.01:
            # Up, and off the bar on the side the fingers are on: never through it.
            side = offset @ normal if push.axial else offset @ toward_goal
            away = math.copysign(1.0, float(side)) * (normal if push.axial else toward_goal)
            target = np.append(gripper[:2] + 0.02 * away, _travel_height(robot))
        else:
            target = np.append(contact - normal * (face_offset + _ARM_CLEARANCE), _travel_height(robot))
        delta = robot.target_in_base_frame(target) - robot.target_in_base_frame(gripper)
        return np.clip(delta / FETCH_ACTION_SCALE, -1.0, 1.0)


class _ArmPressRunner(_ArmPushRunner):
    """Closed-loop execution of an :class:`ArmPush` with ``press``: over the bar's top at the contact
    point (``press`` metres across the bar's centre line, toward the push), down onto it as far as
    the workspace lets the gripper go, then along the push direction while pressing (dragging,
    tipping or rolling the bar)."""

    def action(self, env: BarPushEnv) -> np.ndarray:
        from coopskill_envs.robots.fetch import FETCH_ACTION_SCALE

        if self.done:
            return np.zeros(3)
        robot, bar, own, centre, toward_end, toward_goal = self._frame(env)
        push = self.push
        normal = push.side * toward_goal
        point = centre + push.along * toward_end + push.press * normal
        gripper = env.data.xpos[robot._gripper_body].copy()
        floor = robot._base[2] + robot.workspace_low[2]
        if self.start is None:
            if self._give_up():
                return np.zeros(3)
            over = np.linalg.norm(gripper[:2] - point) <= 0.01
            if over and gripper[2] <= env.bar_rest_height + env.bar.height + 0.03:
                self.start = 0
            travel = _travel_height(robot)
            target = np.append(point, floor if over else travel)
            if not over and gripper[2] < travel - 0.01:
                target = np.append(gripper[:2], travel)
        else:
            self.start += 1
            self.done = self.start * FETCH_ACTION_SCALE > push.distance + 1e-9
            target = np.append(gripper[:2] + FETCH_ACTION_SCALE * normal, floor)
        delta = robot.target_in_base_frame(target) - robot.target_in_base_frame(gripper)
        return np.clip(delta / FETCH_ACTION_SCALE, -1.0, 1.0)


def arm_push_reachable(env: BarPushEnv, index: int, push: ArmPush, *, margin: float = 0.01) -> bool:
    """Whether the gripper target behind ``push``'s contact point (bar as it is now) lies within
    the arm's workspace in x-y, up to ``margin`` (m): pushes the arm cannot get behind are not
    worth simulating."""
    runner = _ArmPushRunner(env, index, push)
    robot, _, _, centre, toward_end, toward_goal = runner._frame(env)
    normal, contact, _, face = runner._geometry(env, centre, toward_end, toward_goal)
    if push.press is not None:
        face, contact = -_ARM_CLEARANCE - push.press, contact
    point = np.append(contact - (face + _ARM_CLEARANCE) * normal, 0.0)
    local = robot.target_in_base_frame(point)[:2]
    low, high = robot.workspace_low[:2] - margin, robot.workspace_high[:2] + margin
    return bool(np.all((low <= local) & (local <= high)))


class ArmMacro:
    """Every arm's push at once (``None``: that arm holds still, zero action), until all are done."""

    def __init__(self, pushes: Sequence[ArmPush | None]) -> None:
        self.pushes = tuple(pushes)

    def runner(self, env: BarPushEnv):
        runners = [
            None if p is None else (_ArmPushRunner if p.press is None else _ArmPressRunner)(env, i, p)
            for i, p in enumerate(self.pushes)
        ]

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            actions = {
                agent: np.zeros(3) if r is None else r.action(env)
                for agent, r in zip(env.possible_agents, runners)
            }
            return actions, all(r is None or r.done for r in runners)

        return act

    def __repr__(self) -> str:
        return f"ArmMacro({self.pushes})"


def arm_macros(env: BarPushEnv, arms: Sequence[int], *, press: bool = True) -> list[ArmMacro]:
    """The candidate macros of :class:`PushPlanner` for the arms ``arms`` (the others idle).

    One arm: every reachable push among contact points from its end to the other end, from either
    side (pivoting about an end, pulling back from the far side, pushing nearest the centre), of
    several lengths; pushes of its end face along the axis; and, with
    ``press``, presses on the bar's top dragged toward or away from the goal. Both arms: both push
    from the near side at once, each by its own length (0: idle), 0.08 m in from its end (35), or
    one pushes its end face along the axis by 1, 2 or 4 cm while the other holds (6).
    """
    half = env.bar.length / 2.0
    lengths = (0.01, 0.03, 0.06, 0.12, None)
    if len(arms) == 1:
        (arm,) = arms
        alongs = np.round(np.linspace(half - 0.02, -half + 0.02, 9), 4)
        # (Pushes near the bar's top edge, tried on v0, moved it as these do, within 1 %.)
        pushes = [
            ArmPush(float(along), side, distance)
            for along in alongs for side in (1, -1) for distance in lengths
            if not (side < 0 and distance is None)
        ]
        pushes += [ArmPush(half, 1, d, axial=True) for d in lengths[:-1]]
        if press:
            pushes += [
                ArmPush(float(along), side, distance, press=across)
                for along in alongs for side in (1, -1) for distance in (0.05, 0.1, 0.2)
                for across in (0.0, 0.02)
            ]
        macros = []
        for push in pushes:
            if arm_push_reachable(env, arm, push):
                joint = [None] * len(env.robots)
                joint[arm] = push
                macros.append(ArmMacro(joint))
        return macros
    along = half - ARM_PUSH_INSET
    options = [None, *(ArmPush(along, 1, d) for d in lengths)]
    pairs = [ArmMacro(pair) for pair in itertools.product(options, repeat=2) if pair != (None, None)]
    # One arm pushes its end face along the axis, the other holds: the only way to move the bar
    # along its own length, which side pushes do not control.
    axial = [
        ArmMacro([ArmPush(half, 1, d, axial=True) if i == arm else None for i in range(2)])
        for arm in range(2) for d in (0.01, 0.02, 0.04)
    ]
    return pairs + axial


class ScaledMacro:
    """A macro whose every action is multiplied by ``scale``: a robot that answers its commands
    at a fraction of their size (the hierarchy's action scale), for the planners' margin."""

    def __init__(self, macro, scale: float) -> None:
        self.macro, self.scale = macro, scale

    def runner(self, env: BarPushEnv):
        act = self.macro.runner(env)

        def scaled(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            actions, done = act(env)
            return {agent: self.scale * np.asarray(a) for agent, a in actions.items()}, done

        return scaled

    def __repr__(self) -> str:
        return f"ScaledMacro({self.macro!r}, {self.scale})"


class HoldMacro:
    """Every robot holds still (zero action) for ``steps`` env steps: lets a bar that must end at
    rest (``BarPushEnv.rest``) settle on the goal, and keeps it there."""

    def __init__(self, steps: int = 5) -> None:
        self.steps = steps

    def runner(self, env: BarPushEnv):
        count = [0]

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            count[0] += 1
            return zero_actions(env), count[0] > self.steps

        return act

    def __repr__(self) -> str:
        return f"HoldMacro({self.steps})"


@dataclass
class PlanResult:
    """One planned episode."""

    success: bool
    """The task's success at the episode's last step (with termination on, the step it ended)."""
    success_once: bool
    """The task's success at some step (the one at which the task ends the episode by default)."""
    info: dict
    """The first agent's final info."""
    steps: int
    """Env steps of the episode."""
    simulated_steps: int
    """Env steps simulated on the scratch copy while planning."""
    macros: list
    """The macros executed, in order."""


class PushPlanner:
    """Receding-horizon search over macros on a scratch copy of the env's simulator state.

    At each decision it copies the real env's `MjData` into a scratch env of the same task (no
    termination, no truncation), runs every candidate macro there to its end (at most
    :data:`MACRO_STEP_LIMIT` steps and never past the episode's end), scores the outcome by
    ``bar distance / position tolerance + heading error / heading tolerance`` (a success on any
    step wins outright), and with ``beam > 0`` also runs every candidate after each of the
    ``beam`` best, scoring a first macro by the best of its continuations. The chosen macro then
    runs closed-loop on the real env. The robots act only through ``env.step`` actions.

    Args:
        env: the task env to plan for (the real one).
        candidates: ``candidates(env) -> macros``, each with ``runner(env) -> act``, where
            ``act(env) -> (actions, done)``.
        beam: number of first macros whose continuations are searched (0: one macro ahead).
        score: ``score(env, info) -> float`` of a macro's outcome, lower is better, from the
            scratch env and its first agent's info (``None``: the distance and heading score
            above; :class:`AntPushScore` for the ants, whose pushes must first walk to the bar).
    """

    def __init__(
        self, env: BarPushEnv, candidates, *, beam: int = 0,
        score: Callable[[BarPushEnv, dict], float] | None = None,
    ) -> None:
        self.env = env
        self.candidates = candidates
        self.beam = int(beam)
        self.score = score
        kwargs = dict(env._ezpickle_kwargs)
        kwargs.update(terminate_on_success=False, max_cycles=10**9, render_mode=None)
        self.scratch = type(env)(**kwargs)
        self.simulated_steps = 0

    def _copy_into_scratch(self, data: mujoco.MjData, cycle: int, impulse: np.ndarray) -> None:
        s = self.scratch
        mujoco.mj_copyData(s.data, s.model, data)
        s._cycle, s._impulse[:] = cycle, impulse
        s._warning_counts = s._instability_warning_count()
        s.agents = list(s.possible_agents)

    def _simulate(self, macro, steps_left: int) -> tuple[float, int]:
        """Run ``macro`` on the scratch env from its state; (score, steps), -inf on a success."""
        s = self.scratch
        act = macro.runner(s)
        info, steps = None, 0
        while steps < min(MACRO_STEP_LIMIT, steps_left):
            actions, done = act(s)
            if done:
                break
            *_, infos = s.step(actions)
            info = infos[s.possible_agents[0]]
            steps += 1
            self.simulated_steps += 1
            if info["is_success"]:
                return -math.inf, steps
            if info["physics_unstable"]:
                return math.inf, steps
        if info is None:
            return math.inf, steps
        return self._score(info), steps

    def _score(self, info: dict) -> float:
        if self.score is not None:
            return self.score(self.scratch, info)
        return (info["bar_distance"] / self.env.position_tolerance
                + info["heading_error"] / self.env.heading_tolerance)

    def choose(self):
        """The macro to run next from the real env's state (``None``: no candidate)."""
        env = self.env
        steps_left = env.max_cycles - env._cycle
        macros = list(self.candidates(env))
        if getattr(env, "rest", None) is not None:
            # First: a bar at rest on the goal is then kept there at the cost of one step.
            macros.insert(0, HoldMacro())
        state = (mujoco.MjData(env.model), env._cycle, env._impulse.copy())
        mujoco.mj_copyData(state[0], env.model, env.data)
        first = []
        for macro in macros:
            self._copy_into_scratch(*state)
            score, steps = self._simulate(macro, steps_left)
            if score == -math.inf:
                return macro
            after = None
            if self.beam and steps:
                after = (mujoco.MjData(env.model), self.scratch._cycle, self.scratch._impulse.copy())
                mujoco.mj_copyData(after[0], env.model, self.scratch.data)
            first.append((score, steps, macro, after))
        if not first:
            return None
        first.sort(key=lambda item: item[0])
        best_score, best = first[0][0], first[0][2]
        for _, steps, macro, after in first[: self.beam]:
            if after is None or steps_left - steps <= 0:
                continue
            self._copy_into_scratch(*after)
            for follow in self.candidates(self.scratch):
                self._copy_into_scratch(*after)
                value, _ = self._simulate(follow, steps_left - steps)
                if value < best_score:
                    best_score, best = value, macro
        return best

    def run_episode(self, *, seed: int) -> PlanResult:
        env = self.env
        env.reset(seed=seed)
        self.scratch.reset(options={"bar": env.bar_pose(), "goal": env.goal_pose})
        self.simulated_steps = 0
        info, steps, executed, once = {}, 0, [], False
        while env.agents:
            macro = self.choose()
            if macro is None:
                break
            executed.append(macro)
            act = macro.runner(env)
            moved = 0
            while env.agents and moved < MACRO_STEP_LIMIT:
                actions, done = act(env)
                if done:
                    break
                *_, infos = env.step(actions)
                info = infos[env.possible_agents[0]]
                once |= bool(info["is_success"])
                steps += 1
                moved += 1
            if not moved:  # the chosen macro does nothing from here: hold still to the end
                while env.agents:
                    *_, infos = env.step(zero_actions(env))
                    info = infos[env.possible_agents[0]]
                    steps += 1
        return PlanResult(
            success=bool(info.get("is_success", False)), success_once=once, info=info, steps=steps,
            simulated_steps=self.simulated_steps, macros=executed,
        )


# ----------------------------------------------------------------------------------------------
# Ants pushing the bar through their own actuators
# ----------------------------------------------------------------------------------------------
#: Where each actuator's leg sits in the ant's action (Gymnasium's order: hip_4, ankle_4, hip_1,
#: ankle_1, ..., hip_3, ankle_3): the hip's index of legs 1-4, which stand at 45, 135, 225, 315 deg.
_ANT_HIP_INDEX = {1: 2, 2: 4, 3: 6, 4: 0}
#: The sign that an ankle command takes when it moves from leg i to leg i + 1 in a quarter turn:
#: the ankle axes alternate between (-1, 1, 0) and (1, 1, 0), so a quarter turn of leg 1's axis is
#: minus leg 2's, and of leg 2's is leg 3's.
_ANT_ANKLE_TURN_SIGN = {1: -1.0, 2: 1.0, 3: -1.0, 4: 1.0}


def turn_ant_action(action: np.ndarray, quarter_turns: int) -> np.ndarray:
    """The action that makes the ant do what ``action`` does, turned by ``quarter_turns`` x 90 deg
    about its vertical axis (counter-clockwise): each leg's commands go to the next leg round.

    The ant is symmetric under quarter turns (its legs are the same leg turned by 90 deg), so a gait
    that walks or pushes along one direction of the torso walks along any of four with this.
    """
    action = np.asarray(action, dtype=np.float64)
    for _ in range(quarter_turns % 4):
        turned = np.empty_like(action)
        for leg in (1, 2, 3, 4):
            source, target = _ANT_HIP_INDEX[leg], _ANT_HIP_INDEX[leg % 4 + 1]
            turned[target] = action[source]
            turned[target + 1] = _ANT_ANKLE_TURN_SIGN[leg] * action[source + 1]
        action = turned
    return action


def gait_action(gait: tuple[np.ndarray, int, bool], time: float) -> np.ndarray:
    """The action at ``time`` (s) of ``(params, quarter_turns, mirrored)``: :func:`ant_gait`,
    mirrored if ``mirrored``, then turned by ``quarter_turns``."""
    params, turns, mirrored = gait
    action = ant_gait(params, time)
    return turn_ant_action(mirror_ant_action(action) if mirrored else action, turns)


def mirror_ant_action(action: np.ndarray) -> np.ndarray:
    """The action that makes the ant do the mirror image of what ``action`` does, mirrored in the
    vertical plane through legs 1 and 3 (the torso's 45 deg diagonal): every hip turns the other
    way, legs 2 and 4 swap their commands, and an ankle keeps its lift (legs 2 and 4's ankle axes
    are mirror images with opposite signs). A gait that walks turning left then walks turning
    right at the same pace, which is how :class:`AntSteering` steers.
    """
    action = np.asarray(action, dtype=np.float64)
    mirrored = np.empty_like(action)
    for leg, image in ((1, 1), (2, 4), (3, 3), (4, 2)):
        source, target = _ANT_HIP_INDEX[leg], _ANT_HIP_INDEX[image]
        mirrored[target] = -action[source]
        mirrored[target + 1] = action[source + 1] if leg == image else -action[source + 1]
    return mirrored


class AntGaitMacro:
    """Every ant plays a gait for ``steps`` env steps: ``(params, quarter_turns, mirrored)`` per ant
    (the gait of :func:`ant_gait`, mirrored by :func:`mirror_ant_action` if ``mirrored``, then
    turned by :func:`turn_ant_action`), or ``None`` (inert, zero action).
    The gait's clock is the episode's (``env._cycle`` times the step), so that a macro continues the
    stride of the one before it."""

    def __init__(self, gaits: Sequence[tuple[np.ndarray, int, bool] | None], steps: int) -> None:
        self.gaits, self.steps = tuple(gaits), int(steps)

    def runner(self, env: BarPushEnv):
        count = [0]
        idle = np.zeros(ANT_ACTION_DIM)

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            if count[0] >= self.steps:
                return {}, True
            count[0] += 1
            return {
                agent: idle if gait is None else gait_action(gait, env._cycle * env.dt)
                for agent, gait in zip(env.possible_agents, self.gaits)
            }, False

        return act

    def __repr__(self) -> str:
        return f"AntGaitMacro({[None if g is None else g[1:] for g in self.gaits]}, {self.steps})"


def steered_gait(params: np.ndarray, hip_offset: float) -> np.ndarray:
    """``params`` (an :func:`ant_gait`) with ``hip_offset`` added to every hip's offset: a torque
    bias of all four hips the same way, which turns the walking ant (positive: clockwise)."""
    steered = np.array(params, dtype=np.float64)
    steered[17 + np.array(sorted(_ANT_HIP_INDEX.values()))] += hip_offset
    return steered


def ant_gait_macros(
    env: BarPushEnv, ants: Sequence[int], gaits: Sequence[tuple[np.ndarray, int, bool]], *,
    steps: int = 10,
) -> list[AntGaitMacro]:
    """Every combination, over the ants ``ants`` (the others inert), of the ``(params,
    quarter_turns, mirrored)`` gaits in ``gaits``, held ``steps`` env steps:
    ``len(gaits)**len(ants)`` macros."""
    options = [list(gaits) if i in ants else [None] for i in range(len(env.robots))]
    return [AntGaitMacro(combo, steps) for combo in itertools.product(*options)]


@dataclass(frozen=True)
class AntPushScore:
    """The score of an ant macro's outcome for :class:`PushPlanner` (lower is better): the bar's
    distance to its goal over ``position_tolerance``, plus ``approach`` times each pushing ant's
    distance from the spot behind the bar (on its side away from the goal) from which it pushes,
    plus ``flip_penalty`` for a flipped ant. The bar's distance alone cannot tell an ant walking to
    the bar from one walking away; the spot can.

    ``spots[i]`` is ant ``i``'s spot along the bar, as a fraction of the half-length from the
    centre (-1: the local -x end, 0: the centre, +1: the +x end), or ``None`` for an inert ant.
    ``walk_period`` (env steps; 0: never) alternates every active spot between ``s`` and ``-s`` in
    periods of that length: a lone ant walking the bar by its two ends in turn.
    """

    spots: tuple[float | None, ...]
    """Each ant's pushing spot along the bar (fraction of the half-length), ``None``: inert."""
    standoff: float = 0.55
    """Distance of a pushing ant's torso from the bar's centre line, metres (half the bar's depth
    plus the torso's reach to the bar's face)."""
    approach: float = 1.0
    """Weight of the distance to the spot, per metre."""
    flip_penalty: float = 100.0
    """Added for each flipped ant."""
    walk_period: int = 0
    """Env steps after which every spot switches to the other end (0: fixed spots)."""

    def spot_points(self, env: BarPushEnv) -> list[np.ndarray | None]:
        """World x-y of every ant's spot now (``None`` for inert ants)."""
        bar = env.bar_ends()
        centre = bar.mean(axis=0)
        axis = (bar[1] - bar[0]) / np.linalg.norm(bar[1] - bar[0])
        normal = np.array([-axis[1], axis[0]])
        if float((env.goal_pose[:2] - centre) @ normal) < 0.0:
            normal = -normal
        flip = -1.0 if self.walk_period and (env._cycle // self.walk_period) % 2 else 1.0
        half = 0.5 * env.bar.length
        return [
            None if s is None else centre + flip * s * half * axis - self.standoff * normal
            for s in self.spots
        ]

    def __call__(self, env: BarPushEnv, info: dict) -> float:
        score = info["bar_distance"] / env.position_tolerance
        for robot, spot in zip(env.robots, self.spot_points(env)):
            if spot is None:
                continue
            score += self.approach * float(np.linalg.norm(robot.position(env.data) - spot))
            if robot.is_flipped(env.data):
                score += self.flip_penalty
        return score


def sled_gaits(
    gaits: Sequence[np.ndarray], *, hip_offsets: Sequence[float] = (0.0,)
) -> list[tuple[np.ndarray, int, bool]]:
    """Every ``(params, quarter_turns, mirrored)`` that :class:`AntGaitMacro` takes from the gaits
    ``gaits``: each steered by each of ``hip_offsets`` (:func:`steered_gait`), as it is and mirrored,
    in each of the 4 quarter turns (``8 len(gaits) len(hip_offsets)``): the ant's 8 ways to walk
    a gait, about 45 deg apart, for a planner to steer by."""
    return [
        (steered_gait(params, offset), turns, mirrored)
        for params in gaits for offset in hip_offsets for mirrored in (False, True) for turns in range(4)
    ]


def ant_push_planner(
    env: BarPushEnv, ants: Sequence[int], *, gaits: Sequence[np.ndarray] | None = None,
    hip_offsets: Sequence[float] = (0.0,), beam: int | None = None,
    spots: Sequence[float | None] | None = None, walk_period: int = 0, steps: int = MACRO_STEP_LIMIT,
    approach: float = 0.3,
) -> PushPlanner:
    """The low-level ant planner of ``benchmarks/bar_planner.py``: :class:`PushPlanner` over
    :class:`AntGaitMacro` of ``steps`` env steps, every combination of :func:`sled_gaits` over the
    ants ``ants`` (the others inert), scored by :class:`AntPushScore`.

    Defaults: two ants play :data:`ANT_SLED_GAIT`, each pushing 0.4 of the half-length in from
    the centre on its own half (``spots`` (-0.4, 0.4)), one macro ahead (64 macros per choice);
    a lone ant gets both searched gaits (:data:`ANT_LONE_SLED_GAIT` and :data:`ANT_SLED_GAIT`),
    each also steered by a hip offset of 0.4, pushes at the centre, and ``beam`` 1 (32 macros and
    the best one's 32 continuations per choice, the two ants' 64 or more).
    """
    ants = list(ants)
    lone = len(ants) == 1
    if gaits is None:
        gaits = [ANT_LONE_SLED_GAIT, ANT_SLED_GAIT] if lone else [ANT_SLED_GAIT]
        hip_offsets = (0.0, 0.4) if lone else hip_offsets
    if beam is None:
        beam = 1 if lone else 0
    if spots is None:
        spots = [0.0 if lone else (-0.4, 0.4)[i] for i in range(len(env.robots))]
    spots = tuple(s if i in ants else None for i, s in enumerate(spots))
    options = sled_gaits(gaits, hip_offsets=hip_offsets)
    score = AntPushScore(spots, approach=approach, walk_period=walk_period)
    return PushPlanner(
        env, lambda e: ant_gait_macros(e, ants, options, steps=steps), beam=beam, score=score
    )


def search_sled_gait(
    env: BarPushEnv, *, ants: Sequence[int], seed: int, iterations: int, population: int = 16,
    elite: int = 4, steps: int = 160, episodes: Sequence[int] = (100, 101),
) -> tuple[np.ndarray, int, float]:
    """Cross-entropy search for the open-loop gait that, played by the ants ``ants`` at once (the
    others inert) from the task's start, moves the bar furthest along +y in ``steps`` env steps.

    ``env`` is the task with ``terminate_on_success=False``. The search starts from
    :data:`ANT_PUSH_GAIT` in the best of its 4 quarter turns and keeps that turn. A gait that
    flips a pushing ant scores -1 m. Returns the best gait, its quarter turns and its mean push
    (m, over the seeded episodes ``episodes``).
    """
    ants = list(ants)
    idle = np.zeros(ANT_ACTION_DIM)

    def push(params: np.ndarray, turns: int) -> float:
        moved = []
        for episode in episodes:
            env.reset(seed=episode)
            start = env.bar_pose()[1]
            for k in range(steps):
                action = turn_ant_action(ant_gait(params, k * env.dt), turns)
                *_, infos = env.step({
                    agent: action if i in ants else idle for i, agent in enumerate(env.possible_agents)
                })
            flipped = any(infos[env.possible_agents[i]]["flipped"] for i in ants)
            moved.append(-1.0 if flipped else float(env.bar_pose()[1] - start))
        return float(np.mean(moved))

    rng = np.random.default_rng(seed)
    starts = [push(ANT_PUSH_GAIT, k) for k in range(4)]
    turns = int(np.argmax(starts))
    mean, std = ANT_PUSH_GAIT.copy(), np.full(ANT_GAIT_SIZE, 0.3)
    std[0] = 0.5
    best, best_push = ANT_PUSH_GAIT.copy(), starts[turns]
    for _ in range(iterations):
        candidates = mean + std * rng.standard_normal((population, ANT_GAIT_SIZE))
        candidates[:, 0] = np.clip(candidates[:, 0], 0.2, 6.0)
        pushes = np.array([push(c, turns) for c in candidates])
        if pushes.max() > best_push:
            best_push, best = float(pushes.max()), candidates[int(pushes.argmax())].copy()
        top = candidates[np.argsort(pushes)[-elite:]]
        mean, std = top.mean(axis=0), top.std(axis=0) + 0.03
    return best, turns, best_push
