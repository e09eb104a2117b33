"""Skill primitives: reward-free skills pi(a | s, z) for each robot, learnt with METRA.

``primitives.load("ant")`` returns the shipped, frozen primitive (a :class:`SkillPolicy`);
``python -m primitives.train`` trains new ones and ``python -m primitives.evaluate`` measures
their coverage. The objective terms live in :mod:`primitives.objectives`, the fused update in
:mod:`primitives.agent`, the configuration in :mod:`primitives.config`.
"""

from primitives.policy import SkillPolicy, load, shipped_weights

__all__ = ["SkillPolicy", "load", "shipped_weights"]
