"""Which skill env each robot trains in, and what its coverage metric bins."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RobotSpec:
    """How the trainer and the evaluation use one robot's skill env."""

    env_id: str
    """Gymnasium id of the robot's skill env."""
    coverage_key: str
    """``info`` entry whose x-y the coverage metric bins (metres)."""
    coverage_cell: float
    """Side of a coverage cell, metres."""
    coverage_label: str
    """What is binned, for plots and logs."""
    flip_key: str | None = None
    """``info`` entry that is true when the robot has fallen over (None: it cannot fall)."""


ROBOTS = {
    # METRA's "policy state coverage": unique 1 m x 1 m cells of the torso's x-y.
    "ant": RobotSpec("coopskill/AntSkill-v0", "torso_xy", 1.0, "torso x-y", flip_key="flipped"),
    # CSD's object coverage: unique 0.1 m cells of the box's x-y.
    "arm": RobotSpec("coopskill/ArmSkill-v0", "box_xy", 0.1, "box x-y"),
}


def robot_spec(robot: str) -> RobotSpec:
    """The spec of ``robot``; ValueError naming the known robots otherwise."""
    try:
        return ROBOTS[robot]
    except KeyError:
        raise ValueError(f"unknown robot {robot!r}, expected one of {sorted(ROBOTS)}") from None
