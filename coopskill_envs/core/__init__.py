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


def __getattr__(name: str):
    # The base class loads MuJoCo, Gymnasium and PettingZoo: only when it is asked for (PEP 562),
    # so that a light module of `core` (`checks`, `errors`, `files`) imports none of them.
    if name == "MultiRobotEnv":
        from coopskill_envs.core.multi_robot_env import MultiRobotEnv

        return MultiRobotEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ActionError", "MultiRobotEnv", "ResetError", "ResetOptionError", "ResetOptionTypeError",
    "ResetTypeError", "UnknownAgentError",
]
