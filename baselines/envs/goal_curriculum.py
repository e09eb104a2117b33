"""A goal curriculum for the bar pushes: training goals a short push away, moved out as they succeed.

On the v2 bar pushes a learner that never succeeds learns nothing from HER but "leave the bar
where it lies": every relabelled goal is a pose the bar already had (docs/history.md, "The
hierarchy over the heading-frame ant"). `GoalCurriculum` gives the training episodes goals that a
short push reaches first. Each training episode's goal is the task's own goal pulled towards the
bar's start, a ``fraction`` of the way out:

    centre  = start centre + fraction * (task goal centre - start centre)
    heading = start heading + heading fraction * (task goal heading - start heading, modulo pi)
    heading fraction = min(1, fraction + heading_lead)

with one of the two fractions raised for that episode where needed (the one that needs the
smaller raise) so that the start does not already reach the goal (the task refuses such a goal:
centre beyond ``position_tolerance`` or heading beyond ``heading_tolerance``, each with a margin of
``MARGIN``). ``heading_lead`` lets the turn run ahead of the travel: with ``start=0`` and
``heading_lead=1`` the first goals are the task's turns made in place. The curriculum starts at
``start``; after every ``window`` training episodes of which at least ``promote_at`` succeeded (at
the end of some env step), the fraction goes up by ``step``, up to 1, the task's own goals. The
reward is the task's sparse success on the episode's goal, unchanged; evaluations always use the
task's goals.

The curriculum's state (its fraction and the outcomes counted since the last raise) is saved with
the episode in progress (`baselines.run.episodes`), so a resumed run goes on with the same goals.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

import coopskill_envs
from coopskill_envs.core.checks import check_positive_int, check_within
from coopskill_envs.tasks.bar import BarPushEnv, heading_offset

#: How far beyond the task's tolerances the start must be from the easiest goal (a factor on
#: them): a goal just outside the tolerance is solved by a nudge.
MARGIN = 1.5


@dataclasses.dataclass
class GoalCurriculum:
    """Training goals a ``fraction`` of the task goal's offset from the start; see the module."""

    start: float = 0.2
    """the first fraction of the task goal's offset from the bar's start, in [0, 1]"""
    step: float = 0.2
    """how much the fraction goes up at each raise, in (0, 1]"""
    promote_at: float = 0.5
    """the share of the last ``window`` training episodes that must succeed for a raise, in (0, 1]"""
    window: int = 10
    """training episodes counted for each raise"""
    heading_lead: float = 0.0
    """how far the heading's fraction runs ahead of the centre's, in [0, 1]"""
    fraction: float = dataclasses.field(init=False)
    """the fraction now"""
    outcomes: list[bool] = dataclasses.field(init=False, default_factory=list)
    """the successes of the training episodes since the last raise (at most ``window``)"""

    def __post_init__(self) -> None:
        for name, low_open in (("start", False), ("step", True), ("promote_at", True),
                               ("heading_lead", False)):
            check_within(f"goal curriculum {name}", getattr(self, name), 0.0, 1.0, low_open=low_open)
        check_positive_int("goal curriculum window", self.window)
        self.fraction = float(self.start)

    @property
    def done(self) -> bool:
        """Whether the goals are the task's own (the fraction reached 1)."""
        return self.fraction >= 1.0

    def episode_ended(self, success: bool) -> None:
        """Count one training episode's outcome; raise the fraction after a good enough window."""
        if not self.done and window_earns_raise(self.outcomes, success, window=self.window,
                                                promote_at=self.promote_at):
            self.fraction = min(1.0, self.fraction + self.step)

    def goal(self, start: np.ndarray, goal: np.ndarray, *, position_tolerance: float,
             heading_tolerance: float) -> np.ndarray:
        """The training goal ``(x, y, heading)`` for a bar at ``start`` whose task goal is ``goal``
        (both ``(x, y, heading)``); ``goal`` itself once the curriculum is done."""
        if self.done:
            return np.asarray(goal, dtype=np.float64).copy()
        return pulled_goal(start, goal, fraction=self.fraction,
                           heading_fraction=min(1.0, self.fraction + self.heading_lead),
                           position_tolerance=position_tolerance, heading_tolerance=heading_tolerance)

    def state(self) -> dict[str, Any]:
        """What `restore` needs to go on exactly from here."""
        return {"fraction": self.fraction, "outcomes": list(self.outcomes)}

    def restore(self, state: dict[str, Any]) -> None:
        self.fraction = float(state["fraction"])
        self.outcomes = [bool(o) for o in state["outcomes"]]


def window_earns_raise(outcomes: list[bool], success: bool, *, window: int, promote_at: float) -> bool:
    """Count ``success`` into ``outcomes``; once they fill a ``window``, empty them and say whether
    at least ``promote_at`` of them succeeded (a curriculum's raise)."""
    outcomes.append(bool(success))
    if len(outcomes) < window:
        return False
    earned = sum(outcomes) >= promote_at * window
    outcomes.clear()
    return earned


def pulled_goal(start: np.ndarray, goal: np.ndarray, *, fraction: float, position_tolerance: float,
                heading_tolerance: float, heading_fraction: float | None = None) -> np.ndarray:
    """``goal`` pulled towards ``start``: its centre to ``fraction`` of the centre's offset, its
    heading to ``heading_fraction`` (None: ``fraction``) of the turn. Where that goal would lie
    within ``MARGIN`` times both tolerances of the start, the fraction that needs the smaller raise
    to clear its tolerance is raised to do so (up to 1)."""
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    heading_fraction = fraction if heading_fraction is None else heading_fraction
    shift = goal[:2] - start[:2]
    turn = heading_offset(float(start[2]), float(goal[2]))
    distance = float(np.hypot(*shift))
    centre_clears = MARGIN * position_tolerance / distance if distance > 0 else math.inf
    heading_clears = MARGIN * heading_tolerance / abs(turn) if turn != 0 else math.inf
    if fraction < centre_clears and heading_fraction < heading_clears:
        if centre_clears - fraction <= heading_clears - heading_fraction:
            fraction = min(1.0, centre_clears)
        else:
            heading_fraction = min(1.0, heading_clears)
    return np.array([*(start[:2] + fraction * shift), start[2] + heading_fraction * turn])


def check_task_fits(task: str | Any) -> None:
    """A ValueError unless ``task`` (a task name or a task) is a bar push, whose goal a curriculum
    pulls (`BarPushEnv`: ``bar_pose()``, ``goal_pose`` and the tolerances)."""
    if isinstance(task, str):
        fits, name = issubclass(coopskill_envs.task_class(task), BarPushEnv), task
    else:
        fits, name = isinstance(task, BarPushEnv), task.metadata.get("name", type(task).__name__)
    if not fits:
        raise ValueError(f"a goal curriculum pulls a bar pose goal: task {name!r} is not a bar push "
                         f"(expected one of the bar pushes, coopskill_envs.tasks.bar.BarPushEnv)")
