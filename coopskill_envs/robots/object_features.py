"""What an object-aware primitive sees of the object it pushes: 6 numbers after its proprioception.

A robot's proprioception says nothing about the object, so a primitive that sees only it can
push only along open-loop paths (docs/skills.md: the shipped ``arm.pt`` covers 9 box cells
against 8 for random actions). An object-aware primitive also observes

| index | quantity | unit |
|---|---|---|
| 0-2 | the object's point nearest to the robot's reference point, minus that point | m |
| 3-5 | the velocity of that point of the object | m/s |

in the frame of the robot's proprioception. The reference point and the frame are the robot's
(:meth:`~coopskill_envs.core.robot.Robot.object_reference_point`,
:meth:`~coopskill_envs.core.robot.Robot.to_observation_frame`): the arm's grip site in its base
frame, the ant's torso centre in the world frame. The object is its body's box-shaped geoms (each
in its own frame, so that a sled whose geom carries the heading is read right; of several, as a
gate's posts and beam, the nearest point of any): a skill env's box or sled, or a bar-push task's
bar, for which the nearest point is the part of the bar this robot can push. One definition
serves both, :func:`object_features`, so a primitive learnt in its skill env acts unchanged on
the bar (`baselines.envs.hierarchy` builds these numbers from the task for a primitive whose
policy file records ``observation == OBJECT_OBSERVATION``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np

if TYPE_CHECKING:  # the robots' modules import this one for their skill envs
    from coopskill_envs.core.robot import Robot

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


class ObjectBoxes(NamedTuple):
    """An object body's id and its box geoms' ids in a compiled model, bound once
    (:func:`object_boxes`) by whoever reads its features at every step."""

    body: int
    """The body's id."""
    boxes: tuple[int, ...]
    """Its box-shaped geoms' ids (at least one)."""


def object_boxes(model: mujoco.MjModel, body: int) -> ObjectBoxes:
    """The box geoms of ``body`` in ``model``; a ValueError for a body without one. Geom ids and
    types are fixed at compilation, so the binding holds for the model's life (a sled that turns
    its geoms at reset moves them, it does not replace them)."""
    first, count = int(model.body_geomadr[body]), int(model.body_geomnum[body])
    boxes = [g for g in range(first, first + count) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
    if first < 0 or not boxes:
        raise ValueError(f"object body {model.body(body).name!r}: expected a box geom, got "
                         f"{'none' if first < 0 else mujoco.mjtGeom(model.geom_type[first]).name}")
    return ObjectBoxes(body, tuple(boxes))


def object_features(
    robot: Robot, model: mujoco.MjModel, data: mujoco.MjData, body: int | ObjectBoxes
) -> np.ndarray:
    """The ``(6,)`` features of the module docstring for ``robot`` and the box-shaped ``body``
    (its id, or its :func:`object_boxes`, which a caller at every step binds once).

    Read from ``geom_xpos``/``geom_xmat``/``cvel`` and the robot's reference point, which all
    describe the state at the start of the last physics substep, so position and velocity belong
    to one instant.
    """
    body, boxes = body if isinstance(body, ObjectBoxes) else object_boxes(model, body)
    reference = robot.object_reference_point(data)
    # A gate is several boxes (two posts, a beam): the nearest point of any of them.
    candidates = [
        nearest_point_on_box(data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3), model.geom_size[g],
                             reference)
        for g in boxes
    ]
    point = min(candidates, key=lambda p: float(np.dot(p - reference, p - reference)))
    velocity = np.empty(6)  # angular then linear, world axes, at the body's origin
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
    point_velocity = velocity[3:] + np.cross(velocity[:3], point - data.xpos[body])
    return np.concatenate((robot.to_observation_frame(point - reference),
                           robot.to_observation_frame(point_velocity)))


def task_object(task, robot: Robot) -> ObjectBoxes:
    """The :func:`object_boxes` of the object a task's arms push (its ``pushed_object`` body, e.g.
    the bar); a ValueError for a task that names none (``robot`` is the agent named in it)."""
    name = getattr(task, "pushed_object", None)
    if name is None:
        raise ValueError(f"task {type(task).__name__} names no pushed_object body, expected one for an "
                         f"object-aware primitive of agent {robot.name!r}")
    return object_boxes(task.model, task.model.body(name).id)


def task_object_features(task, robot: Robot, boxes: ObjectBoxes | None = None) -> np.ndarray:
    """:func:`object_features` of ``robot`` and the object a task's arms push (its
    :func:`task_object`, or ``boxes`` where the caller bound it once)."""
    return object_features(robot, task.model, task.data, task_object(task, robot) if boxes is None else boxes)


def object_aware_observation(
    task, robot: Robot, observation: np.ndarray, boxes: ObjectBoxes | None = None
) -> np.ndarray:
    """What an object-aware primitive of ``robot`` sees in ``task``: the proprioception (the first
    entries of the robot's task ``observation``), then :func:`task_object_features`."""
    features = task_object_features(task, robot, boxes)
    return np.concatenate((observation[: robot.proprioception_size], features))


__all__ = ["OBJECT_FEATURES_SIZE", "OBJECT_OBSERVATION", "PROPRIOCEPTION", "ObjectBoxes",
           "nearest_point_on_box", "object_aware_observation", "object_boxes", "object_features",
           "task_object", "task_object_features"]
