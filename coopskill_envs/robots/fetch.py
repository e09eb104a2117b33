"""The Fetch arm of Gymnasium-Robotics' `FetchPush`, driven like `FetchPush` through a mocap weld.

This module is the whole robot kind `"arm"`: the robot (:class:`Fetch`), its single-robot skill
env (:class:`ArmSkillEnv`, whose docstring is its card, registered as `coopskill/ArmSkill-v0`)
and :data:`SPEC`, which names both for the layers above.

One source for the model: Gymnasium-Robotics' `fetch/push.xml` (with its `robot.xml`,
`shared.xml` and the Fetch meshes) is read from the installed `gymnasium-robotics` package,
whose Python code is never imported (only its asset files are read). The file's table, block,
floor, light and textures are dropped, and the robot is attached to the scene with
`mujoco.MjSpec` under the prefix `<name>/`. Masses, meshes, joint damping and armature, the
mocap weld (`solref 0.02 1`) and its contact exclusions are Gymnasium-Robotics'. Fetch was chosen
because it is the arm of the `FetchPush` benchmark this task family extends, and because its
mocap control needs no controller tuning.

What is frozen, and why:

* the mobile base (`slide0-2`): a fixed base, as in `FetchPush` where the slides carry a damping
  of 1e11 and never move;
* the torso lift and the head (`torso_lift_joint`, `head_pan_joint`, `head_tilt_joint`): they
  take no part in pushing; the torso stays at `FetchPush`'s value (0);
* the two fingers: the gripper is blocked closed, as `FetchPush` does (`block_gripper=True`).

That leaves the 7 arm joints. Every geom of the robot gets the collision bits of
:func:`coopskill_envs.core.robot.robot_collision_bits` (the arm touches the table, the task objects
and the other robots, never itself).

## Control
`Box(-1, 1, (3,), float32)`: the change of the gripper's position over one env step, in the
robot's base frame (x forward, y left, z up), times :data:`FETCH_ACTION_SCALE` (0.05 m, the scale of
`FetchPush`). As in `FetchPush`, each step moves the mocap target to the gripper's current
position plus that change, so a blocked gripper does not wind up the target. The target is then
clipped to the robot's `workspace` box (base frame): a gripper-down reach that the arm can
track to within about 1 cm (measured by settling the mocap at the box's corners). The gripper's
orientation is held fixed, pointing down (`FetchPush`'s quaternion `(1, 0, 1, 0)`, turned by
the base yaw).

## Proprioception (6 numbers, base frame)

| index | quantity | unit |
|---|---|---|
| 0-2 | grip site (between the fingers) minus base origin | m |
| 3-5 | grip site linear velocity | m/s |

Both are expressed in the robot's own base frame, so that a skill learnt by one arm alone reads
the same numbers wherever the arm stands and whichever way it faces. The values come from MuJoCo
sensors, which are computed at the start of the last physics substep of an env step (one
substep, 2 ms, behind the integrated state, as `FetchPush`'s `site_xpos`).

## Using one arm alone
:class:`Fetch` needs nothing from a task: attach it to any scene whose timestep suits it
(:data:`FETCH_TIMESTEP`), for example :func:`coopskill_envs.arenas.table_arena` with
:func:`fetch_table_layout`, bind it to the compiled model, then `reset` / `apply_action` /
`proprioception` as the multi-robot env does. The table of that layout is placed relative to the
base as in `FetchPush` (front edge 0.358 m ahead of the base, top 0.4 m high).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from importlib.util import find_spec
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np

from coopskill_envs.arenas import table_arena
from coopskill_envs.core.checks import check_non_negative
from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.robot import (
    OBJECT_CONAFFINITY,
    WORLD_COLLISION_BIT,
    Robot,
    SensingGather,
    robot_collision_bits,
)
from coopskill_envs.core.robot_spec import RobotSpec
from coopskill_envs.core.skill_env import SingleRobotSkillEnv
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE, object_boxes, object_features

#: Physics timestep the Fetch model is tuned for, seconds (`FetchPush`'s).
FETCH_TIMESTEP = 0.002
#: Physics steps per env step (`FetchPush`'s `n_substeps`): 0.04 s per env step.
FETCH_FRAME_SKIP = 20
#: Gripper displacement for an action of 1 along one axis, metres per env step (`FetchPush`'s).
FETCH_ACTION_SCALE = 0.05
FETCH_ACTION_DIM = 3
FETCH_PROPRIOCEPTION_SIZE = 6
#: Height of the table top above the floor (and the base), metres (`FetchPush`'s table).
FETCH_TABLE_TOP = 0.4
#: Distance from the base origin to the table's near edge along the base x axis, metres
#: (`FetchPush`: base at x = 0.692, table from x = 1.05).
FETCH_TABLE_NEAR_EDGE = 0.358
#: Gripper-link target at reset, base frame, metres: over the table, 0.2 m above its top.
FETCH_HOME = (0.55, 0.0, 0.6)
#: Default workspace of the gripper-link target, base frame, metres: `(low, high)` corners.
#: z >= 0.44 keeps the closed fingertips (0.0385 m below the link) just above the table top.
FETCH_WORKSPACE = ((0.45, -0.2, 0.44), (0.85, 0.2, 0.75))
#: Gripper orientation of `FetchPush` (pointing down), before the base yaw; normalised.
_GRIPPER_DOWN = np.array([1.0, 0.0, 1.0, 0.0]) / np.sqrt(2.0)

SPEC = RobotSpec(
    kind="arm",
    skill_env_id="coopskill/ArmSkill-v0",
    skill_env_entry_point="coopskill_envs.robots.fetch:ArmSkillEnv",
    skill_env_max_steps=200,
    # CSD's object coverage: unique 0.1 m cells of the box's x-y.
    coverage_key="box_xy",
    coverage_cell=0.1,
    coverage_label="box x-y",
    # "metra_object" also observes the box (coopskill_envs.robots.object_features); the default
    # stays the proprioceptive one, which other results were measured with. "metra_speed_object"
    # is object-aware too, with skills of the ball (a speed; docs/skills.md, issue 39).
    primitives={"metra": "arm.pt", "metra_object": "arm_object.pt",
                "metra_speed_object": "arm_speed.pt"},
    object_observation=True,
)

_FROZEN_JOINTS = (
    "robot0:slide0", "robot0:slide1", "robot0:slide2",
    "robot0:torso_lift_joint", "robot0:head_pan_joint", "robot0:head_tilt_joint",
    "robot0:r_gripper_finger_joint", "robot0:l_gripper_finger_joint",
)
_ARM_JOINTS = (
    "robot0:shoulder_pan_joint", "robot0:shoulder_lift_joint", "robot0:upperarm_roll_joint",
    "robot0:elbow_flex_joint", "robot0:forearm_roll_joint", "robot0:wrist_flex_joint",
    "robot0:wrist_roll_joint",
)
_SCENE_ONLY_MATERIALS = ("floor_mat", "table_mat", "block_mat", "puck_mat")
#: Geom group the mocap's cross-hair geoms are moved to, so default rendering hides them.
_HIDDEN_GROUP = 5
#: Simulated time used once per process to settle the arm at :data:`FETCH_HOME`, seconds.
_SETTLE_TIME = 2.0


def fetch_assets_dir() -> Path:
    """The folder of Gymnasium-Robotics' Fetch XML files, found without importing the package."""
    spec = find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(
            "the Fetch robot reads its model from the gymnasium-robotics package: "
            "pip install 'gymnasium-robotics>=1.2'"
        )
    return Path(next(iter(spec.submodule_search_locations))) / "envs" / "assets" / "fetch"


