"""Skill primitives: reward-free skills pi(a | s, z) for each robot, learnt with METRA.

``primitives.load("ant")`` returns the shipped, frozen primitive (a :class:`SkillPolicy`);
``python -m primitives.train`` trains new ones and ``python -m primitives.evaluate`` measures
their coverage. The objective terms live in :mod:`primitives.objectives`, the fused update in
:mod:`primitives.agent`, the configuration in :mod:`primitives.config`, the file formats and the
shipped weights' checksums in :mod:`primitives.checkpoint`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from primitives.policy import SkillPolicy, load, shipped_weights

__all__ = ["SkillPolicy", "load", "shipped_weights"]


def __getattr__(name: str):
    # Imported on first use, so that `python -m primitives.<module>` does not import that module
    # twice (the package would import it through primitives.policy first) and `import primitives`
    # alone stays free of torch.
    if name in __all__:
        from primitives import policy

        return getattr(policy, name)
    raise AttributeError(f"module 'primitives' has no attribute {name!r}")
