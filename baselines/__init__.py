"""Baselines on the coopskill tasks: the hierarchical skill env and its trainers.

From the bottom up (docs/index.md "Layout"; `tests/test_layering.py` checks the order):

* :mod:`baselines.run`: the run layer: files, episodes, checkpoints, evaluation, the `Method`
  contract of the comparison.
* :mod:`baselines.envs`: the tasks wrapped for the trainers, `SkillHierarchyEnv` (a task driven
  through frozen skill primitives) among them.
* :mod:`baselines.sac`, :mod:`baselines.ppo`: the algorithms' parts.
* the methods, one module each: ``python -m baselines.hier_her`` (SAC + HER over skills, the main
  job), ``flat_her``, ``flat_marl``, ``mappo``, ``ippo``, ``random_skills``, ``rllib_ppo``; then
  ``python -m baselines.compare`` and ``python -m baselines.play`` (`coopskill_envs.play` with
  Stable-Baselines3 models as policies).

Importing :mod:`baselines` registers one Gymnasium id per task for its skill-hierarchy env
(:func:`hierarchy_env_id`). The env layer (:mod:`coopskill_envs`) knows nothing of them: it
depends on no trainer. ``gymnasium.make("baselines:coopskill/TwoAntReachSkills-v0")`` imports
this package first, the way Gymnasium's ``module:id`` syntax intends.

The modules that moved into the folders are not importable by their former names
(`baselines.run.MOVED_MODULES`): a checkpoint or model saved before the move no longer loads, and
the loaders' error names the module it moved to.
"""

from __future__ import annotations

import gymnasium

import coopskill_envs
from baselines.run import MOVED_MODULES, moved_module_error


def __getattr__(name: str):
    # `from baselines import sac_her` (not `import baselines.sac_her`, which Python answers itself,
    # "No module named 'baselines.sac_her'"): the error names the module it became.
    if f"{__name__}.{name}" in MOVED_MODULES:
        raise moved_module_error(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
