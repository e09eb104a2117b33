"""`RobotSpec`: what the layers above the env know of one kind of robot, as plain data.

Each robot module defines its kind's ``SPEC`` beside its class, and the class carries it
(``Ant.spec``). The skill envs are registered from the specs, the skill trainer (`primitives`)
reads which env to train in and what coverage bins, and the hierarchy (`baselines`) reads which
primitive a robot acts with and how its actions are scaled. Names, strings and numbers only, so
that the env layer stays free of any trainer library.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from coopskill_envs.core.checks import check_choice

#: A primitive's observation and skill input in the world frame (every primitive before frames).
WORLD_FRAME = "world"
#: ... or seen from the robot's heading at the skill's start (`RobotSpec.heading_frame`).
START_HEADING_FRAME = "start_heading"
#: The frames a skill env's ``frame=`` and a policy file's ``frame`` take.
FRAMES = (WORLD_FRAME, START_HEADING_FRAME)


def check_frame(name: str, value: str) -> str:
    """One of :data:`FRAMES` (a ValueError naming ``name`` otherwise)."""
    return check_choice(name, value, FRAMES)


@dataclass(frozen=True)
class RobotSpec:
    """One kind of robot, as the skill envs, the primitives and the hierarchy see it."""

    kind: str
    """The kind's name: the key of ``primitives.load(kind)`` and of ``--robot`` in the trainer."""
    skill_env_id: str
    """Gymnasium id of the kind's single-robot, reward-free skill env (``coopskill/AntSkill-v0``)."""
    skill_env_entry_point: str
    """``module:Class`` of that env, a class of the robot's own module
    (``coopskill_envs.robots.ant:AntSkillEnv``), so that the kind is one module."""
    skill_env_max_steps: int
    """Time limit of the registered skill env, env steps (the coverage metric's rollout length)."""
    coverage_key: str
    """``info`` entry of the skill env whose x-y the coverage metric bins, metres."""
    coverage_cell: float
    """Side of a coverage cell, metres."""
    coverage_label: str
    """What is binned, for plots and logs (``"torso x-y"``)."""
    primitives: Mapping[str, str]
    """Shipped primitives: skill objective (``"metra"``, ``"diayn"``), with ``"_object"`` after it
    for one that also observes the object, -> weight file name in ``primitives/weights``. The
    first is the default, ``primitives.load(kind)``; may be empty."""
    flip_key: str | None = None
    """``info`` entry of the skill env that is true when the robot has fallen over (None: it cannot)."""
    action_scale: float = 1.0
    """Factor in (0, 1] on the primitive's actions in the skill hierarchy when none is given."""
    object_observation: bool = False
    """The skill env takes ``observe_object=True``: the object's features after the
    proprioception (`coopskill_envs.robots.object_features`)."""
    skill_env_options: tuple[str, ...] = ()
    """Arguments of the skill env that a skill run may set (`primitives.config.TrainConfig`); those
    named ``object_*`` only with ``observe_object``. The ant: ``start_heading``, which way it
    faces at the start (``start_heading_range``: drawn per episode), ``frame``, what frame its
    observation and skill input are in (see :attr:`heading_frame`), and of its sled
    ``object_bearing_range`` and ``object_distance`` (where it starts), ``object_friction`` and
    ``object_mass`` (how hard it is to push)."""
    heading_frame: bool = False
    """The robot turns as it moves (the ant, not the arm on its fixed base): its skill env takes
    ``frame="start_heading"``, where the observation and the skill input are seen from the robot's
    heading at the start, and the hierarchy turns the observation the same way at each skill
    choice (`Robot.heading`, `Robot.to_heading_frame`)."""
    object_coverage_key: str | None = None
    """``info`` entry binned by the coverage metric in the skill env with ``observe_object``
    (None: :attr:`coverage_key`, as for the arm, whose skill env always has its box)."""
    object_coverage_cell: float | None = None
    """Side of a coverage cell for :attr:`object_coverage_key`, metres (None: :attr:`coverage_cell`)."""
    object_coverage_from_start: bool = False
    """Bin the object's travel from its start, on cells centred on it, rather than its position:
    for an object whose start is drawn far and wide (the ant's sled, on a circle)."""

    def check_skill_env_options(self, names: Iterable[str], observe_object: bool) -> None:
        """A ValueError for the first of ``names`` that this skill env does not take (not in
        :attr:`skill_env_options`), or takes only with its object (``object_*``) where
        ``observe_object`` is false."""
        for name in names:
            if name not in self.skill_env_options:
                raise ValueError(f"{name}: the {self.kind}'s skill env does not take it (it takes "
                                 f"{list(self.skill_env_options)})")
            if name.startswith("object_") and not observe_object:
                raise ValueError(f"{name} needs observe_object: the {self.kind}'s skill env takes it "
                                 "only with its object")

    def coverage_for(self, observe_object: bool) -> tuple[str, float, bool]:
        """The ``info`` key, the cell side (m), and whether travel from the start is binned, of
        the coverage metric in the skill env built with ``observe_object``."""
        if observe_object and self.object_coverage_key is not None:
            return (self.object_coverage_key, self.object_coverage_cell or self.coverage_cell,
                    self.object_coverage_from_start)
        return self.coverage_key, self.coverage_cell, False

    def __post_init__(self) -> None:
        if not 0.0 < self.action_scale <= 1.0:
            raise ValueError(
                f"robot {self.kind!r}: action_scale must be in (0, 1], got {self.action_scale!r}"
            )
        if ":" not in self.skill_env_entry_point:
            raise ValueError(f"robot {self.kind!r}: skill_env_entry_point must be 'module:Class', "
                             f"got {self.skill_env_entry_point!r}")
