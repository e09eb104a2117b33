"""The Kinova Jaco arm with its three-finger hand, from dm_control's models, driven through its own
velocity actuators by a resolved-rate Cartesian controller.

This module is the whole robot kind `"jaco"`: the robot (:class:`Jaco`), its single-robot skill env
(:class:`JacoSkillEnv`, registered as `coopskill/JacoSkill-v0`) and :data:`SPEC`.

One source for the model: dm_control's `JacoArm` and `JacoHand` entities
(`dm_control.entities.manipulators.kinova`, the MJCF and meshes of `dm_control/third_party/kinova`).
The hand is attached to the arm's wrist site with PyMJCF (`dm_control.mjcf`, the entities' own
`attach`), and the composed model is handed to `mujoco.MjSpec` and attached to the scene under the
prefix `<name>/`. Masses, meshes, joint armature, damping and friction, the contact parameters and
the actuators are dm_control's: a velocity servo on each joint (gain 500, 36 deg/s and 30.5 N m on
the three large joints, 48 deg/s and 6.8 N m on the three small ones, Kinova's data sheet) and on
each finger (gain 10, 5 rad/s, 1 N m: about 25 N of grip). Nothing here raises a force limit, so
what one arm can lift is what the real arm's torque limits allow.

Every geom gets the collision bits of :func:`coopskill_envs.core.robot.robot_collision_bits` (the
arm touches the table, the task objects and the other robots, never itself).

## Control
`Box(-1, 1, (5,), float32)`:

| index | action | scale |
|---|---|---|
| 0-2 | the grip site's position change over one env step, base frame (x ahead, y left, z up) | 0.015 m |
| 3 | change of the hand's yaw about the vertical | 0.1 rad |
| 4 | finger command: -1 opens, +1 closes | 5 rad/s |

(:data:`JACO_ACTION_SCALE`, :data:`JACO_YAW_SCALE`, :data:`JACO_FINGER_SPEED`.)

The hand always points down. Each env step the target pose is the grip site's current pose plus
the action's change (so a blocked arm does not wind up a target), its position clipped to the
robot's `workspace` box (base frame) and its yaw to `yaw_range`. The six joint velocities that move
the grip site there within one env step are solved by damped least squares on the site's Jacobian
(position and orientation), scaled down together so that none exceeds its actuator's speed limit,
and written as the arm's velocity commands. Each command also carries the joint's gravity and
Coriolis force divided by the servo gain (`qfrc_bias / 500`), so that the servo's force, clipped
to its torque limit, holds the arm's own weight: with the zero action the arm holds its pose;
what it carries sags it until the closed loop (the next action) corrects it.

Why the robots' own actuators and not a mocap weld (as the Fetch arms): a weld holds any load, so
a single arm could lift the whole bar; through the servos' torque limits a load beyond one arm's
strength is physically out of its reach (`coopskill_envs.tasks.two_jaco_bar_moving`).

## Proprioception (11 numbers, base frame)

| index | quantity | unit |
|---|---|---|
| 0-2 | grip site minus base origin | m |
| 3-5 | grip site linear velocity | m/s |
| 6-7 | x and y of the fingers' closing direction (hand down: cos and sin of its yaw from base x) | |
| 8-10 | the three finger joints' angles (0.15 open to 1.35 closed) | rad |

Entries 0-7 from MuJoCo sensors, computed at the start of the last physics substep of an env step
(one substep, 2 ms, behind the integrated state); entries 8-10 from the finger joints' positions.
Every entry is an entry of the state or of the sensors less a constant, so that a task gathers the
robots' proprioception in one go (`Robot.sensing_gather`, for bases facing +x).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from coopskill_envs.arenas import table_arena
from coopskill_envs.core.checks import check_non_negative
from coopskill_envs.core.robot import (
    OBJECT_CONAFFINITY,
    WORLD_COLLISION_BIT,
    Robot,
    SensingGather,
    robot_collision_bits,
)
from coopskill_envs.core.robot_spec import RobotSpec
from coopskill_envs.core.skill_env import SingleRobotSkillEnv

#: Physics timestep, seconds (the table tasks'; dm_control's Jaco tasks use 0.002 s too).
JACO_TIMESTEP = 0.002
#: Physics steps per env step: 0.05 s per env step, 20 Hz.
JACO_FRAME_SKIP = 25
#: Grip-site displacement for an action of 1 along one axis, metres per env step (0.3 m/s asked;
#: the joints' speed limits give about 0.14 m/s at the table, measured forward from the home pose).
JACO_ACTION_SCALE = 0.015
#: Yaw change of the hand for an action of 1, radians per env step.
JACO_YAW_SCALE = 0.1
#: Finger velocity command for a finger action of 1, rad/s (the finger servos' limit).
JACO_FINGER_SPEED = 5.0
JACO_ACTION_DIM = 5
JACO_PROPRIOCEPTION_SIZE = 11
#: Default grip-site workspace, base frame, metres: `(low, high)` corners.
JACO_WORKSPACE = ((0.2, -0.35, 0.015), (0.75, 0.35, 0.45))
#: Grip-site target at reset, base frame, metres.
JACO_HOME = (0.4, 0.0, 0.2)
#: Default range of the hand's yaw from the base x axis, radians.
JACO_YAW_RANGE = (-math.pi, math.pi)
#: Gain of dm_control's arm servos (`jaco_arm._VELOCITY_GAIN`), N m s / rad: the gravity
#: feed-forward divides by it.
_SERVO_GAIN = 500.0
#: Damping of the least-squares solve, in the units of the task-space velocity (m/s, rad/s).
_DAMPING = 0.05
_DAMPED_IDENTITY = _DAMPING**2 * np.eye(6)
#: A joint configuration near the one the controller keeps (elbow up, hand down), where the
#: home pose's inverse kinematics starts.
_IK_SEED = (0.14, 2.43, 4.87, 0.21, -0.82, 1.92)
_IK_ITERATIONS = 200
_ARM_JOINTS = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")
_FINGER_JOINTS = ("jaco_hand/finger_1", "jaco_hand/finger_2", "jaco_hand/finger_3")
_GRIP_SITE = "jaco_hand/gripsite"
#: The grip site pointing down with yaw 0: its z axis (the hand's approach) along world -z, its x
#: axis (the fingers' closing direction) along +x; columns are the site's axes.
_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])

SPEC = RobotSpec(
    kind="jaco",
    skill_env_id="coopskill/JacoSkill-v0",
    skill_env_entry_point="coopskill_envs.robots.jaco:JacoSkillEnv",
    skill_env_max_steps=200,
    coverage_key="box_xy",
    coverage_cell=0.1,
    coverage_label="box x-y",
    primitives={},
)


def _compose_jaco() -> tuple[str, dict[str, bytes]]:
    """dm_control's Jaco arm with its hand attached at the wrist (PyMJCF), as MJCF text and its
    mesh assets."""
    from dm_control.entities.manipulators.kinova import jaco_arm, jaco_hand

    arm, hand = jaco_arm.JacoArm(), jaco_hand.JacoHand()
    arm.attach(hand, arm.wrist_site)
    return arm.mjcf_model.to_xml_string(), arm.mjcf_model.get_assets()


@functools.cache
def _jaco_source() -> tuple[str, dict[str, bytes]]:
    # PyMJCF composition costs ~0.1 s; the text is the same for every robot of a process.
    return _compose_jaco()


def load_jaco_spec() -> mujoco.MjSpec:
    """The composed Jaco, arm and hand, as a fresh `mujoco.MjSpec`, with the grip-site sensors."""
    xml, assets = _jaco_source()
    spec = mujoco.MjSpec.from_string(xml, assets=assets)
    # dm_control's joint-torque sensors feed its own observables; this robot reads the grip site.
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    for name, kind in (("grip_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
                       ("grip_linvel", mujoco.mjtSensor.mjSENS_FRAMELINVEL),
                       ("grip_xaxis", mujoco.mjtSensor.mjSENS_FRAMEXAXIS)):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=_GRIP_SITE)
    return spec


def _yaw_matrix(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _orientation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The rotation vector (small-angle) that turns the frame ``current`` into ``target`` (3x3
    matrices whose columns are the axes): half the sum of the axes' cross products."""
    return 0.5 * (np.cross(current[:, 0], target[:, 0]) + np.cross(current[:, 1], target[:, 1])
                  + np.cross(current[:, 2], target[:, 2]))


