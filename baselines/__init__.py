"""Baselines on the coopskill tasks: the hierarchical skill env and its trainers.

* :mod:`baselines.hierarchy`: `SkillHierarchyEnv`, a task driven through frozen skill primitives.
* ``python -m baselines.hier_her``: SAC + HER over skills (the main job).
"""
