"""The contract every robot model follows, so that tasks compose robots without knowing their insides.

A robot is attached to a scene `mujoco.MjSpec` under a name prefix (``ant_0/``), then bound to the
compiled `mujoco.MjModel`: binding resolves every name once into index arrays, so that the per-step
work (reading proprioception, writing the action) is array indexing only.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium
import mujoco
import numpy as np

from coopskill_envs.core.robot_spec import RobotSpec

#: Collision bit shared by the floor, the table and the objects; every robot touches it.
WORLD_COLLISION_BIT = 1


def robot_collision_bits(index: int) -> tuple[int, int]:
    """Return ``(contype, conaffinity)`` for the robot with this index.

    Robot ``i`` owns bit ``2 + i``: its geoms carry that bit and the world bit in ``contype`` and
    every *other* robot's bit in ``conaffinity``. Two robots collide with each other and with the
    world, while a robot's own limbs do not collide among themselves (the convention the single-ant
    model assumes: its geoms have ``conaffinity="0"``).
    """
    if not 0 <= index < 8:
        raise ValueError(f"robot index must be in [0, 8), got {index}")
    own_bit = 1 << (index + 1)
    all_robot_bits = sum(1 << (i + 1) for i in range(8))
    return WORLD_COLLISION_BIT | own_bit, all_robot_bits & ~own_bit


#: ``conaffinity`` for world objects (bars, boxes): they touch the floor and every robot.
OBJECT_CONAFFINITY = WORLD_COLLISION_BIT | sum(1 << (i + 1) for i in range(8))


@dataclass(frozen=True)
class SensingGather:
    """Robots' proprioception and x-y as gathers from their *sensing source*, the array
    ``[qpos, qvel, sensordata, constants]`` of one `MjData` (`Robot.sensing_gather`): robot ``i``'s
    proprioception is ``source[proprioception_plus[i]] - source[proprioception_minus[i]]``, its
    x-y ``source[positions[i]]``, bit for bit the numbers of its `Robot.proprioception` and
    `Robot.position` (for finite values, up to the sign of a zero)."""

    proprioception_plus: np.ndarray
    """``(n, proprioception_size)`` indices into the source."""
    proprioception_minus: np.ndarray
    """``(n, proprioception_size)`` indices into the source (a zero constant where nothing is
    subtracted)."""
    positions: np.ndarray
    """``(n, 2)`` indices into the source."""
    constants: tuple[float, ...]
    """The numbers after ``sensordata`` in the source; the first is 0.0."""


class Robot(abc.ABC):
    """One robot in a scene: model building, binding to the compiled model, control and sensing.

    Args:
        name: the agent name, also the prefix of every element of the robot (``name + "/"``).
        index: the robot's index in the scene; it selects its collision bit.
        base_pos: where the robot's base frame is placed in the world, metres.
        base_yaw: rotation of the base frame about the world z axis, radians.
    """

    #: What the layers above know of this kind of robot (skill env, coverage, primitives, ...).
    spec: ClassVar[RobotSpec]
    #: Length of an action; every robot's actions are normalised to [-1, 1].
    action_size: int = 0
    #: Length of :meth:`proprioception`.
    proprioception_size: int = 0

    def __init__(
        self, name: str, *, index: int, base_pos: Sequence[float], base_yaw: float = 0.0
    ) -> None:
        self.name = name
        self.index = index
        self.base_pos = np.asarray(base_pos, dtype=np.float64)
        self.base_yaw = float(base_yaw)
        self._bound = False
        self._action_space = gymnasium.spaces.Box(-1.0, 1.0, (self.action_size,), np.float32)

    @property
    def kind(self) -> str:
        """The robot's kind, ``spec.kind``: which skill primitive fits it (``primitives.load(kind)``)."""
        return self.spec.kind

    @property
    def prefix(self) -> str:
        return f"{self.name}/"

    # --- model building -----------------------------------------------------------------------
    @abc.abstractmethod
    def attach(self, scene: mujoco.MjSpec) -> None:
        """Add the robot's bodies, joints and actuators to ``scene`` under :attr:`prefix`."""

    # --- binding ------------------------------------------------------------------------------
    @abc.abstractmethod
    def bind(self, model: mujoco.MjModel) -> None:
        """Resolve names to index arrays in the compiled ``model``; called once per env."""

    # --- per-episode --------------------------------------------------------------------------
    @abc.abstractmethod
    def reset(
        self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator
    ) -> None:
        """Write the robot's initial state into ``data`` (before `mj_forward`)."""

    # --- per-step -----------------------------------------------------------------------------
    @property
    def action_space(self) -> gymnasium.spaces.Box:
        """The agent's action space, ``Box(-1, 1, (action_size,), float32)``; the same object on
        every call."""
        return self._action_space

    @classmethod
    def proprioception_reader(
        cls, robots: Sequence[Robot]
    ) -> Callable[[mujoco.MjData], np.ndarray]:
        """A function of ``data`` that returns the :meth:`proprioception` of every one of
        ``robots`` (bound, all of this class) as the rows of one ``(n, proprioception_size)``
        array, made once per env. A subclass reads all robots with a few array operations."""
        robots = list(robots)
        return lambda data: np.stack([robot.proprioception(data) for robot in robots])

    @classmethod
    def position_reader(cls, robots: Sequence[Robot]) -> Callable[[mujoco.MjData], list[float]]:
        """A function of ``data`` that returns the :meth:`position` of every one of ``robots``
        (bound, all of this class) as one flat list ``[x0, y0, x1, y1, ...]``, made once per env."""
        robots = list(robots)
        return lambda data: [v for robot in robots for v in robot.position(data).tolist()]

    @classmethod
    def sensing_reader(cls, robots: Sequence[Robot]) -> Callable[[mujoco.MjData], list[float]]:
        """A function of ``data`` that returns what `position_reader` and then
        `proprioception_reader` read of every one of ``robots`` (bound, all of this class), as one
        flat list of Python floats ``[x0, y0, x1, y1, ..., proprioception 0, proprioception 1,
        ...]``, made once per env; a subclass reads both at once."""
        read_positions, read_proprioception = cls.position_reader(robots), cls.proprioception_reader(robots)
        return lambda data: read_positions(data) + read_proprioception(data).ravel().tolist()

    @classmethod
    def sensing_gather(cls, robots: Sequence[Robot], model: mujoco.MjModel) -> SensingGather | None:
        """The :meth:`proprioception` and :meth:`position` of every one of ``robots`` (bound, all of
        this class) as differences of entries of their *sensing source* (see `SensingGather`),
        for robots whose sensing needs no arithmetic beyond that, so that a task can gather whole
        observations in one go; ``None`` (the default) where it does (a change of frame): a task
        then uses `sensing_reader`."""
        return None

    @classmethod
    def action_writer(
        cls, robots: Sequence[Robot]
    ) -> Callable[[mujoco.MjData, np.ndarray], None]:
        """A function of ``(data, actions)`` that does :meth:`apply_action` for every one of
        ``robots`` (bound, all of this class), ``actions`` being their validated actions as the
        rows of one array; made once per env. A subclass writes all robots at once."""
        robots = list(robots)

        def write(data: mujoco.MjData, actions: np.ndarray) -> None:
            for robot, action in zip(robots, actions):
                robot.apply_action(data, action)

        return write

    @classmethod
    def info_reader(cls, robots: Sequence[Robot]) -> Callable[[mujoco.MjData], list[dict[str, Any]]]:
        """A function of ``data`` that returns the :meth:`info` of every one of ``robots`` (bound,
        all of this class), in their order, made once per env. A subclass reads all robots at once."""
        robots = list(robots)
        return lambda data: [robot.info(data) for robot in robots]

    @abc.abstractmethod
    def apply_action(self, data: mujoco.MjData, action: np.ndarray) -> None:
        """Write an action, already validated and clipped to :attr:`action_space`, into ``data``."""

    @abc.abstractmethod
    def proprioception(self, data: mujoco.MjData) -> np.ndarray:
        """The robot's own sensing, in the layout its single-robot skill env uses (a new array)."""

    @abc.abstractmethod
    def position(self, data: mujoco.MjData) -> np.ndarray:
        """World x-y position of the part that does the task (torso, gripper), a view."""

    def info(self, data: mujoco.MjData) -> dict[str, Any]:
        """The robot's own diagnostics, which a task puts in its agent's ``info`` (new objects, no
        views into ``data``); none by default."""
        return {}

    # --- what an object-aware primitive sees (`coopskill_envs.robots.object_features`) ---------
    def object_reference_point(self, data: mujoco.MjData) -> np.ndarray:
        """World x-y-z of the point an object's features are measured from (grip site, torso),
        at the same instant as ``data.xpos`` (the start of the last physics substep)."""
        raise NotImplementedError(f"robot kind {self.kind!r} has no object features")

    def to_observation_frame(self, world_vector: np.ndarray) -> np.ndarray:
        """A world-frame vector in the frame of this robot's proprioception (a new array)."""
        raise NotImplementedError(f"robot kind {self.kind!r} has no object features")

    # --- the heading frame (a primitive trained with ``frame="start_heading"``) ----------------
    def heading(self, data: mujoco.MjData) -> float:
        """The robot's yaw about the world's vertical, radians (0: facing +x); for robots whose
        spec has ``heading_frame`` (the ant)."""
        raise NotImplementedError(f"robot kind {self.kind!r} has no heading frame")

    @classmethod
    def to_heading_frame(cls, observations: np.ndarray, headings: np.ndarray) -> np.ndarray:
        """``observations`` ``(n, k)`` (the proprioception, perhaps then the object's features) as
        seen in the frame turned by each row's heading ``(n,)``, a new array; for robots whose
        spec has ``heading_frame``."""
        raise NotImplementedError(f"robot kind {cls.spec.kind!r} has no heading frame")

    def _require_bound(self) -> None:
        if not self._bound:
            raise RuntimeError(f"robot {self.name!r} is not bound to a compiled model yet")
