"""The quadruped ant, taken from Gymnasium's bundled ``ant.xml`` (the model of ``Ant-v5``).

This module is the whole robot kind ``"ant"``: the robot (:class:`Ant`), its single-robot skill
env (:class:`AntSkillEnv`, whose docstring is its card, registered as ``coopskill/AntSkill-v0``)
and :data:`SPEC`, which names both for the layers above.

One source for the model: the file is read from the installed Gymnasium package and attached
with `mujoco.MjSpec`; its floor and light are dropped (the arena brings its own) and its collision
bits are set per robot (see :func:`coopskill_envs.core.robot.robot_collision_bits`). Masses,
gears (150), joint ranges, damping and armature are Gymnasium's.

Proprioception (27 numbers, the layout of ``Ant-v5`` with ``exclude_current_positions_from_observation``
and without contact forces):

===== ======================================================= =========
index  quantity                                                unit
===== ======================================================= =========
0      torso height z                                          m
1-4    torso orientation quaternion (w, x, y, z), world frame
5-12   hip and ankle angles, legs 1..4 (hip_1, ankle_1, ...)   rad
13-15  torso linear velocity (x, y, z), world frame            m/s
16-18  torso angular velocity, local frame                     rad/s
19-26  hip and ankle angular velocities                        rad/s
===== ======================================================= =========

The torso's x-y position is left out on purpose: a skill learnt by one ant then acts the same
wherever the ant stands, which is what lets a primitive trained alone act inside a two-ant task.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from typing import Any, ClassVar

import mujoco
import numpy as np

from coopskill_envs.arenas import floor_arena
from coopskill_envs.core.checks import (
    check_finite,
    check_non_negative,
    check_positive,
    check_positive_int,
    check_range,
)
from coopskill_envs.core.robot import (
    OBJECT_CONAFFINITY,
    WORLD_COLLISION_BIT,
    Robot,
    SensingGather,
    robot_collision_bits,
)
from coopskill_envs.core.robot_spec import START_HEADING_FRAME, WORLD_FRAME, RobotSpec, check_frame
from coopskill_envs.core.skill_env import SingleRobotSkillEnv
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE, object_boxes, object_features

ANT_XML = resources.files("gymnasium.envs.mujoco") / "assets" / "ant.xml"
ANT_ACTION_DIM = 8
ANT_PROPRIOCEPTION_SIZE = 27
#: Torso height above its feet in the model's rest pose, metres.
ANT_TORSO_HEIGHT = 0.75
#: Furthest reach of a leg tip from the torso centre in the rest pose, metres (hip + thigh + shin).
ANT_LEG_REACH = float(np.hypot(0.8, 0.8))
#: Where the world-frame quantities sit in an ant's observation (the table above; the object's
#: features of `coopskill_envs.robots.object_features` follow the 27 numbers).
_QUATERNION = slice(1, 5)
_LINEAR_VELOCITY_XY = (13, 14)
_OBJECT_OFFSET_XY = (ANT_PROPRIOCEPTION_SIZE, ANT_PROPRIOCEPTION_SIZE + 1)
_OBJECT_VELOCITY_XY = (ANT_PROPRIOCEPTION_SIZE + 3, ANT_PROPRIOCEPTION_SIZE + 4)


def yaw_of_quaternion(quaternion: np.ndarray) -> np.ndarray:
    """The yaw about the world's vertical, radians in (-pi, pi], of quaternions ``(..., 4)`` (w, x,
    y, z), normalised or not (the heading of the body's x axis projected on the floor)."""
    w, x, y, z = np.moveaxis(np.asarray(quaternion, dtype=np.float64), -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def turn_about_vertical(quaternion: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """``quaternion`` ``(..., 4)`` (w, x, y, z) turned by ``angle`` (radians, broadcast) about the
    world's vertical: the product q_z(angle) q, a new array."""
    q = np.asarray(quaternion, dtype=np.float64)
    c, s = np.cos(np.asarray(angle) / 2.0), np.sin(np.asarray(angle) / 2.0)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack((c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w), axis=-1)


def planar_rotation(angle: float) -> np.ndarray:
    """The ``(2, 2)`` matrix that turns x-y vectors by ``angle`` radians (counter-clockwise)."""
    cos, sin = np.cos(angle), np.sin(angle)
    return np.array([[cos, -sin], [sin, cos]])


def _turn_xy(array: np.ndarray, columns: tuple[int, int], cos: np.ndarray, sin: np.ndarray) -> None:
    """Turn the x-y pair in ``columns`` of every row of ``array`` by the angle of (cos, sin), in place."""
    x, y = array[:, columns[0]].copy(), array[:, columns[1]].copy()
    array[:, columns[0]] = cos * x - sin * y
    array[:, columns[1]] = sin * x + cos * y


SPEC = RobotSpec(
    kind="ant",
    skill_env_id="coopskill/AntSkill-v0",
    skill_env_entry_point="coopskill_envs.robots.ant:AntSkillEnv",
    skill_env_max_steps=200,
    # METRA's "policy state coverage": unique 1 m x 1 m cells of the torso's x-y.
    coverage_key="torso_xy",
    coverage_cell=1.0,
    coverage_label="torso x-y",
    primitives={"metra": "ant.pt", "diayn": "ant_diayn.pt"},
    flip_key="flipped",
    # Measured with the shipped ant, skills switched every 10 steps, 48 rollouts of 500 steps
    # (experiments/skill_flips.py): at full scale the ant fell on its back in 21 rollouts, at 0.6
    # in none, while a skill still moves it 0.51 m instead of 0.63 m (see baselines.envs.hierarchy).
    action_scale=0.6,
    object_observation=True,
    skill_env_options=("start_heading", "start_heading_range", "frame", "object_bearing_range",
                       "object_friction", "object_mass", "object_distance"),
    heading_frame=True,
    # With observe_object the skill env holds a sled, and coverage counts the 0.5 m cells of its
    # travel from its start (a start drawn at a random bearing), on cells centred on the start.
    object_coverage_key="object_xy",
    object_coverage_from_start=True,
    object_coverage_cell=0.5,
)


def _load_ant_spec() -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(ANT_XML))
    spec.delete(spec.geom("floor"))
    for light in list(spec.lights):
        spec.delete(light)
    return spec


class Ant(Robot):
    """Gymnasium's ant as a composable robot.

    Args:
        name: agent name and element prefix.
        index: robot index in the scene (selects its collision bit).
        base_pos: x-y(-z) position of the torso's spawn point on the floor, metres.
        base_yaw: initial heading, radians.
        reset_noise_scale: half-width of the uniform noise added to the joint angles and the
            scale of the Gaussian noise on the velocities at reset (``Ant-v5``'s default 0.1).
    """

    spec = SPEC
    action_size = ANT_ACTION_DIM
    proprioception_size = ANT_PROPRIOCEPTION_SIZE

    def __init__(
        self,
        name: str,
        *,
        index: int,
        base_pos: Sequence[float],
        base_yaw: float = 0.0,
        reset_noise_scale: float = 0.1,
    ) -> None:
        super().__init__(name, index=index, base_pos=base_pos, base_yaw=base_yaw)
        if not np.isfinite(reset_noise_scale) or reset_noise_scale < 0:
            raise ValueError(f"reset_noise_scale must be finite and >= 0, got {reset_noise_scale}")
        self.reset_noise_scale = float(reset_noise_scale)

    def attach(self, scene: mujoco.MjSpec) -> None:
        ant = _load_ant_spec()
        contype, conaffinity = robot_collision_bits(self.index)
        for geom in ant.geoms:
            geom.contype = contype
            geom.conaffinity = conaffinity
        pos = np.zeros(3)
        pos[: len(self.base_pos)] = self.base_pos
        frame = scene.worldbody.add_frame(
            pos=pos, quat=[np.cos(self.base_yaw / 2), 0.0, 0.0, np.sin(self.base_yaw / 2)]
        )
        frame.attach_body(ant.body("torso"), self.prefix, "")

    def bind(self, model: mujoco.MjModel) -> None:
        root = model.joint(f"{self.prefix}root")
        self.torso_body = model.body(f"{self.prefix}torso").id
        qpos_start, qvel_start = int(root.qposadr[0]), int(root.dofadr[0])
        # The ant's joints are consecutive in the compiled model: a free joint then 8 hinges.
        self.qpos_index = np.arange(qpos_start, qpos_start + 15)
        self.qvel_index = np.arange(qvel_start, qvel_start + 14)
        actuators = [
            i for i in range(model.nu)
            if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
            and model.jnt_bodyid[model.actuator_trnid[i, 0]] in self._subtree(model)
        ]
        if len(actuators) != ANT_ACTION_DIM:
            raise RuntimeError(f"{self.name}: found {len(actuators)} actuators, expected 8")
        self.ctrl_index = np.asarray(actuators)
        self._xy_slice = slice(qpos_start, qpos_start + 2)
        self._xy_index = np.arange(qpos_start, qpos_start + 2)  # the same, for the batched reads
        self._own_reader = type(self).proprioception_reader([self])
        self._bound = True

    def _subtree(self, model: mujoco.MjModel) -> set[int]:
        return {b for b in range(model.nbody) if model.body_rootid[b] == self.torso_body}

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        self._require_bound()
        s = self.reset_noise_scale
        data.qpos[self.qpos_index] = model.qpos0[self.qpos_index] + rng.uniform(-s, s, 15)
        data.qvel[self.qvel_index] = s * rng.standard_normal(14)

    @classmethod
    def action_writer(cls, robots):
        index = np.concatenate([robot.ctrl_index for robot in robots])
        if np.array_equal(index, np.arange(index[0], index[0] + len(index))):
            index = slice(int(index[0]), int(index[0]) + len(index))  # cheaper to assign through

        def write(data: mujoco.MjData, actions: np.ndarray) -> None:
            data.ctrl[index] = actions.ravel()

        return write

    def apply_action(self, data: mujoco.MjData, action: np.ndarray) -> None:
        data.ctrl[self.ctrl_index] = action

    def proprioception(self, data: mujoco.MjData) -> np.ndarray:
        return self._own_reader(data)[0]  # the batched gather with a batch of one: one layout

    @classmethod
    def proprioception_reader(cls, robots):
        qpos_index = np.stack([robot.qpos_index[2:] for robot in robots])
        qvel_index = np.stack([robot.qvel_index for robot in robots])
        return lambda data: np.concatenate((data.qpos[qpos_index], data.qvel[qvel_index]), axis=1)

    @classmethod
    def sensing_gather(cls, robots, model):
        # The layout of proprioception_reader: qpos after the torso's x-y, then qvel; nothing to
        # subtract (the zero constant after sensordata).
        zero = model.nq + model.nv + model.nsensordata
        plus = np.stack([np.concatenate((r.qpos_index[2:], model.nq + r.qvel_index)) for r in robots])
        positions = np.stack([r._xy_index for r in robots])
        return SensingGather(plus, np.full_like(plus, zero), positions, (0.0,))

    @classmethod
    def position_reader(cls, robots):
        index = np.concatenate([r._xy_index for r in robots])
        return lambda data: data.qpos[index].tolist()

    def info(self, data: mujoco.MjData) -> dict[str, Any]:
        """Whether the ant is on its back (`is_flipped`) and its torso's x-y (a copy)."""
        return {"flipped": self.is_flipped(data), "torso_xy": self.position(data).copy()}

    @classmethod
    def info_reader(cls, robots):
        # Two reads for all ants: each torso's up-axis z (element 8 of its row of the row-major
        # xmat, as in is_flipped) and every torso x-y, whose rows are the new arrays of the infos.
        up_z = np.array([9 * robot.torso_body + 8 for robot in robots])
        xy = np.stack([r._xy_index for r in robots])

        def read(data: mujoco.MjData) -> list[dict[str, Any]]:
            flat_xmat = data.xmat.reshape(-1)  # a view: MjData's arrays are contiguous
            return [
                {"flipped": z < 0.0, "torso_xy": torso_xy}
                for z, torso_xy in zip(flat_xmat[up_z].tolist(), data.qpos[xy])
            ]

        return read

    def position(self, data: mujoco.MjData) -> np.ndarray:
        # The free joint sits at the torso origin, so qpos is the torso position after the step
        # (data.xpos would lag by one substep: mj_step computes kinematics before integrating).
        return data.qpos[self._xy_slice]

    def object_reference_point(self, data: mujoco.MjData) -> np.ndarray:
        return data.xpos[self.torso_body]

    def to_observation_frame(self, world_vector: np.ndarray) -> np.ndarray:
        return np.array(world_vector, dtype=np.float64)  # the proprioception is in the world frame

    def linear_velocity(self, data: mujoco.MjData) -> np.ndarray:
        """Torso x-y velocity in the world frame, m/s (a view)."""
        return data.qvel[self.qvel_index[:2]]

    def heading(self, data: mujoco.MjData) -> float:
        """The torso's yaw, radians in (-pi, pi] (0: facing +x), from its free joint's quaternion."""
        return float(yaw_of_quaternion(data.qpos[self.qpos_index[3:7]]))

    @classmethod
    def to_heading_frame(cls, observations: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """Ant observations ``(n, 27)`` or, with the object's features, ``(n, 33)``, seen from a
        frame turned by ``headings`` ``(n,)`` about the vertical, a new array: the torso
        quaternion turned by minus the heading, the x-y of the torso's linear velocity and of the
        object's offset and velocity rotated into that frame. The rest is frame-free already
        (height, joint angles and speeds, the angular velocity in the torso's own frame). With
        each row's heading at the start of a skill, a skill then acts the same whichever way the
        ant faced when it began: the floor is the same in every direction."""
        out = np.array(observations, dtype=np.float64, ndmin=2)
        sizes = (ANT_PROPRIOCEPTION_SIZE, ANT_PROPRIOCEPTION_SIZE + OBJECT_FEATURES_SIZE)
        if out.ndim != 2 or out.shape[1] not in sizes:
            raise ValueError(f"ant observations have shape {out.shape}, expected (n, {sizes[0]}) or "
                             f"(n, {sizes[1]})")
        turn = -np.asarray(headings, dtype=np.float64).reshape(-1)
        out[:, _QUATERNION] = turn_about_vertical(out[:, _QUATERNION], turn)
        cos, sin = np.cos(turn), np.sin(turn)
        _turn_xy(out, _LINEAR_VELOCITY_XY, cos, sin)
        if out.shape[1] > ANT_PROPRIOCEPTION_SIZE:
            _turn_xy(out, _OBJECT_OFFSET_XY, cos, sin)
            _turn_xy(out, _OBJECT_VELOCITY_XY, cos, sin)
        return out

    def turn_state(self, data: mujoco.MjData, angle: float) -> None:
        """Turn the ant's state about the world origin's vertical by ``angle`` radians, in place
        (before `mj_forward`): its torso's x-y, orientation and linear velocity (the angular
        velocity is in the torso's own frame, the joints' state frame-free)."""
        qpos, qvel, rotation = self.qpos_index, self.qvel_index, planar_rotation(angle)
        data.qpos[qpos[:2]] = rotation @ data.qpos[qpos[:2]]
        data.qpos[qpos[3:7]] = turn_about_vertical(data.qpos[qpos[3:7]], angle)
        data.qvel[qvel[:2]] = rotation @ data.qvel[qvel[:2]]

    def is_flipped(self, data: mujoco.MjData) -> bool:
        """True when the torso's up axis points below the horizon (the ant is on its back).

        Read from ``data.xmat``, which lags the state by one physics substep (0.01 s) after
        `mj_step`; a flip flag can afford that.
        """
        return bool(data.xmat[self.torso_body, 8] < 0.0)


#: Radius the overview camera frames, metres (about where 10 s of walking takes an ant).
_VIEW_RADIUS = 8.0

#: The choices of the skill env's ``skill_input`` ("object" needs ``observe_object``).
ANT_SKILL_INPUTS = ("xy", "full", "object", "xy+object")
#: Height the skill env's sled floats above the floor, metres: it slides on joints, not on contact.
_SLED_CLEARANCE = 0.002


class AntSkillEnv(SingleRobotSkillEnv):
    """One ant alone on an open floor, with no task reward: the env its skill primitives are learnt in.

    ## Description
    A single Gymnasium ant (:class:`~coopskill_envs.robots.ant.Ant`, the model of ``Ant-v5``) on the
    floor of :func:`~coopskill_envs.arenas.floor_arena`. There is no goal and the reward is always 0:
    the skill trainer (:mod:`primitives`) computes its own intrinsic reward from the *skill input*
    (:meth:`AntSkillEnv.skill_input`), the part of the state that skills are meant to change.

    With ``observe_object=True`` the floor also holds a **sled**, a box of ``object_size`` that
    slides on two world-axis slide joints and can neither turn nor tip, whose floor friction is
    the dry friction of those joints, ``object_friction * object_mass * g`` on each axis (1.25 N
    at the defaults: a sixth of the 7.5 N of `two_ant_bar_push_v1`'s bar, which two ants share,
    and well below one ant's best sustained push, 6.9 N; at 15 kg, 3.75 N, the shipped ant's
    skills walking into it moved it at most 0.13 m in 10 s, a scratch measurement over 8 seeded
    starts and 8 aims each, against 5.5 m at 5 kg). It is the object-aware
    primitive's training object: a piece of the bar that one ant can move by pushing it.

    ## Action space
    ``Box(-1, 1, (8,), float32)``: the ant's torques, in the order of ``Ant-v5`` (see
    :mod:`coopskill_envs.tasks.two_ant_reach`). Finite values outside ``[-1, 1]`` are clipped; a wrong
    shape or a non-finite value raises ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (27,), float64)``: exactly ``Ant.proprioception`` (the table in
    :mod:`coopskill_envs.robots.ant`), i.e. the first 27 entries of an ant's per-agent observation in
    every ``two_ant_*`` task. A policy trained here therefore acts unchanged inside those tasks.
    With ``observe_object``, ``(33,)``: the proprioception, then the sled's 6 features of
    `coopskill_envs.robots.object_features` (its point nearest the torso centre minus that centre,
    and that point's velocity, world frame), which the hierarchy computes the same way for a
    bar-push task's bar.

    ## Skill input
    ``skill_input="xy"`` (default without the object): the torso's world x-y, metres, ``(2,)``.
    Skills are then about *where the ant goes*; the temporal-distance constraint of METRA makes
    the skill space measure metres walked, and x-y is also what the downstream tasks (reach,
    push) need from a primitive. With the full state METRA's skills would also spend capacity on
    postures and joint speeds. ``skill_input="full"``: torso x-y followed by the 27
    proprioceptive numbers, ``(29,)``. ``skill_input="object"`` (default with ``observe_object``,
    and only there): the sled's travel, its centre's x-y minus its start's, ``(2,)``, so that
    skills are about which way the ant moves the sled, wherever it starts.
    ``skill_input="xy+object"`` (with ``observe_object``): the torso's x-y, then the sled's
    travel, ``(4,)``: skills keep walking (which moves the torso) and are paid more for a walk
    that also moves the sled. The skill input is returned by :meth:`AntSkillEnv.skill_input`, carried in
    ``info["skill_input"]`` after every ``reset`` and ``step``, and described by
    :attr:`AntSkillEnv.skill_input_space`.

    ## Frame
    ``frame="world"`` (default): the observation and the skill input as above, world frame.
    ``frame="start_heading"``: both seen from the ant's heading after the reset (its torso's yaw,
    :attr:`AntSkillEnv.frame_heading`): the observation through :meth:`Ant.to_heading_frame` (the
    torso quaternion turned back by that heading, the x-y of its linear velocity and of the sled's
    features rotated into its frame), the skill input's x-y vectors rotated likewise. The floor
    is the same in every direction, so a skill learnt facing +x then acts the same facing +y: the
    bar tasks' ants face +y, and the hierarchy turns each ant's observation by its heading at each
    skill choice for a primitive whose policy file records this frame
    (`baselines.envs.hierarchy`). The sled's slide joints stay on the world axes (its dry friction
    is per axis) and its faces stay square to them: with a fixed ``start_heading`` they do not
    turn with the ant. With ``start_heading_range`` the start heading is drawn per episode,
    uniformly in that range, and the whole start turns with it: the start drawn facing
    ``start_heading`` (the same noise), turned about the origin, the sled, its faces and its
    slides included, so that every heading is the same episode seen from another side (exactly,
    up to rounding; ``tests/test_heading_frame.py``). The infos (``torso_xy``, ``object_xy``,
    ``object_travel``) stay in the world frame.

    ## Rewards
    Always 0.0 (skill discovery is reward-free).

    ## Starting state
    The torso at the origin facing ``start_heading`` (default +x), with ``Ant-v5``'s reset noise
    (``reset_noise_scale``). The sled's centre starts ``object_distance`` from the origin at a
    bearing from that heading drawn uniformly from ``object_bearing_range``, at rest: by default
    ahead of the ant, within 0.5 rad of where it
    faces, as the bar lies ahead of the ants in the bar tasks, its near face 1.2 m from the torso
    (the tasks' distance from an ant to the bar). Measured first with the whole circle (-pi, pi):
    METRA's skills then rarely met the sled (docs/skills.md).

    ## Episode end
    Never terminated. Registered as ``coopskill/AntSkill-v0`` with a 200-step time limit (10 s, the
    rollout length of METRA's coverage metric). Truncated at once if the physics becomes unstable
    (``info["physics_unstable"]``).

    ## Info
    ``skill_input`` (a new array), ``torso_xy`` (m), ``flipped`` (the ant is on its back),
    ``physics_unstable``; with ``observe_object`` also ``object_xy`` (the sled's centre, world, m;
    the object coverage bins its travel from the start) and ``object_travel`` (that travel, m).

    ## Arguments
    ===================== ================ ======================================================
    argument              default          meaning
    ===================== ================ ======================================================
    ``skill_input``       None             what skill discovery sees: ``"xy"``, ``"full"`` or
                                           ``"object"``; None: "object" with the object, else "xy"
    ``observe_object``    False            add the sled and its 6 features (see above)
    ``object_size``       (0.6, 0.6, 0.4)  the sled's extent along x, y and z, m
    ``object_mass``       5.0              the sled's mass, kg
    ``object_friction``   0.0255           its floor friction coefficient (dry joint friction)
    ``object_distance``   1.5              distance of its start centre from the ant's, m
    ``object_bearing_range`` (-0.5, 0.5)   range of the uniform bearing of that start, rad (0:
                                           where the ant faces)
    ``start_heading``     0.0              which way the ant faces at the start, rad (0: +x; the
                                           bar tasks' ants face +y, pi / 2)
    ``start_heading_range`` None           (low, high), rad: draw the start heading per episode,
                                           uniformly (None: always ``start_heading``)
    ``frame``             ``"world"``      ``"world"`` or ``"start_heading"`` (see Frame)
    ``reset_noise_scale`` 0.1              ``Ant-v5``'s reset noise on joints and velocities
    ``frame_skip``        5                physics steps (0.01 s each) per env step
    ``render_mode``       None             ``"rgb_array"`` or ``"human"``
    ``width``, ``height`` 480              rendered image size, pixels
    ===================== ================ ======================================================

    ## Version history
    * v0: first release; ``observe_object`` (the sled), ``start_heading``, ``start_heading_range``
      and ``frame`` added later, their defaults leaving the env as it was.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        *,
        skill_input: str | None = None,
        observe_object: bool = False,
        object_size: Sequence[float] = (0.6, 0.6, 0.4),
        object_mass: float = 5.0,
        object_friction: float = 0.0255,
        object_distance: float = 1.5,
        object_bearing_range: Sequence[float] = (-0.5, 0.5),
        start_heading: float = 0.0,
        start_heading_range: Sequence[float] | None = None,
        frame: str = WORLD_FRAME,
        reset_noise_scale: float = 0.1,
        frame_skip: int = 5,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        self.observe_object = bool(observe_object)
        if skill_input is None:
            skill_input = "object" if self.observe_object else "xy"
        if skill_input not in ANT_SKILL_INPUTS:
            raise ValueError(f"skill_input must be one of {ANT_SKILL_INPUTS}, got {skill_input!r}")
        if "object" in skill_input and not self.observe_object:
            raise ValueError(f"skill_input {skill_input!r} needs observe_object=True (the sled)")
        check_positive_int("frame_skip", frame_skip)
        self.skill_input_name = skill_input
        self.start_heading = check_finite("start_heading", start_heading)
        self.start_heading_range = (None if start_heading_range is None
                                    else check_range("start_heading_range", start_heading_range))
        self.frame = check_frame("frame", frame)
        self._frame_heading = 0.0
        robot = Ant("ant", index=0, base_pos=(0.0, 0.0), base_yaw=self.start_heading,
                    reset_noise_scale=reset_noise_scale)
        scene = floor_arena(view_radius=_VIEW_RADIUS)
        if self.observe_object:
            half = np.asarray(object_size, dtype=np.float64) / 2.0
            if half.shape != (3,) or not np.all(np.isfinite(half) & (half > 0)):
                raise ValueError(f"object_size must be 3 positive numbers, m, got {object_size!r}")
            mass = check_positive("object_mass", object_mass)
            friction = check_non_negative("object_friction", object_friction)
            self.object_distance = check_positive("object_distance", object_distance)
            clearance = float(np.hypot(half[0], half[1])) + ANT_LEG_REACH / np.sqrt(2.0)
            if self.object_distance < clearance:
                raise ValueError(f"object_distance must be >= {clearance:.3g} m so that the sled starts "
                                 f"clear of the ant's legs, got {object_distance!r}")
            self.object_bearing_range = check_range("object_bearing_range", object_bearing_range)
            _add_sled(scene, half, mass, friction)
        self.task_observation_size = OBJECT_FEATURES_SIZE if self.observe_object else 0
        size = {"xy": 2, "full": 2 + ANT_PROPRIOCEPTION_SIZE, "object": 2, "xy+object": 4}[skill_input]
        super().__init__(
            robot=robot, scene=scene, skill_input_size=size,
            frame_skip=frame_skip, render_mode=render_mode, width=width, height=height,
        )

    def _bind_task(self) -> None:
        if self.observe_object:
            self._object_body = self.model.body("object").id
            self._object_boxes = object_boxes(self.model, self._object_body)
            joint = self.model.joint("object_x")
            self._object_qpos = slice(int(joint.qposadr[0]), int(joint.qposadr[0]) + 2)
            self._object_qvel = slice(int(joint.dofadr[0]), int(joint.dofadr[0]) + 2)
            #: World-from-slides rotation of the sled's x-y (its slides turn with a drawn heading).
            self._object_axes = np.eye(2)

    def _initialize_episode(self, rng: np.random.Generator) -> None:
        heading = self.start_heading
        if self.start_heading_range is not None:
            heading = rng.uniform(*self.start_heading_range)
            # The start drawn facing start_heading, turned: the same start seen from another side.
            self.robot.turn_state(self.data, heading - self.start_heading)
        self._frame_heading = self.robot.heading(self.data) if self.frame == START_HEADING_FRAME else 0.0
        if self.observe_object:
            bearing = heading + rng.uniform(*self.object_bearing_range)
            self._object_start = self.object_distance * np.array([np.cos(bearing), np.sin(bearing)])
            if self.start_heading_range is None:
                self.data.qpos[self._object_qpos] = self._object_start
            else:
                # The sled and its slides turn with the ant, so that the drawn start is the one
                # facing start_heading seen from another side, friction axes included.
                turn = heading - self.start_heading
                self.model.body_quat[self._object_body] = (np.cos(turn / 2), 0.0, 0.0, np.sin(turn / 2))
                self._object_axes = planar_rotation(turn)
                self.data.qpos[self._object_qpos] = self._object_axes.T @ self._object_start
            self.data.qvel[self._object_qvel] = 0.0

    def _task_observation(self) -> np.ndarray:
        if not self.observe_object:
            return np.zeros(0)
        return object_features(self.robot, self.model, self.data, self._object_boxes)

    def object_position(self) -> np.ndarray:
        """World x-y of the sled's centre, metres (a new array)."""
        if self.start_heading_range is None:
            return self.data.qpos[self._object_qpos].copy()  # the body stands at the origin
        return self._object_axes @ self.data.qpos[self._object_qpos]

    def object_travel(self) -> np.ndarray:
        """The sled's centre minus its start, x-y, metres (a new array; the object coverage's)."""
        if self.start_heading_range is None:
            return self.data.qpos[self._object_qpos] - self._object_start
        return self.object_position() - self._object_start

    def skill_input(self) -> np.ndarray:
        """What phi and the discriminator see (see "Skill input" in the class docstring)."""
        if self.skill_input_name == "object":
            return self._in_frame(self.object_travel())
        xy = self._in_frame(self.robot.position(self.data))
        if self.skill_input_name == "xy+object":
            return np.concatenate((xy, self._in_frame(self.object_travel())))
        if self.skill_input_name == "xy":
            return xy
        proprioception = self.robot.proprioception(self.data)
        return np.concatenate((xy, self._in_policy_frame(proprioception)))

    def _in_frame(self, world_xy: np.ndarray) -> np.ndarray:
        """A world x-y vector in the skill's frame (``frame``), a new array."""
        if self.frame == WORLD_FRAME:
            return np.array(world_xy, dtype=np.float64)
        return planar_rotation(-self._frame_heading) @ world_xy

    def _in_policy_frame(self, observation: np.ndarray) -> np.ndarray:
        if self.frame == WORLD_FRAME:
            return observation
        return Ant.to_heading_frame(observation, np.array([self._frame_heading]))[0]

    @property
    def frame_heading(self) -> float:
        """The heading the observation and skill input are seen from (``frame="start_heading"``:
        the torso's yaw after the reset, rad; ``"world"``: 0)."""
        return self._frame_heading

    def _extra_info(self) -> dict[str, Any]:
        info = {
            "torso_xy": self.robot.position(self.data).copy(),
            "flipped": self.robot.is_flipped(self.data),
        }
        if self.observe_object:
            info["object_xy"] = self.object_position()
            info["object_travel"] = self.object_travel()
        return info

    def position(self) -> np.ndarray:
        """Torso x-y, metres (a new array); what the coverage metric bins."""
        return self.robot.position(self.data).copy()


def _add_sled(scene: mujoco.MjSpec, half_size: np.ndarray, mass: float, friction: float) -> None:
    """A box body ``object`` at the origin on slide joints ``object_x``, ``object_y`` (world axes)
    whose dry friction, ``friction`` times its weight, is its floor friction (as the bar tasks'
    sled); it floats :data:`_SLED_CLEARANCE` above the floor and cannot turn or tip."""
    body = scene.worldbody.add_body(name="object", pos=[0.0, 0.0, half_size[2] + _SLED_CLEARANCE])
    weight = mass * float(np.linalg.norm(scene.option.gravity))
    for name, axis in zip("xy", np.eye(3)):
        body.add_joint(name=f"object_{name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis,
                       frictionloss=friction * weight)
    body.add_geom(
        name="object", type=mujoco.mjtGeom.mjGEOM_BOX, size=half_size.tolist(), mass=mass,
        friction=[friction, 0.005, 0.0001], priority=1, condim=3, rgba=[0.9, 0.55, 0.1, 1.0],
        contype=WORLD_COLLISION_BIT, conaffinity=OBJECT_CONAFFINITY,
    )
