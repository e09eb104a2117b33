"""The Fetch arm of Gymnasium-Robotics' `FetchPush`, driven like `FetchPush` through a mocap weld.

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
:func:`coopskill_envs.robots.base.robot_collision_bits` (the arm touches the table, the task objects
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

import mujoco
import numpy as np

from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.robots.base import Robot, robot_collision_bits
from coopskill_envs.robots.spec import RobotSpec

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
    skill_env_entry_point="coopskill_envs.skill_envs.arm_skill:ArmSkillEnv",
    skill_env_max_steps=200,
    # CSD's object coverage: unique 0.1 m cells of the box's x-y.
    coverage_key="box_xy",
    coverage_cell=0.1,
    coverage_label="box x-y",
    # "metra_object" also observes the box (coopskill_envs.robots.object_features); the default
    # stays the proprioceptive one, which other results were measured with.
    primitives={"metra": "arm.pt", "metra_object": "arm_object.pt"},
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
        # [grip position - base, grip velocity], each turned into its base frame by the yaw only:
        # twelve numbers for two arms, where Python floats beat numpy's per-call overhead.
        constants = [
            (*robot._grip_sensors.tolist(), *robot._cos_sin, *robot._base_list) for robot in robots
        ]

        def read(data: mujoco.MjData) -> np.ndarray:
            s = data.sensordata.tolist()
            rows = []
            for p0, p1, p2, v0, v1, v2, cos, sin, bx, by, bz in constants:
                dx, dy, vx, vy = s[p0] - bx, s[p1] - by, s[v0], s[v1]
                rows.append((cos * dx + sin * dy, cos * dy - sin * dx, s[p2] - bz,
                             cos * vx + sin * vy, cos * vy - sin * vx, s[v2]))
            return np.array(rows)

        return read

    @classmethod
    def position_reader(cls, robots):
        index = np.concatenate([np.arange(r._grip_pos.start, r._grip_pos.start + 2) for r in robots])
        return lambda data: data.sensordata[index].tolist()

    def position(self, data: mujoco.MjData) -> np.ndarray:
        return data.sensordata[self._grip_pos][:2]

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
