"""Robot models, composed into scenes with `mujoco.MjSpec` under a per-agent name prefix.

Each module of this package that defines a robot kind holds the whole kind: the robot class,
its single-robot skill env (a `coopskill_envs.core.skill_env.SingleRobotSkillEnv`) and its
``SPEC`` (a `RobotSpec`, whose ``skill_env_entry_point`` names that class).
:func:`robot_specs` finds the specs, so a new robot kind is one module here, plus its shipped
weights and the line that registers its skill env (`coopskill_envs.skill_envs.SKILL_ENVS`, which
registers without importing the robots).
"""

from __future__ import annotations

import functools

from coopskill_envs.core.discovery import find_exports
from coopskill_envs.core.robot import Robot
from coopskill_envs.core.robot_spec import RobotSpec


# The robot modules are imported here only, when the specs are first asked for: each holds a skill
# env and its robot class, both on `core` (the task loop, the Robot base); nothing in `core`
# imports this package.
@functools.cache
def _specs() -> dict[str, RobotSpec]:
    return find_exports(__name__, __path__, "SPEC", accept=lambda spec: isinstance(spec, RobotSpec),
                        key=lambda spec: spec.kind, what="robot kind")


def robot_specs() -> dict[str, RobotSpec]:
    """Every robot kind's spec, by kind (``{"ant": ..., "arm": ...}``), from the modules' ``SPEC``."""
    return dict(_specs())


def robot_spec(kind: str) -> RobotSpec:
    """The spec of the robot kind ``kind``; a ValueError naming the known kinds otherwise."""
    specs = _specs()
    if kind not in specs:
        raise ValueError(f"unknown robot {kind!r}, expected one of {sorted(specs)}")
    return specs[kind]


__all__ = ["Robot", "RobotSpec", "robot_spec", "robot_specs"]
