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
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys

import gymnasium

import coopskill_envs

#: Modules that moved into the folders, old name -> new. A checkpoint or model saved before the
#: move names its classes by the old module (pickle and SB3's saved data store classes by
#: reference: the HER buffer's class, a config's, an episode record's), so the old names still
#: import, as the modules they became.
MOVED_MODULES = {
    "baselines.evaluation": "baselines.run.evaluation", "baselines.eval_worker": "baselines.run.eval_worker",
    "baselines.progress": "baselines.run.progress", "baselines.method": "baselines.run.method",
    "baselines.goal_env": "baselines.envs.goal_env", "baselines.hierarchy": "baselines.envs.hierarchy",
    "baselines.vector_sb3": "baselines.envs.vector_sb3",
    "baselines.env_process": "baselines.envs.env_process",
    "baselines.sac_her": "baselines.sac.sac_her", "baselines.fused_sac": "baselines.sac.fused_sac",
    "baselines.her": "baselines.sac.her", "baselines.lean_updates": "baselines.sac.lean_updates",
    "baselines.precision": "baselines.sac.precision", "baselines.torchrl_ppo": "baselines.ppo.torchrl_ppo",
}


class _MovedModuleFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports a name of `MOVED_MODULES` as the module it moved to (the same module object)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED_MODULES:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return importlib.import_module(MOVED_MODULES[spec.name])

    def exec_module(self, module) -> None:
        pass  # the module it moved to has run already


if not any(isinstance(finder, _MovedModuleFinder) for finder in sys.meta_path):
    sys.meta_path.append(_MovedModuleFinder())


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

__all__ = ["MOVED_MODULES", "hierarchy_env_id", "register_hierarchy_envs"]