def _load_fetch_spec() -> mujoco.MjSpec:
    """`push.xml` reduced to the robot, its mocap body, weld and contact exclusions."""
    spec = mujoco.MjSpec.from_file(str(fetch_assets_dir() / "push.xml"))
    for body in ("floor0", "table0", "object0"):
        spec.delete(spec.body(body))
    spec.delete(spec.geom("floor0"))
    for element in [*spec.lights, *spec.textures]:
        spec.delete(element)
    for material in _SCENE_ONLY_MATERIALS:
        spec.delete(spec.material(material))
    for joint in _FROZEN_JOINTS:
        spec.delete(spec.joint(joint))
    spec.body("robot0:base_link").pos = [0.0, 0.0, 0.0]
    for geom in spec.body("robot0:mocap").geoms:
        geom.group = _HIDDEN_GROUP
    # The weld holds the gripper link at the mocap pose itself (Gymnasium-Robotics'
    # reset_mocap_welds), not at the offset the two bodies happen to have at qpos0.
    weld = spec.equalities[0]
    weld.data[3:10] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    grip = spec.site("robot0:grip")
    spec.add_sensor(name="grip_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=grip.name)
    spec.add_sensor(name="grip_linvel", type=mujoco.mjtSensor.mjSENS_FRAMELINVEL,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname=grip.name)
    return spec


def _yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


@functools.lru_cache(maxsize=4)
def _home_arm_qpos(home: tuple[float, ...] = FETCH_HOME) -> tuple[float, ...]:
    """Arm joint angles that put the gripper link at ``home`` (base frame), pointing down.

    Found once per process the way `FetchPush` finds its start pose, by letting the mocap weld
    pull the arm there, here in a model of the robot alone (the angles do not depend on where the
    base stands).
    """
    spec = _load_fetch_spec()
    model = spec.compile()
    data = mujoco.MjData(model)
    data.mocap_pos[0] = home
    data.mocap_quat[0] = _GRIPPER_DOWN
    mujoco.mj_step(model, data, nstep=round(_SETTLE_TIME / model.opt.timestep))
    return tuple(float(data.qpos[model.joint(name).qposadr[0]]) for name in _ARM_JOINTS)


def fetch_table_layout(
    base_pos: Sequence[float], base_yaw: float = 0.0, *, table_depth: float = 0.6
) -> tuple[np.ndarray, float]:
    """Where `FetchPush` puts its table for a robot at `base_pos` facing `base_yaw`.

    Returns the table centre (x, y) and the distance from the base to that centre along the base's
    x axis; the table's height is :data:`FETCH_TABLE_TOP`. `table_depth` is the table's extent
    along the base x axis, metres.
    """
    reach = FETCH_TABLE_NEAR_EDGE + table_depth / 2.0
    base = np.asarray(base_pos, dtype=np.float64)[:2]
    return base + reach * np.array([np.cos(base_yaw), np.sin(base_yaw)]), reach


class Fetch(Robot):
    """Gymnasium-Robotics' Fetch arm as a composable robot, mocap-controlled like `FetchPush`.

    Args:
        name: agent name and element prefix.
        index: robot index in the scene (selects its collision bit).
        base_pos: x-y(-z) of the base origin (on the floor), metres.
        base_yaw: heading of the base, radians; the arm reaches along the base's x axis.
        workspace: `(low, high)` corners of the box, in the base frame, that the gripper-link
            target is clipped to, metres.
        home: the gripper-link target at reset, base frame, metres; inside ``workspace``.
    """

    spec = SPEC
    action_size = FETCH_ACTION_DIM
    proprioception_size = FETCH_PROPRIOCEPTION_SIZE

    def __init__(
        self,
        name: str,
        *,
        index: int,
        base_pos: Sequence[float],
        base_yaw: float = 0.0,
        workspace: tuple[Sequence[float], Sequence[float]] = FETCH_WORKSPACE,
        home: Sequence[float] = FETCH_HOME,
    ) -> None:
        super().__init__(name, index=index, base_pos=base_pos, base_yaw=base_yaw)
        low, high = (np.asarray(corner, dtype=np.float64) for corner in workspace)
        if low.shape != (3,) or high.shape != (3,) or not np.all(low < high):
            raise ValueError(
                f"workspace must be two 3-vectors (low, high) with low < high, got {workspace!r}"
            )
        home = np.asarray(home, dtype=np.float64)
        if home.shape != (3,) or not np.all((low <= home) & (home <= high)):
            raise ValueError(f"workspace {workspace!r} must contain the home target {home.tolist()}")
        self._home = tuple(float(v) for v in home)
        self.workspace_low, self.workspace_high = low, high
        cos, sin = np.cos(self.base_yaw), np.sin(self.base_yaw)
        # Base-to-world rotation R: world = R @ v_base, and v_base = v_world @ R.
        self._to_world = np.array([[cos, -sin, 0.0], [sin, cos, 0.0], [0.0, 0.0, 1.0]])
        self._base = np.zeros(3)
        self._base[: len(self.base_pos)] = self.base_pos
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, _yaw_quat(self.base_yaw), _GRIPPER_DOWN)
        self._gripper_quat = quat
        self._home_target = self._base + self._to_world @ home
        self._cos_sin = (float(cos), float(sin))
        self._base_list = self._base.tolist()
        self._workspace_lists = (low.tolist(), high.tolist())
        self._own_reader = None
        self._own_writer = None

    def attach(self, scene: mujoco.MjSpec) -> None:
        fetch = _load_fetch_spec()
        contype, conaffinity = robot_collision_bits(self.index)
        for geom in fetch.geoms:
            if geom.contype or geom.conaffinity:
                geom.contype = contype
                geom.conaffinity = conaffinity
        frame = scene.worldbody.add_frame(pos=self._base, quat=_yaw_quat(self.base_yaw))
        scene.attach(fetch, prefix=self.prefix, frame=frame)

    def bind(self, model: mujoco.MjModel) -> None:
        p = self.prefix
        self.base_body = model.body(f"{p}robot0:base_link").id
        mocap_body = model.body(f"{p}robot0:mocap").id
        self._mocap = int(model.body_mocapid[mocap_body])
        self._gripper_body = model.body(f"{p}robot0:gripper_link").id
        self._grip_site = model.site(f"{p}robot0:grip").id
        self.qpos_index = np.array([model.joint(f"{p}{j}").qposadr[0] for j in _ARM_JOINTS])
        self.qvel_index = np.array([model.joint(f"{p}{j}").dofadr[0] for j in _ARM_JOINTS])
        pos = model.sensor(f"{p}grip_pos")
        vel = model.sensor(f"{p}grip_linvel")
        self._grip_pos = slice(int(pos.adr[0]), int(pos.adr[0]) + 3)
        self._grip_sensors = np.concatenate((
            np.arange(pos.adr[0], pos.adr[0] + 3), np.arange(vel.adr[0], vel.adr[0] + 3)
        ))
        self._home_qpos = np.asarray(_home_arm_qpos(self._home))
        self._bound = True

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        self._require_bound()
        data.qpos[self.qpos_index] = self._home_qpos
        data.qvel[self.qvel_index] = 0.0
        data.mocap_pos[self._mocap] = self._home_target
        data.mocap_quat[self._mocap] = self._gripper_quat

    def apply_action(self, data: mujoco.MjData, action: np.ndarray) -> None:
        if self._own_writer is None:  # the batched code with a batch of one: the same numbers
            self._own_writer = type(self).action_writer([self])
        self._own_writer(data, np.asarray(action)[None])

    @classmethod
    def action_writer(cls, robots):
        # The gripper-link target moves by the scaled action from where the gripper is, in the
        # base frame, clipped to the workspace. Three numbers per arm: plain float arithmetic is
        # several times cheaper than numpy calls, and row indexing than a fancy index.
        constants = [
            (robot._gripper_body, robot._mocap, *robot._cos_sin, *robot._base_list,
             *robot._workspace_lists[0], *robot._workspace_lists[1])
            for robot in robots
        ]
        scale = FETCH_ACTION_SCALE

        def write(data: mujoco.MjData, actions: np.ndarray) -> None:
            xpos, mocap_pos = data.xpos, data.mocap_pos
            for (gripper, mocap, cos, sin, bx, by, bz, lx, ly, lz, hx, hy, hz), (ax, ay, az) in zip(
                constants, actions.tolist()
            ):
                gx, gy, gz = xpos[gripper].tolist()
                dx, dy = gx - bx, gy - by
                tx = cos * dx + sin * dy + scale * ax
                ty = cos * dy - sin * dx + scale * ay
                tz = gz - bz + scale * az
                # Clipped to the workspace; conditional expressions cost less than min/max calls.
                tx = lx if tx < lx else (hx if tx > hx else tx)
                ty = ly if ty < ly else (hy if ty > hy else ty)
                tz = lz if tz < lz else (hz if tz > hz else tz)
                mocap_pos[mocap] = (bx + cos * tx - sin * ty, by + sin * tx + cos * ty, bz + tz)

        return write

    def _plain_mocap_target(self, data: mujoco.MjData, action: np.ndarray) -> np.ndarray:
        """The definition of an action: the gripper-link target moves by ``FETCH_ACTION_SCALE *
        action`` from where the gripper link is, in the base frame, clipped to the workspace;
        returned in the world frame, metres."""
        here = (data.xpos[self._gripper_body] - self._base) @ self._to_world
        target = np.clip(here + FETCH_ACTION_SCALE * action, self.workspace_low, self.workspace_high)
        return self._base + self._to_world @ target

    @fast_path_of("_plain_mocap_target", exact=False)
    def _written_mocap_target(self, data: mujoco.MjData, action: np.ndarray) -> np.ndarray:
        """The mocap target that `action_writer`'s code writes for ``action``; ``data`` is left
        as it was. It exists so that the writer is checked against `_plain_mocap_target`."""
        saved = data.mocap_pos[self._mocap].copy()
        self.apply_action(data, action)
        target = data.mocap_pos[self._mocap].copy()
        data.mocap_pos[self._mocap] = saved
        return target

    def _plain_proprioception(self, data: mujoco.MjData) -> np.ndarray:
        """The definition: grip-site position from the base and grip-site velocity, base frame."""
        position, velocity = data.sensordata[self._grip_sensors].reshape(2, 3)
        return np.concatenate(((position - self._base) @ self._to_world, velocity @ self._to_world))

    # A matrix product may round differently (FMA in BLAS) from the same formula on Python floats.
    @fast_path_of("_plain_proprioception", exact=False)
    def proprioception(self, data: mujoco.MjData) -> np.ndarray:
        if self._own_reader is None:  # the batched code with a batch of one: the same numbers
            self._own_reader = type(self).proprioception_reader([self])
        return self._own_reader(data)[0]

    @classmethod
    def proprioception_reader(cls, robots):
        in_base_frame = cls._proprioception_from_sensors(robots)
        return lambda data: np.array(in_base_frame(data.sensordata.tolist()))

    @classmethod
    def sensing_reader(cls, robots):
        in_base_frame = cls._proprioception_from_sensors(robots)
        xy = [index for robot in robots for index in (robot._grip_pos.start, robot._grip_pos.start + 1)]

        def read(data: mujoco.MjData) -> list[float]:
            s = data.sensordata.tolist()  # one read for the positions and the proprioception
            return [s[i] for i in xy] + [v for row in in_base_frame(s) for v in row]

        return read

    @classmethod
    def sensing_gather(cls, robots, model):
        # An arm whose base faces +x (cos 1, sin 0: the turn is the identity) senses [grip
        # position - base, grip velocity]: sensor entries less constants. Any other yaw turns them.
        if any(robot._cos_sin != (1.0, 0.0) for robot in robots):
            return None
        sensors, zero = model.nq + model.nv, model.nq + model.nv + model.nsensordata
        constants = (0.0, *(v for robot in robots for v in robot._base_list))
        bases = [zero + 1 + 3 * i + np.arange(3) for i in range(len(robots))]
        return SensingGather(
            proprioception_plus=np.stack([sensors + robot._grip_sensors for robot in robots]),
            proprioception_minus=np.stack([np.concatenate((base, [zero] * 3)) for base in bases]),
            positions=np.stack([sensors + robot._grip_pos.start + np.arange(2) for robot in robots]),
            constants=constants,
        )

    @classmethod
    def _proprioception_from_sensors(cls, robots):
        """A function of ``data.sensordata`` as a list that returns every robot's proprioception
        as a tuple: [grip position - base, grip velocity], each turned into its base frame by the
        yaw only (twelve numbers for two arms, where Python floats beat numpy's per-call overhead)."""
        constants = [
            (*robot._grip_sensors.tolist(), *robot._cos_sin, *robot._base_list) for robot in robots
        ]

        def in_base_frame(s: list[float]) -> list[tuple[float, ...]]:
            rows = []
            for p0, p1, p2, v0, v1, v2, cos, sin, bx, by, bz in constants:
                dx, dy, vx, vy = s[p0] - bx, s[p1] - by, s[v0], s[v1]
                rows.append((cos * dx + sin * dy, cos * dy - sin * dx, s[p2] - bz,
                             cos * vx + sin * vy, cos * vy - sin * vx, s[v2]))
            return rows

        return in_base_frame

    @classmethod
    def position_reader(cls, robots):
        index = np.concatenate([np.arange(r._grip_pos.start, r._grip_pos.start + 2) for r in robots])
        return lambda data: data.sensordata[index].tolist()

    def position(self, data: mujoco.MjData) -> np.ndarray:
        return data.sensordata[self._grip_pos][:2]

    def info(self, data: mujoco.MjData) -> dict[str, Any]:
        """The grip site's world x-y-z (a copy)."""
        return {"grip_pos": self.grip_position(data).copy()}

    @classmethod
    def info_reader(cls, robots):
        index = np.stack([np.arange(r._grip_pos.start, r._grip_pos.stop) for r in robots])
        # One read of every grip site: the rows of the new array are the infos' grip_pos.
        return lambda data: [{"grip_pos": grip} for grip in data.sensordata[index]]

    def grip_position(self, data: mujoco.MjData) -> np.ndarray:
        """World x-y-z of the grip site, metres (a view)."""
        return data.sensordata[self._grip_pos]

    def target_in_base_frame(self, world_point: np.ndarray) -> np.ndarray:
        """A world point in this robot's base frame (for scripted controllers), metres."""
        return (np.asarray(world_point, dtype=np.float64) - self._base) @ self._to_world

    def to_world_direction(self, base_vector: np.ndarray) -> np.ndarray:
        """A base-frame vector turned into the world frame."""
        return self._to_world @ np.asarray(base_vector, dtype=np.float64)

    def to_base_direction(self, world_vector: np.ndarray) -> np.ndarray:
        """A world-frame vector turned into the base frame (the inverse of :meth:`to_world_direction`)."""
        return np.asarray(world_vector, dtype=np.float64) @ self._to_world

    def object_reference_point(self, data: mujoco.MjData) -> np.ndarray:
        return self.grip_position(data)

    def to_observation_frame(self, world_vector: np.ndarray) -> np.ndarray:
        return self.to_base_direction(world_vector)  # the proprioception is in the base frame


