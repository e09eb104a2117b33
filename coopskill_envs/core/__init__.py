"""The env layer shared by every task: the PettingZoo base class, its errors, and the marks that
tie each fast path to its plain definition (`coopskill_envs.core.fast_paths`)."""

from coopskill_envs.core.errors import (
    ActionError,
    ResetError,
    ResetOptionError,
    ResetOptionTypeError,
    ResetTypeError,
    UnknownAgentError,
)
from coopskill_envs.core.multi_robot_env import MultiRobotEnv

__all__ = [
    "ActionError", "MultiRobotEnv", "ResetError", "ResetOptionError", "ResetOptionTypeError",
    "ResetTypeError", "UnknownAgentError",
]
