"""Baselines on the coopskill tasks: the hierarchical skill env and its trainers.

* :mod:`baselines.envs.hierarchy`: `SkillHierarchyEnv`, a task driven through frozen skill primitives.
* ``python -m baselines.hier_her``: SAC + HER over skills (the main job).
* :mod:`baselines.envs.vector_sb3`: `BatchedVecEnv`, the batched tasks as a Stable-Baselines3 `VecEnv`.
* ``python -m baselines.play``: `coopskill_envs.play` with Stable-Baselines3 models as policies.

Importing :mod:`baselines` registers one Gymnasium id per task for its skill-hierarchy env
(:func:`hierarchy_env_id`). The env layer (:mod:`coopskill_envs`) knows nothing of them: it
depends on no trainer. ``gymnasium.make("baselines:coopskill/TwoAntReachSkills-v0")`` imports
this package first, the way Gymnasium's ``module:id`` syntax intends.
"""

from __future__ import annotations

import gymnasium

import coopskill_envs


def hierarchy_env_id(name: str) -> str:
    """Gymnasium id of a task's skill-hierarchy env:
    ``two_ant_reach_v0`` -> ``coopskill/TwoAntReachSkills-v0``."""
    base, _, version = name.rpartition("_v")
    capitalized = "".join(part.capitalize() for part in base.split("_"))
    return f"{coopskill_envs.NAMESPACE}/{capitalized}Skills-v{version}"


def register_hierarchy_envs() -> None:
    """Register every task's skill-hierarchy env with Gymnasium (idempotent)."""
    for name in coopskill_envs.list_envs():
        env_id = hierarchy_env_id(name)
        if env_id not in gymnasium.registry:
            # A string entry point: torch and the primitives load only when the env is made.
            gymnasium.register(
                env_id, entry_point="baselines.envs.hierarchy:SkillHierarchyEnv", kwargs={"task": name}
            )


register_hierarchy_envs()

__all__ = ["hierarchy_env_id", "register_hierarchy_envs"]
