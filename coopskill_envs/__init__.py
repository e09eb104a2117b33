"""coopskill-envs: cooperative multi-robot MuJoCo tasks with sparse goal rewards.

Every task is a PettingZoo `ParallelEnv` with a versioned module (``two_ant_reach_v0``) that
exports ``parallel_env``, ``env`` (AEC) and ``raw_env``. :func:`list_envs` names them; where the
installed PettingZoo has a registry, they are registered there as ``coopskill/<name>-v<N>``.
Importing the package registers them, and the skill envs (`coopskill_envs.skill_envs`), by name
only: a task's module, or a robot's, is imported when it is first asked for
(``coopskill_envs.two_ant_reach_v0``, :func:`load_env_module`, a registry's ``make``).

This package depends on no trainer: importing it loads neither torch, Stable-Baselines3 nor
:mod:`baselines`. The skill-hierarchy envs (``coopskill/<Task>Skills-v0``) and the SB3 adapters
are registered and defined by :mod:`baselines`, which builds on this package.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
from types import ModuleType

from coopskill_envs.core.errors import RetiredEnvError, UnknownEnvError

__version__ = "0.1.0"

#: Retired task versions and their successors: their modules' entry points raise an error naming
#: the successor, and they are left out of the public tasks.
_RETIRED_ENV_MODULES = {
    "two_ant_bar_push_v0": "two_ant_bar_push_v1",
    "two_manipulator_bar_push_v0": "two_manipulator_bar_push_v1",
    "two_manipulator_bar_push_v1": "two_manipulator_bar_push_v2",
    "two_ant_bar_push_v1": "two_ant_bar_push_v2",
}

#: Public tasks: every versioned module ``<task>_v<N>`` of this package, by name. A new task is
#: its module in `coopskill_envs.tasks` plus its versioned module here; it then joins the
#: registries, the test suite and the env cards without being listed anywhere else.
_ENV_MODULES = tuple(sorted(
    info.name for info in pkgutil.iter_modules(__path__)
    if not info.ispkg and info.name not in _RETIRED_ENV_MODULES
    and re.fullmatch(r"[a-z0-9_]+_v\d+", info.name)
))

#: Registry namespace used with PettingZoo's (and Gymnasium's) registries.
NAMESPACE = "coopskill"


def list_envs() -> list[str]:
    """Names of the public tasks, e.g. ``["two_ant_reach_v0", ...]``."""
    return list(_ENV_MODULES)


def check_env_name(name: str) -> str:
    """``name`` itself if it names a public task; else an `UnknownEnvError` (a ValueError) listing them."""
    if name in _RETIRED_ENV_MODULES:
        raise RetiredEnvError(name, _RETIRED_ENV_MODULES[name])
    if name not in _ENV_MODULES:
        raise UnknownEnvError(name, _ENV_MODULES)
    return name


def load_env_module(name: str) -> ModuleType:
    """The versioned module of a task (``parallel_env``, ``env``, ``raw_env``)."""
    return importlib.import_module(f"{__name__}.{check_env_name(name)}")


def _task_classes() -> dict[str, type]:
    """Every task class that names itself (``class ...(MultiRobotEnv, name=...)``), by that name."""
    from coopskill_envs.core.multi_robot_env import MultiRobotEnv

    for module in pkgutil.iter_modules(importlib.import_module(f"{__name__}.tasks").__path__):
        importlib.import_module(f"{__name__}.tasks.{module.name}")
    classes, pending = {}, list(MultiRobotEnv.__subclasses__())
    while pending:
        cls = pending.pop()
        pending.extend(cls.__subclasses__())
        # Only a class statement with ``name=`` gives the class its own metadata with a name.
        if cls.__module__.startswith(f"{__name__}.tasks.") and "name" in vars(cls).get("metadata", {}):
            classes[cls.metadata["name"]] = cls
    return classes


def task_class(name: str) -> type:
    """The task class named ``name``, of a current version or of a retired one.

    A retired version's public module raises `RetiredEnvError`; its class is kept in its task
    module so that its dynamics stay reproducible (pinned digests, measured figures).
    """
    classes = _task_classes()
    if name not in classes:
        raise UnknownEnvError(name, sorted(classes))
    return classes[name]


def retired_envs() -> list[str]:
    """The retired versions whose task classes are kept (`task_class` makes them)."""
    return sorted(set(_task_classes()) - set(list_envs()))


def registry_id(name: str) -> str:
    """The registry id of a task: ``two_ant_reach_v0`` -> ``coopskill/two_ant_reach-v0``."""
    base, _, version = name.rpartition("_v")
    return f"{NAMESPACE}/{base}-v{version}"


def _register_with_pettingzoo() -> None:
    try:
        from pettingzoo import parallel_registry, register
    except ImportError:  # PettingZoo before 1.27 has no registry
        return
    for name in _ENV_MODULES:
        env_id = registry_id(name)
        if env_id not in parallel_registry:
            module = f"{__name__}.{name}"
            register("parallel", env_id, entry_point=f"{module}:parallel_env")
            register("aec", env_id, entry_point=f"{module}:env")


_register_with_pettingzoo()

from coopskill_envs.skill_envs import register_skill_envs  # noqa: E402

register_skill_envs()


def __getattr__(name: str) -> ModuleType:
    # A versioned module loads when it is first asked for (PEP 562), as the registries' string
    # entry points load it when its env is made: importing the package, or one of its modules,
    # imports no task.
    if name in _ENV_MODULES:
        return load_env_module(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_ENV_MODULES})


__all__ = ["NAMESPACE", "check_env_name", "list_envs", "load_env_module", "registry_id", "retired_envs",
           "task_class", *_ENV_MODULES]
