"""coopskill-envs: cooperative multi-robot MuJoCo tasks with sparse goal rewards.

Every task is a PettingZoo `ParallelEnv` with a versioned module (``two_ant_reach_v0``) that
exports ``parallel_env``, ``env`` (AEC) and ``raw_env``. :func:`list_envs` names them; where the
installed PettingZoo has a registry, they are registered there as ``coopskill/<name>-v<N>``.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__version__ = "0.1.0"

#: Public tasks, by versioned module name. A new task joins the test suite by being listed here.
_ENV_MODULES = ("two_ant_reach_v0", "two_ant_bar_push_v0", "two_manipulator_bar_push_v1")

#: Retired task versions and their successors: their modules' entry points raise an error naming it.
_RETIRED_ENV_MODULES = {"two_manipulator_bar_push_v0": "two_manipulator_bar_push_v1"}

#: Registry namespace used with PettingZoo's (and Gymnasium's) registries.
NAMESPACE = "coopskill"


def list_envs() -> list[str]:
    """Names of the public tasks, e.g. ``["two_ant_reach_v0", ...]``."""
    return list(_ENV_MODULES)


def load_env_module(name: str) -> ModuleType:
    """The versioned module of a task (``parallel_env``, ``env``, ``raw_env``)."""
    if name in _RETIRED_ENV_MODULES:
        from coopskill_envs.core.errors import RetiredEnvError

        raise RetiredEnvError(name, _RETIRED_ENV_MODULES[name])
    if name not in _ENV_MODULES:
        raise ValueError(f"unknown env {name!r}, expected one of {list(_ENV_MODULES)}")
    return importlib.import_module(f"{__name__}.{name}")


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


def hierarchy_env_id(name: str) -> str:
    """Gymnasium id of a task's skill-hierarchy env:
    ``two_ant_reach_v0`` -> ``coopskill/TwoAntReachSkills-v0``."""
    base, _, version = name.rpartition("_v")
    return f"{NAMESPACE}/{''.join(part.capitalize() for part in base.split('_'))}Skills-v{version}"


def _register_hierarchy_envs() -> None:
    import gymnasium

    for name in _ENV_MODULES:
        env_id = hierarchy_env_id(name)
        if env_id not in gymnasium.registry:
            # A string entry point: torch and the primitives load only when the env is made.
            gymnasium.register(
                env_id, entry_point="baselines.hierarchy:SkillHierarchyEnv", kwargs={"task": name}
            )


_register_with_pettingzoo()
_register_hierarchy_envs()

from coopskill_envs.skill_envs import register_skill_envs  # noqa: E402

register_skill_envs()

for _name in _ENV_MODULES:
    globals()[_name] = load_env_module(_name)
del _name

__all__ = ["NAMESPACE", "hierarchy_env_id", "list_envs", "load_env_module", "registry_id", *_ENV_MODULES]
