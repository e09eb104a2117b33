"""Arenas: the static world that robots and task objects are attached to."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from coopskill_envs.core.robot import WORLD_COLLISION_BIT

#: Physics timestep of every floor task, seconds (Gymnasium ``Ant-v5``'s).
FLOOR_TIMESTEP = 0.01
#: Physics timestep of the table tasks, seconds (Gymnasium-Robotics Fetch's).
TABLE_TIMESTEP = 0.002
#: Half-size of the floor plane, metres.
FLOOR_HALF_SIZE = 40.0


def floor_arena(*, view_radius: float) -> mujoco.MjSpec:
    """An infinite-looking checker floor with a light and an ``overview`` camera.

    Args:
        view_radius: radius of the region the ``overview`` camera must show, metres.
    """
    spec = _world("coopskill_floor", timestep=FLOOR_TIMESTEP)
    # RK4 as in Gymnasium's ant.xml, so the ant behaves as in Ant-v5.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    distance = 1.6 * view_radius + 3.0
    pitch = np.deg2rad(55.0)
    spec.worldbody.add_camera(
        name="overview",
        pos=[0.0, -distance * np.cos(pitch), distance * np.sin(pitch)],
        xyaxes=[1, 0, 0, 0, np.sin(pitch), np.cos(pitch)],
        fovy=45.0,
    )
    return spec


def table_arena(
    *,
    table_center: Sequence[float],
    table_half_size: Sequence[float],
    view_distance: float,
    timestep: float = TABLE_TIMESTEP,
) -> mujoco.MjSpec:
    """The floor with a static table (a box named ``table``) and an ``overview`` camera.

    The camera looks at the table from beyond its +x edge, so robots placed at its -x edge face it.
    The integrator is MuJoCo's default (semi-implicit Euler), as in Gymnasium-Robotics' Fetch tasks.

    Args:
        table_center: x-y of the table's centre, metres (its top is at ``2 * table_half_size[2]``).
        table_half_size: half extents of the table box (x, y, z), metres.
        view_distance: distance from the table-top centre to the ``overview`` camera, metres.
        timestep: physics timestep, seconds.
    """
    center = np.asarray(table_center, dtype=np.float64)
    half = np.asarray(table_half_size, dtype=np.float64)
    if center.shape != (2,) or half.shape != (3,) or not (half > 0).all():
        raise ValueError(
            f"table_center must be (x, y) and table_half_size 3 positive numbers, got "
            f"{center.tolist()} and {half.tolist()}"
        )
    spec = _world("coopskill_table", timestep=timestep)
    spec.add_material(name="table", rgba=[0.93, 0.93, 0.93, 1.0], specular=0.0, shininess=0.5)
    spec.worldbody.add_geom(
        name="table", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[center[0], center[1], half[2]],
        size=half, material="table", contype=WORLD_COLLISION_BIT, conaffinity=WORLD_COLLISION_BIT,
    )
    top = 2.0 * half[2]
    pitch = np.deg2rad(50.0)
    spec.worldbody.add_camera(
        name="overview",
        pos=[center[0] + view_distance * np.cos(pitch), center[1], top + view_distance * np.sin(pitch)],
        xyaxes=[0, 1, 0, -np.sin(pitch), 0, np.cos(pitch)],
        fovy=45.0,
    )
    return spec


def _world(name: str, *, timestep: float) -> mujoco.MjSpec:
    """An empty world: sky, checker floor and a sun, with offscreen buffers for rendering."""
    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = timestep
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1080

    spec.add_texture(
        name="skybox", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.6, 0.75, 0.9], rgb2=[0.1, 0.1, 0.15],
        width=256, height=256,
    )
    spec.add_texture(
        name="checker", type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.25, 0.3, 0.35], rgb2=[0.4, 0.45, 0.5],
        width=256, height=256,
    )
    floor_material = spec.add_material(name="floor", reflectance=0.1, texrepeat=[1, 1])
    floor_material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "checker"
    floor_material.texuniform = True

    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[FLOOR_HALF_SIZE, FLOOR_HALF_SIZE, 0.1],
        material="floor", contype=WORLD_COLLISION_BIT, conaffinity=WORLD_COLLISION_BIT, condim=3,
    )
    spec.worldbody.add_light(
        name="sun", pos=[0, 0, 10], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.8, 0.8, 0.8], specular=[0.1, 0.1, 0.1], castshadow=True,
    )
    return spec


def add_goal_marker(spec: mujoco.MjSpec, name: str, *, radius: float, rgba: list[float]) -> None:
    """A flat disc that only renders (no collision, no mass); moved per episode via its site pos."""
    spec.worldbody.add_site(
        name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[radius, 0.005, 0.0],
        pos=[0.0, 0.0, 0.005], rgba=rgba, group=0,
    )
