"""What an object-aware arm primitive sees of the object it pushes: 6 numbers in its base frame.

The arm's proprioception says nothing about the object, so a primitive that sees only it can
push only along open-loop gripper paths (docs/skills.md: the shipped ``arm.pt`` covers 9 box
cells against 8 for random actions). An object-aware primitive also observes

| index | quantity | unit |
|---|---|---|
| 0-2 | the object's point nearest to the grip site, minus the grip site | m |
| 3-5 | the velocity of that point of the object | m/s |

both turned into the arm's base frame (as its proprioception). The object is one box-shaped geom
(its body's first geom): the skill env's 5 cm box, or a bar-push task's bar, for which the nearest
point is the one the arm can push. One definition serves both, :func:`object_features`, so a
primitive learnt with the box acts unchanged on the bar (`baselines.hierarchy` builds these
numbers from the task for a primitive whose policy file records
``observation == OBJECT_OBSERVATION``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:  # the arm's module imports this one for its skill env
    from coopskill_envs.robots.fetch import Fetch

#: Number of object features appended to the proprioception.
OBJECT_FEATURES_SIZE = 6
#: The observation kind a policy file records for proprioception followed by object features.
OBJECT_OBSERVATION = "proprioception+object"
#: The observation kind of a primitive that sees its proprioception only.
PROPRIOCEPTION = "proprioception"


def nearest_point_on_box(
    center: np.ndarray, rotation: np.ndarray, half_size: np.ndarray, point: np.ndarray
) -> np.ndarray:
    """The point of a solid box nearest to ``point`` (``point`` itself if inside), world frame.

    Args:
        center: the box's centre, ``(3,)``.
        rotation: its orientation, world-from-box, ``(3, 3)``.
        half_size: its half extents along its own axes, ``(3,)``.
        point: the query point, ``(3,)``.
    """
    local = (np.asarray(point, dtype=np.float64) - center) @ rotation
    return center + rotation @ np.clip(local, -np.asarray(half_size), np.asarray(half_size))


def object_features(robot: Fetch, model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    """The ``(6,)`` features of the module docstring for ``robot`` and the box-shaped ``body``.

    Read from ``xpos``/``xmat``/``cvel`` and the grip sensor, which all describe the state at the
    start of the last physics substep, so position and velocity belong to one instant.
    """
    geom = int(model.body_geomadr[body])
    if geom < 0 or model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX:
        raise ValueError(f"object body {model.body(body).name!r}: expected a box geom as its first "
                         f"geom, got {'none' if geom < 0 else mujoco.mjtGeom(model.geom_type[geom]).name}")
    center = data.xpos[body]
    grip = robot.grip_position(data)
    point = nearest_point_on_box(center, data.xmat[body].reshape(3, 3), model.geom_size[geom], grip)
    velocity = np.empty(6)  # angular then linear, world axes, at the body's origin
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
    point_velocity = velocity[3:] + np.cross(velocity[:3], point - center)
    return np.concatenate((robot.to_base_direction(point - grip), robot.to_base_direction(point_velocity)))


def task_object_features(task, robot: Fetch) -> np.ndarray:
    """:func:`object_features` of ``robot`` and the object a task's arms push (its
    ``pushed_object`` body, e.g. the bar); a ValueError for a task that names none."""
    name = getattr(task, "pushed_object", None)
    if name is None:
        raise ValueError(f"task {type(task).__name__} names no pushed_object body, expected one for an "
                         f"object-aware primitive of agent {robot.name!r}")
    return object_features(robot, task.model, task.data, task.model.body(name).id)


__all__ = ["OBJECT_FEATURES_SIZE", "OBJECT_OBSERVATION", "PROPRIOCEPTION", "nearest_point_on_box",
           "object_features", "task_object_features"]
