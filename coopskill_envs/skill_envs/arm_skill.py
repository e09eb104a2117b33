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
(`baselines.hierarchy`) computes them for the bar with the same function, so that a primitive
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

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import mujoco
import numpy as np

from coopskill_envs.arenas import table_arena
from coopskill_envs.core.checks import check_non_negative
from coopskill_envs.robots.base import OBJECT_CONAFFINITY, WORLD_COLLISION_BIT
from coopskill_envs.robots.fetch import (
    FETCH_FRAME_SKIP,
    FETCH_HOME,
    FETCH_TABLE_TOP,
    FETCH_TIMESTEP,
    FETCH_WORKSPACE,
    Fetch,
    fetch_table_layout,
)
from coopskill_envs.robots.object_features import OBJECT_FEATURES_SIZE, object_features
from coopskill_envs.skill_envs.base import SingleRobotSkillEnv

#: Half-size of the box (FetchPush's block), metres; its mass, kg.
BOX_HALF_SIZE = 0.025
BOX_MASS = 2.0
#: Table extent along the base x axis and across it, metres.
_TABLE_DEPTH, _TABLE_WIDTH = 0.6, 0.8

SKILL_INPUTS = ("objects", "box", "gripper")
#: Physics steps (2 ms each) that the lowered gripper is given to settle at reset.
_SETTLE_STEPS = 100


class ArmSkillEnv(SingleRobotSkillEnv):
    """A lone Fetch arm with a box for reward-free skill discovery; see the module docstring."""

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
        if skill_input not in SKILL_INPUTS:
            raise ValueError(f"skill_input must be one of {SKILL_INPUTS}, got {skill_input!r}")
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
        mujoco.mj_step(self.model, self.data, nstep=_SETTLE_STEPS)
        self.data.qvel[self._box_qvel] = 0.0

    def _task_observation(self) -> np.ndarray:
        return self.object_features() if self.observe_object else np.zeros(0)

    def object_features(self) -> np.ndarray:
        """The box's 6 features (observation entries 6-11 with ``observe_object``), a new array."""
        return object_features(self.robot, self.model, self.data, self._box_body)

    def box_position(self) -> np.ndarray:
        """World x-y-z of the box centre, metres (a new array)."""
        return self.data.qpos[self._box_qpos][:3].copy()

    def skill_input(self) -> np.ndarray:
        """What phi and the discriminator see (see "Skill input" in the module docstring)."""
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
