"""The env layer shared by every task: the PettingZoo base class and its errors."""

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
