"""Robot models, composed into scenes with `mujoco.MjSpec` under a per-agent name prefix."""

from coopskill_envs.robots.ant import Ant
from coopskill_envs.robots.base import Robot

__all__ = ["Ant", "Robot"]
