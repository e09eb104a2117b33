"""The robots skills are learnt for: their specs, read from the env layer, and their shipped weights.

A robot kind is defined once, by the ``SPEC`` beside its class (`coopskill_envs.core.robot_spec`):
which skill env it trains in, what its coverage metric bins, which primitives are shipped for it.
"""

from __future__ import annotations

from pathlib import Path

from coopskill_envs.robots import RobotSpec, robot_spec, robot_specs
from primitives import checkpoint

#: Every robot kind's spec, by kind: the trainer's ``--robot`` choices.
ROBOTS: dict[str, RobotSpec] = robot_specs()


def weights_dir() -> Path:
    """The folder of the shipped weight files inside the package (the manifest's folder)."""
    return checkpoint.shipped_weights_dir()


def shipped_primitive(kind: str, objective: str | None = None) -> Path | None:
    """The shipped primitive of robot ``kind`` learnt with ``objective`` (None: the kind's default,
    the first its spec lists), or None where none is shipped; a ValueError for an unknown kind."""
    shipped = robot_spec(kind).primitives
    if objective is None:
        objective = next(iter(shipped), None)
    return weights_dir() / shipped[objective] if objective in shipped else None


__all__ = ["ROBOTS", "RobotSpec", "robot_spec", "shipped_primitive", "weights_dir"]