def down_orientation_error(frame: np.ndarray, yaw: float) -> list[float]:
    """:func:`_orientation_error` of ``frame`` against the hand pointing down with its fingers
    closing along world ``yaw`` (radians), on Python floats: the same products and sums in the
    same order (so the same numbers), at a tenth of three `numpy.cross` calls' cost per step."""
    c, s = math.cos(yaw), math.sin(yaw)
    f0, f1, f2, f3, f4, f5, f6, f7, f8 = frame.ravel().tolist()
    # The target's axes (columns of Rz(yaw) @ _DOWN): x = (c, s, 0), y = (s, -c, 0), z = (0, 0, -1);
    # the frame's columns: x = (f0, f3, f6), y = (f1, f4, f7), z = (f2, f5, f8).
    xx, xy, xz = f3 * 0.0 - f6 * s, f6 * c - f0 * 0.0, f0 * s - f3 * c
    yx, yy, yz = f4 * 0.0 - f7 * -c, f7 * s - f1 * 0.0, f1 * -c - f4 * s
    zx, zy, zz = f5 * -1.0 - f8 * 0.0, f8 * 0.0 - f2 * -1.0, f2 * 0.0 - f5 * 0.0
    return [0.5 * (xx + yx + zx), 0.5 * (xy + yy + zy), 0.5 * (xz + yz + zz)]