#: Half-size of the box (FetchPush's block), metres; its mass, kg.
BOX_HALF_SIZE = 0.025
BOX_MASS = 2.0
#: Table extent along the base x axis and across it, metres.
_TABLE_DEPTH, _TABLE_WIDTH = 0.6, 0.8

#: The choices of the skill env's ``skill_input``.
ARM_SKILL_INPUTS = ("objects", "box", "gripper")
#: Physics steps (2 ms each) that the lowered gripper is given to settle at reset.
_SKILL_ENV_SETTLE_STEPS = 100


class ArmSkillEnv(SingleRobotSkillEnv):
    """One Fetch arm at a table with a box, no task reward: the env its skill primitives are learnt in.

    ## Description
    Gymnasium-Robotics' Fetch arm (:class:`~coopskill_envs.robots.fetch.Fetch`, mocap-controlled like
    ``FetchPush``, gripper blocked closed) stands at the table of
    :func:`~coopskill_envs.arenas.table_arena`, placed as ``FetchPush`` places it
    (:func:`~coopskill_envs.robots.fetch.fetch_table_layout`). A box (``FetchPush``'s block: 5 cm cube,
    2 kg) rests on the table in front of the gripper. The reward is always 0: skills are learnt from
    the skill input alone.

    ## Action space
    ``Box(-1, 1, (3,), float32)``: the gripper's displacement over one step, base frame, times 0.05 m
    (see :mod:`coopskill_envs.robots.fetch`). Finite values outside ``[-1, 1]`` are clipped; a wrong
    shape or a non-finite value raises ``ValueError``.

    ## Observation space
    ``Box(-inf, inf, (6,), float64)``: exactly ``Fetch.proprioception`` (grip-site position and
    velocity in the base frame), the first 6 entries of an arm's per-agent observation in the
    manipulator tasks. The box is *not* observed by default: the manipulator tasks' per-agent
    observation starts with the proprioception only, and such a primitive acts unchanged there.

    With ``observe_object=True``: ``Box(-inf, inf, (12,), float64)``, the proprioception, then the
    6 object features of :func:`coopskill_envs.robots.object_features.object_features` for the box:

    | index | quantity | unit |
    |---|---|---|
    | 0-5 | ``Fetch.proprioception`` | m, m/s |
    | 6-8 | the box's point nearest to the grip site minus the grip site, base frame | m |
    | 9-11 | that point's velocity, base frame | m/s |

    The manipulator tasks do not carry these numbers in their observation; the skill hierarchy
    (`baselines.envs.hierarchy`) computes them for the bar with the same function, so that a primitive
    learnt here acts on the bar's nearest point unchanged.

    ## Skill input
    ``skill_input="box"`` (default): the box's x-y in the base frame, metres, ``(2,)``
    (object-centric, as CSD's object coverage), so that skills are about moving the box: with the
    gripper in the input, METRA's easiest spread is waving the arm over or around the box (measured:
    box coverage 2 after 70-75 epochs with ``"objects"``, see docs/skills.md); the shipped arm
    primitive was trained with it. ``skill_input="objects"``: box x-y-z then grip-site x-y-z,
    ``(6,)``. ``skill_input="gripper"``: grip-site x-y-z.
    Returned by :meth:`ArmSkillEnv.skill_input`, carried in ``info["skill_input"]``, described by
    :attr:`ArmSkillEnv.skill_input_space`.

    ## Rewards
    Always 0.0.

    ## Starting state
    The arm starts at ``FetchPush``'s home pose, then its gripper is lowered straight down to a height
    drawn uniformly from ``start_height`` (gripper-link height, base frame) and settled there for
    0.2 s through the mocap weld. The default range, 0.46 to 0.5 m (the home height, where the
    manipulator tasks start, is 0.6 m), puts the closed fingertips at the box's height, so that a
    move towards the box pushes it: starting from the home height, or from anywhere in 0.46-0.6 m,
    the skills learnt here moved only the gripper (over or around the box) and the box never moved.
    The box rests on the table ``box_offset`` (base frame) ahead of the home grip point, plus uniform
    noise of half-width ``box_noise`` in x and y.

    ## Episode end
    Never terminated. Registered as ``coopskill/ArmSkill-v0`` with a 200-step time limit (8 s).
    Truncated at once if the physics becomes unstable (``info["physics_unstable"]``).

    ## Info
    ``skill_input``, ``box_xy`` (world, m; what the coverage metric bins), ``box_pos`` (world x-y-z),
    ``grip_pos`` (world x-y-z), ``box_on_table`` (the box's centre is above the table top),
    ``physics_unstable``.

    ## Arguments
    ===================== ============ =========================================================
    argument              default      meaning
    ===================== ============ =========================================================
    ``skill_input``       "box"        what skill discovery sees: "box", "objects" or "gripper"
    ``observe_object``    False        add the box's features to the observation (see above)
    ``box_offset``        (0.1, 0.0)   box start relative to the home grip point, base x-y, m
    ``box_noise``         0.03         half-width of the uniform noise on the box start, m
    ``start_height``      (0.46, 0.5)  range of the gripper-link start height, base frame, m
    ``render_mode``       None         ``"rgb_array"`` or ``"human"``
    ``width``, ``height`` 480          rendered image size, pixels
    ===================== ============ =========================================================

    ## Version history
    * v0: first release; ``observe_object`` added later (its default leaves the env as it was).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        *,
        skill_input: str = "box",
        observe_object: bool = False,
        box_offset: Sequence[float] = (0.1, 0.0),
        box_noise: float = 0.03,
        start_height: Sequence[float] = (0.46, 0.50),
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        if skill_input not in ARM_SKILL_INPUTS:
            raise ValueError(f"skill_input must be one of {ARM_SKILL_INPUTS}, got {skill_input!r}")
        offset = np.asarray(box_offset, dtype=np.float64)
        if offset.shape != (2,) or not np.isfinite(offset).all():
            raise ValueError(f"box_offset must be 2 finite numbers, got {box_offset!r}")
        low, high = (float(h) for h in start_height)
        workspace_z = (FETCH_WORKSPACE[0][2], FETCH_WORKSPACE[1][2])
        if not workspace_z[0] <= low <= high <= workspace_z[1]:
            raise ValueError(
                f"start_height must be (low, high) within the workspace heights {workspace_z}, "
                f"got {tuple(start_height)!r}"
            )
        self.start_height = (low, high)
        self.skill_input_name = skill_input
        self.box_noise = check_non_negative("box_noise", box_noise)
        self.box_start = np.array([FETCH_HOME[0] + offset[0], FETCH_HOME[1] + offset[1],
                                   FETCH_TABLE_TOP + BOX_HALF_SIZE])
        robot = Fetch("arm", index=0, base_pos=(0.0, 0.0))
        center, _ = fetch_table_layout((0.0, 0.0), table_depth=_TABLE_DEPTH)
        scene = table_arena(
            table_center=center, table_half_size=(_TABLE_DEPTH / 2, _TABLE_WIDTH / 2,
                                                  FETCH_TABLE_TOP / 2),
            view_distance=1.6, timestep=FETCH_TIMESTEP,
        )
        body = scene.worldbody.add_body(name="box", pos=self.box_start)
        body.add_freejoint(name="box_joint")
        body.add_geom(
            name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[BOX_HALF_SIZE] * 3, mass=BOX_MASS,
            rgba=[0.85, 0.3, 0.2, 1.0], condim=3, contype=WORLD_COLLISION_BIT,
            conaffinity=OBJECT_CONAFFINITY,
        )
        size = {"objects": 6, "box": 2, "gripper": 3}[skill_input]
        self.observe_object = bool(observe_object)
        # The task loop appends this many numbers to the proprioception (`_task_observation`).
        self.task_observation_size = OBJECT_FEATURES_SIZE if self.observe_object else 0
        super().__init__(
            robot=robot, scene=scene, skill_input_size=size, frame_skip=FETCH_FRAME_SKIP,
            render_mode=render_mode, width=width, height=height,
        )

    def _bind_task(self) -> None:
        self._box_body = self.model.body("box").id
        self._box_object = object_boxes(self.model, self._box_body)
        joint = self.model.joint("box_joint")
        self._box_qpos = slice(int(joint.qposadr[0]), int(joint.qposadr[0]) + 7)
        self._box_qvel = slice(int(joint.dofadr[0]), int(joint.dofadr[0]) + 6)

    def _initialize_episode(self, rng: np.random.Generator) -> None:
        start = self.box_start.copy()
        start[:2] += rng.uniform(-self.box_noise, self.box_noise, 2)
        self.data.qpos[self._box_qpos] = [*start, 1.0, 0.0, 0.0, 0.0]
        self.data.qvel[self._box_qvel] = 0.0
        # Lower the gripper by moving the mocap target and letting the weld pull the arm there
        # (the base stands at the origin facing +x, so base frame = world frame).
        mocap = int(self.model.body_mocapid[self.model.body("arm/robot0:mocap").id])
        self.data.mocap_pos[mocap, 2] = rng.uniform(*self.start_height)
        mujoco.mj_step(self.model, self.data, nstep=_SKILL_ENV_SETTLE_STEPS)
        self.data.qvel[self._box_qvel] = 0.0

    def _task_observation(self) -> np.ndarray:
        return self.object_features() if self.observe_object else np.zeros(0)

    def object_features(self) -> np.ndarray:
        """The box's 6 features (observation entries 6-11 with ``observe_object``), a new array."""
        return object_features(self.robot, self.model, self.data, self._box_object)

    def box_position(self) -> np.ndarray:
        """World x-y-z of the box centre, metres (a new array)."""
        return self.data.qpos[self._box_qpos][:3].copy()

    def skill_input(self) -> np.ndarray:
        """What phi and the discriminator see (see "Skill input" in the class docstring)."""
        # The base stands at the world origin facing +x, so base frame = world frame here.
        box = self.data.qpos[self._box_qpos][:3]
        grip = self.robot.grip_position(self.data)
        if self.skill_input_name == "objects":
            return np.concatenate((box, grip))
        if self.skill_input_name == "box":
            return box[:2].copy()
        return grip.copy()

    def _extra_info(self) -> dict[str, Any]:
        box = self.box_position()
        return {
            "box_xy": box[:2].copy(),
            "box_pos": box,
            "grip_pos": self.robot.grip_position(self.data).copy(),
            "box_on_table": bool(box[2] > FETCH_TABLE_TOP),
        }