@functools.lru_cache(maxsize=8)
def home_arm_qpos(home: tuple[float, float, float] = JACO_HOME, yaw: float = 0.0) -> tuple[float, ...]:
    """Arm joint angles that put the grip site at ``home`` (base frame, metres), pointing down with
    the fingers closing along ``yaw`` (radians from the base x axis): damped least squares on a model
    of the robot alone, from :data:`_IK_SEED` (elbow up). A ValueError if the pose is out of reach."""
    model = load_jaco_spec().compile()
    data = mujoco.MjData(model)
    site = model.site(_GRIP_SITE).id
    dofs = np.array([model.joint(name).dofadr[0] for name in _ARM_JOINTS])
    qpos = np.array([model.joint(name).qposadr[0] for name in _ARM_JOINTS])
    data.qpos[qpos] = _IK_SEED
    target, orientation = np.asarray(home, dtype=np.float64), _yaw_matrix(yaw) @ _DOWN
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for _ in range(_IK_ITERATIONS):
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        error = np.concatenate((target - data.site_xpos[site],
                                _orientation_error(data.site_xmat[site].reshape(3, 3), orientation)))
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        jacobian = np.vstack((jacp, jacr))[:, dofs]
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-4 * np.eye(6), error)
        data.qpos[qpos] += np.clip(step, -0.2, 0.2)
    if np.abs(error).max() > 1e-6:
        raise ValueError(f"home {tuple(home)} (base frame, m) with yaw {yaw} rad is out of the Jaco's reach "
                         f"(inverse kinematics ended {np.abs(error).max():.3g} off)")
    limited = [(i, model.jnt_range[model.joint(n).id]) for i, n in enumerate(_ARM_JOINTS)
               if model.jnt_limited[model.joint(n).id]]
    for i, (low, high) in limited:
        if not low <= data.qpos[qpos[i]] <= high:
            raise ValueError(f"home {tuple(home)} needs {_ARM_JOINTS[i]} outside its range [{low}, {high}]")
    return tuple(float(v) for v in data.qpos[qpos])


class Jaco(Robot):
    """dm_control's Kinova Jaco arm and three-finger hand as a composable robot (see the module
    docstring for its control and proprioception).

    Args:
        name: agent name and element prefix.
        index: robot index in the scene (selects its collision bit).
        base_pos: x-y(-z) of the base origin, metres.
        base_yaw: heading of the base, radians; the base frame's x axis points that way.
        workspace: `(low, high)` corners of the box, in the base frame, that the grip-site target is
            clipped to, metres.
        home: the grip-site position at reset, base frame, metres; inside ``workspace``.
        yaw_range: `(low, high)` of the hand's yaw target from the base x axis, radians.
        start_finger: finger joint angle at reset, radians (0.15 open to 1.35 closed).
        frame_skip: physics steps per env step of the task: the controller plans each action's
            joint velocities over that time.
    """

    spec = SPEC
    action_size = JACO_ACTION_DIM
    proprioception_size = JACO_PROPRIOCEPTION_SIZE

    def __init__(
        self,
        name: str,
        *,
        index: int,
        base_pos: Sequence[float],
        base_yaw: float = 0.0,
        workspace: tuple[Sequence[float], Sequence[float]] = JACO_WORKSPACE,
        home: Sequence[float] = JACO_HOME,
        yaw_range: tuple[float, float] = JACO_YAW_RANGE,
        start_finger: float = 0.15,
        frame_skip: int = JACO_FRAME_SKIP,
    ) -> None:
        super().__init__(name, index=index, base_pos=base_pos, base_yaw=base_yaw)
        low, high = (np.asarray(corner, dtype=np.float64) for corner in workspace)
        if low.shape != (3,) or high.shape != (3,) or not np.all(low < high):
            raise ValueError(f"{name}: workspace must be two 3-vectors (low, high) with low < high, got "
                             f"{workspace!r}")
        home_array = np.asarray(home, dtype=np.float64)
        if home_array.shape != (3,) or not np.all((low <= home_array) & (home_array <= high)):
            raise ValueError(f"{name}: workspace {workspace!r} must contain the home target {home!r}")
        yaw_low, yaw_high = (float(v) for v in yaw_range)
        if not -math.pi <= yaw_low < yaw_high <= math.pi:
            raise ValueError(f"{name}: yaw_range must be (low, high) within [-pi, pi] with low < high, "
                             f"got {yaw_range!r}")
        if not 0.15 <= start_finger <= 1.35:
            raise ValueError(f"{name}: start_finger must be in [0.15, 1.35] rad, got {start_finger!r}")
        self.workspace_low, self.workspace_high = low, high
        self.yaw_range = (yaw_low, yaw_high)
        self._home = tuple(float(v) for v in home_array)
        self._start_finger = float(start_finger)
        self.frame_skip = int(frame_skip)
        self._to_world = _yaw_matrix(self.base_yaw)
        self._base = np.zeros(3)
        self._base[: len(self.base_pos)] = self.base_pos

    # --- model building -----------------------------------------------------------------------
    def attach(self, scene: mujoco.MjSpec) -> None:
        jaco = load_jaco_spec()
        contype, conaffinity = robot_collision_bits(self.index)
        for geom in jaco.geoms:
            geom.contype, geom.conaffinity = contype, conaffinity
        frame = scene.worldbody.add_frame(pos=self._base, quat=[math.cos(self.base_yaw / 2), 0.0, 0.0,
                                                                 math.sin(self.base_yaw / 2)])
        scene.attach(jaco, prefix=self.prefix, frame=frame)

    def bind(self, model: mujoco.MjModel) -> None:
        p = self.prefix
        self.base_body = model.body(f"{p}b_base").id
        self._grip_site = model.site(f"{p}{_GRIP_SITE}").id
        self.qpos_index = np.array([model.joint(f"{p}{j}").qposadr[0] for j in _ARM_JOINTS])
        self.qvel_index = np.array([model.joint(f"{p}{j}").dofadr[0] for j in _ARM_JOINTS])
        self.finger_qpos_index = np.array([model.joint(f"{p}{j}").qposadr[0] for j in _FINGER_JOINTS])
        self.finger_qvel_index = np.array([model.joint(f"{p}{j}").dofadr[0] for j in _FINGER_JOINTS])
        self._arm_actuators = np.array([model.actuator(f"{p}{j}").id for j in _ARM_JOINTS])
        self._finger_actuators = np.array([model.actuator(f"{p}{j}").id for j in _FINGER_JOINTS])
        # Each joint's speed limit is its servo's control range (dm_control's).
        self._speed_limits = model.actuator_ctrlrange[self._arm_actuators, 1].copy()
        sensors = [model.sensor(f"{p}{name}") for name in ("grip_pos", "grip_linvel", "grip_xaxis")]
        self._sensors = np.concatenate([np.arange(s.adr[0], s.adr[0] + 3) for s in sensors])
        self._grip_pos = slice(int(sensors[0].adr[0]), int(sensors[0].adr[0]) + 3)
        self._dt = model.opt.timestep
        self._home_qpos = np.asarray(home_arm_qpos(self._home))
        self._jacp, self._jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        self._model = model
        self._bound = True

    # --- per-episode --------------------------------------------------------------------------
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        self._require_bound()
        data.qpos[self.qpos_index] = self._home_qpos
        data.qvel[self.qvel_index] = 0.0
        data.qpos[self.finger_qpos_index] = self._start_finger
        data.qvel[self.finger_qvel_index] = 0.0

    # --- per-step -----------------------------------------------------------------------------
    def apply_action(self, data: mujoco.MjData, action: np.ndarray) -> None:
        arm, fingers = self.velocity_commands(data, np.asarray(action, dtype=np.float64))
        data.ctrl[self._arm_actuators] = arm
        data.ctrl[self._finger_actuators] = fingers

    def velocity_commands(self, data: mujoco.MjData, action: np.ndarray) -> tuple[np.ndarray, float]:
        """The arm's six joint-velocity commands (rad/s, with the gravity feed-forward) and the
        fingers' command (rad/s) for ``action``, from the state in ``data`` (see the module
        docstring); ``data`` is not changed."""
        site = self._grip_site
        here = data.site_xpos[site]
        frame = data.site_xmat[site].reshape(3, 3)
        local = (here - self._base) @ self._to_world
        target = np.clip(local + JACO_ACTION_SCALE * action[:3], self.workspace_low, self.workspace_high)
        duration = self._dt * self.frame_skip
        linear = self._to_world @ (target - local) / duration
        yaw = math.atan2(frame[1, 0], frame[0, 0]) - self.base_yaw
        yaw = (yaw + math.pi) % (2.0 * math.pi) - math.pi
        yaw_target = min(max(yaw + JACO_YAW_SCALE * float(action[3]), self.yaw_range[0]), self.yaw_range[1])
        angular = np.array(down_orientation_error(frame, self.base_yaw + yaw_target)) / duration
        mujoco.mj_jacSite(self._model, data, self._jacp, self._jacr, site)
        jacobian = np.vstack((self._jacp[:, self.qvel_index], self._jacr[:, self.qvel_index]))
        twist = np.concatenate((linear, angular))
        speeds = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + _DAMPED_IDENTITY, twist)
        # One factor for all six keeps the grip site's path straight when a joint saturates.
        over = np.max(np.abs(speeds) / self._speed_limits)
        if over > 1.0:
            speeds = speeds / over
        # The servo's force is gain * (command - speed): adding bias / gain makes it hold the arm's
        # weight (its torque limit still clips the total).
        commands = speeds + data.qfrc_bias[self.qvel_index] / _SERVO_GAIN
        return commands, JACO_FINGER_SPEED * float(action[4])

    def proprioception(self, data: mujoco.MjData) -> np.ndarray:
        position, velocity, xaxis = data.sensordata[self._sensors].reshape(3, 3)
        return np.concatenate(((position - self._base) @ self._to_world, velocity @ self._to_world,
                               (xaxis @ self._to_world)[:2], data.qpos[self.finger_qpos_index]))

    @classmethod
    def sensing_gather(cls, robots, model):
        # A base facing +x turns nothing: every entry is a sensor entry or a finger angle less a
        # constant (the base position, or 0). Any other yaw turns them (then None: the reader).
        if any(robot.base_yaw != 0.0 for robot in robots):
            return None
        sensors, zero = model.nq + model.nv, model.nq + model.nv + model.nsensordata
        constants = (0.0, *(v for robot in robots for v in robot._base.tolist()))
        plus, minus = [], []
        for i, robot in enumerate(robots):
            plus.append(np.concatenate((sensors + robot._sensors[:8], robot.finger_qpos_index)))
            minus.append(np.concatenate((zero + 1 + 3 * i + np.arange(3), [zero] * 8)))
        return SensingGather(
            proprioception_plus=np.stack(plus), proprioception_minus=np.stack(minus),
            positions=np.stack([sensors + robot._grip_pos.start + np.arange(2) for robot in robots]),
            constants=constants,
        )

    def position(self, data: mujoco.MjData) -> np.ndarray:
        return data.sensordata[self._grip_pos][:2]

    def grip_position(self, data: mujoco.MjData) -> np.ndarray:
        """World x-y-z of the grip site (between the fingers), metres (a view)."""
        return data.sensordata[self._grip_pos]

    def hand_yaw(self, data: mujoco.MjData) -> float:
        """The fingers' closing direction from the base x axis, radians (world yaw minus base yaw)."""
        frame = data.site_xmat[self._grip_site].reshape(3, 3)
        yaw = math.atan2(frame[1, 0], frame[0, 0]) - self.base_yaw
        return (yaw + math.pi) % (2.0 * math.pi) - math.pi

    def finger_closure(self, data: mujoco.MjData) -> float:
        """Mean finger closure, 0 open to 1 closed."""
        return (float(np.mean(data.qpos[self.finger_qpos_index])) - 0.15) / 1.2

    def info(self, data: mujoco.MjData) -> dict[str, Any]:
        """The grip site's world x-y-z (a copy) and the finger closure (0 open, 1 closed)."""
        return {"grip_pos": self.grip_position(data).copy(), "finger_closure": self.finger_closure(data)}

    def target_in_base_frame(self, world_point: np.ndarray) -> np.ndarray:
        """A world point in this robot's base frame (for scripted controllers), metres."""
        return (np.asarray(world_point, dtype=np.float64) - self._base) @ self._to_world

    def base_to_world(self, base_point: Sequence[float]) -> np.ndarray:
        """A point in this robot's base frame in the world frame, metres (the inverse of
        :meth:`target_in_base_frame`)."""
        return self._base + self._to_world @ np.asarray(base_point, dtype=np.float64)

    def to_base_direction(self, world_vector: np.ndarray) -> np.ndarray:
        """A world-frame vector turned into the base frame."""
        return np.asarray(world_vector, dtype=np.float64) @ self._to_world


#: The skill env's box: half-size, metres, and mass, kg (a small block the hand can hold).
BOX_HALF_SIZE = 0.025
BOX_MASS = 0.3
#: Table extent along the base x axis and across it, metres; the base stands on its top, this far
#: from its near edge.
_TABLE_DEPTH, _TABLE_WIDTH, _BASE_INSET = 0.9, 1.0, 0.12
#: Height of the table top, metres.
JACO_TABLE_TOP = 0.4


class JacoSkillEnv(SingleRobotSkillEnv):
    """One Jaco arm on a table with a box, no task reward: the env its skill primitives would be
    learnt in (none is shipped yet).

    ## Description
    dm_control's Jaco arm and hand (:class:`Jaco`) stand on a table top (`JACO_TABLE_TOP`, 0.4 m),
    the base 0.12 m in from the near edge, facing +x. A 5 cm box of 0.3 kg rests on the table
    ``box_offset`` (base frame) ahead of the home grip point, plus uniform noise of half-width
    ``box_noise`` in x and y. The reward is always 0: skills are learnt from the skill input alone.

    ## Action space
    ``Box(-1, 1, (5,), float32)``: the Jaco's (grip-site step, yaw step, fingers; see
    :mod:`coopskill_envs.robots.jaco`).

    ## Observation space
    ``Box(-inf, inf, (11,), float64)``: exactly ``Jaco.proprioception``, the first 11 entries of an
    arm's observation in the two-Jaco task.

    ## Skill input
    ``skill_input="box"`` (default): the box's x-y in the base frame, metres (object-centric, as the
    Fetch arm's); ``"gripper"``: the grip site's x-y-z in the base frame.

    ## Rewards
    Always 0.0.

    ## Episode end
    Never terminated. Registered as ``coopskill/JacoSkill-v0`` with a 200-step time limit (10 s).
    Truncated at once if the physics becomes unstable (``info["physics_unstable"]``).

    ## Info
    ``skill_input``, ``box_xy`` (world, m; what the coverage metric bins), ``grip_pos`` (world x-y-z),
    ``physics_unstable``.

    ## Arguments
    ``skill_input`` ("box" or "gripper"), ``box_offset`` ((0.05, 0.0) m, base x-y from the home grip
    point), ``box_noise`` (0.05 m), ``render_mode``, ``width``, ``height``.

    ## Version history
    * v0: first release.
    """

    def __init__(
        self,
        *,
        skill_input: str = "box",
        box_offset: Sequence[float] = (0.05, 0.0),
        box_noise: float = 0.05,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        if skill_input not in ("box", "gripper"):
            raise ValueError(f"skill_input must be 'box' or 'gripper', got {skill_input!r}")
        offset = np.asarray(box_offset, dtype=np.float64)
        if offset.shape != (2,) or not np.isfinite(offset).all():
            raise ValueError(f"box_offset must be 2 finite numbers (m), got {box_offset!r}")
        self.skill_input_name = skill_input
        self.box_noise = check_non_negative("box_noise (m)", box_noise)
        base = (0.0, 0.0, JACO_TABLE_TOP)
        self.box_start = np.array([JACO_HOME[0] + offset[0], JACO_HOME[1] + offset[1],
                                   JACO_TABLE_TOP + BOX_HALF_SIZE])
        robot = Jaco("jaco", index=0, base_pos=base)
        scene = table_arena(
            table_center=(_TABLE_DEPTH / 2 - _BASE_INSET, 0.0),
            table_half_size=(_TABLE_DEPTH / 2, _TABLE_WIDTH / 2, JACO_TABLE_TOP / 2),
            view_distance=1.6, timestep=JACO_TIMESTEP,
        )
        body = scene.worldbody.add_body(name="box", pos=self.box_start)
        body.add_freejoint(name="box_joint")
        body.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[BOX_HALF_SIZE] * 3, mass=BOX_MASS,
                      rgba=[0.85, 0.3, 0.2, 1.0], condim=4, friction=[1.0, 0.005, 0.0001],
                      contype=WORLD_COLLISION_BIT, conaffinity=OBJECT_CONAFFINITY)
        super().__init__(robot=robot, scene=scene, skill_input_size=2 if skill_input == "box" else 3,
                         frame_skip=JACO_FRAME_SKIP, render_mode=render_mode, width=width, height=height)

    def _bind_task(self) -> None:
        joint = self.model.joint("box_joint")
        self._box_qpos = slice(int(joint.qposadr[0]), int(joint.qposadr[0]) + 7)
        self._box_qvel = slice(int(joint.dofadr[0]), int(joint.dofadr[0]) + 6)

    def _initialize_episode(self, rng: np.random.Generator) -> None:
        start = self.box_start.copy()
        start[:2] += rng.uniform(-self.box_noise, self.box_noise, 2)
        self.data.qpos[self._box_qpos] = [*start, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[self._box_qvel] = 0.0

    def skill_input(self) -> np.ndarray:
        # The base stands at the world origin facing +x: its frame's x-y is the world's.
        if self.skill_input_name == "box":
            return self.data.qpos[self._box_qpos][:2].copy()
        return self.robot.target_in_base_frame(self.robot.grip_position(self.data))

    def _extra_info(self) -> dict[str, Any]:
        return {"box_xy": self.data.qpos[self._box_qpos][:2].copy(),
                "grip_pos": self.robot.grip_position(self.data).copy()}
