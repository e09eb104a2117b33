"""Start states from demonstrations (a reverse curriculum, as Backplay): training episodes that
begin on the way of a planner's successful episode, moved back towards its start as they succeed.

Sparse reward alone never shows a learner the two robots' push that a bar task needs
(docs/results.md). The task's planners find it (experiments/bar_planner.py, with simulator access),
and their successful episodes are *demonstrations*: `record_demos` (experiments/record_demos.py)
keeps, per episode, its seed on the training side (`DEMO_SEED_BASE` and up: no evaluation or
validation seed) and the robots' low-level actions from the task's reset to its first success.
A task's episode is a deterministic function of its seed and its actions (the pinned rollouts), so
a demonstration's states are rebuilt by stepping those actions again: nothing writes the
simulator's state.

`StartCurriculum` gives a share (``share``) of the training episodes a start on a demonstration:
the task reset on the demonstration's seed (its bar, its goal), then its first steps replayed,

    start step = floor((1 - depth) * the demonstration's steps to its success),

so that the learner has the last ``depth`` of the way to do itself. ``depth`` starts at ``start``;
after every ``window`` such episodes of which at least ``promote_at`` succeeded, it goes up by
``step``; at 1 every training episode starts at the task's own reset. The other episodes start at
the task's own resets, as without a curriculum, drawn from the same stream (a demonstration's reset
leaves the task's generator where it was). Which episodes start on a demonstration, and on which,
is drawn from the training env's own generator. The reward is the task's sparse success on the
episode's goal; evaluations use the task's resets and goals, untouched.

The curriculum's state (its depth and the outcomes counted since its last raise) is saved with the
episode in progress (`baselines.run.episodes`), so a resumed run goes on from the same starts.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from baselines.envs.goal_curriculum import window_earns_raise
from baselines.run.files import atomic_path
from coopskill_envs.core.checks import check_positive_int, check_within

#: Episode seeds of the demonstrations: after the evaluation's (1,000,000 and up) and the
#: validation's (2,000,000 and up), so that no demonstration shows an evaluated goal.
DEMO_SEED_BASE = 3_000_000

#: Version of the demonstrations file's layout (`save_demos`).
DEMO_FORMAT = 1


class DemoFileError(ValueError):
    """A demonstrations file that is missing, unreadable, or for another task."""


@dataclasses.dataclass(frozen=True)
class Demo:
    """One successful episode: its seed, and every robot's low-level actions to its first success."""

    seed: int
    """the episode's seed (the task's ``reset(seed=...)``)"""
    actions: np.ndarray
    """``(steps, agents, action_size)``: the actions from the reset to the step of its first
    success (its last row), in agent order"""

    @property
    def success_step(self) -> int:
        """Env steps from the reset to the first success."""
        return len(self.actions)


@dataclasses.dataclass(frozen=True)
class DemoSet:
    """The demonstrations of one task, as `load_demos` reads them."""

    task: str
    """the task they were recorded on"""
    task_kwargs: dict[str, Any]
    """the task arguments they were recorded with (those that change its dynamics must match)"""
    demos: tuple[Demo, ...]
    """the successful episodes"""
    source: dict[str, Any]
    """how they were made: the command, the planner's settings, the machine"""


def save_demos(path: Path, demos: DemoSet) -> None:
    """Write ``demos`` as one ``.npz``-style zip (atomically): ``meta.json`` and each episode's
    actions as ``demo_<i>.npy``."""
    meta = {"format": DEMO_FORMAT, "task": demos.task, "task_kwargs": demos.task_kwargs,
            "seeds": [demo.seed for demo in demos.demos], "source": demos.source}
    with atomic_path(Path(path)) as temp, zipfile.ZipFile(temp, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("meta.json", json.dumps(meta, indent=2))
        for i, demo in enumerate(demos.demos):
            buffer = io.BytesIO()
            np.save(buffer, np.asarray(demo.actions, dtype=np.float64), allow_pickle=False)
            archive.writestr(f"demo_{i}.npy", buffer.getvalue())


def load_demos(path: Path, *, task: str | None = None, count: int | None = None) -> DemoSet:
    """The demonstrations in ``path`` (its first ``count``, where given); a `DemoFileError` for a
    missing or unreadable file, one of another ``task``, or fewer than ``count`` in it."""
    path = Path(path)
    if not path.is_file():
        raise DemoFileError(f"--demos: no demonstrations file at {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            meta = json.loads(archive.read("meta.json"))
            if meta.get("format") != DEMO_FORMAT:
                raise DemoFileError(f"--demos: {path} has format {meta.get('format')!r}, "
                                    f"expected {DEMO_FORMAT}")
            demos = tuple(
                Demo(int(seed), np.load(io.BytesIO(archive.read(f"demo_{i}.npy")), allow_pickle=False))
                for i, seed in enumerate(meta["seeds"])
            )
    except DemoFileError:
        raise
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile) as error:
        raise DemoFileError(f"--demos: {path} is not a readable demonstrations file ({error})") from error
    if task is not None and meta["task"] != task:
        raise DemoFileError(f"--demos: {path} holds demonstrations of {meta['task']!r}, "
                            f"this run's task is {task!r}")
    if count is not None:
        if count > len(demos):
            raise DemoFileError(f"--demos: {path} holds {len(demos)} demonstrations, "
                                f"--demo-count asks for {count}")
        demos = demos[:count]
    if not demos:
        raise DemoFileError(f"--demos: {path} holds no demonstration")
    return DemoSet(meta["task"], dict(meta.get("task_kwargs", {})), demos, dict(meta.get("source", {})))


@dataclasses.dataclass
class StartCurriculum:
    """Training episodes that start on a demonstration's way, a ``depth`` from its success; see the
    module docstring."""

    demos: Sequence[Demo]
    """the demonstrations to start on (`load_demos`)"""
    share: float = 0.5
    """the share of training episodes that start on a demonstration, in (0, 1]"""
    start: float = 0.1
    """the first depth: the share of a demonstration's steps before its success left to the
    learner, in (0, 1]"""
    step: float = 0.1
    """how much the depth goes up at each raise, in (0, 1]"""
    promote_at: float = 0.5
    """the share of the last ``window`` demonstration-started episodes that must succeed for a
    raise, in (0, 1]"""
    window: int = 10
    """demonstration-started training episodes counted for each raise"""
    depth: float = dataclasses.field(init=False)
    """the depth now"""
    outcomes: list[bool] = dataclasses.field(init=False, default_factory=list)
    """the successes of the demonstration-started episodes since the last raise"""

    def __post_init__(self) -> None:
        if not self.demos:
            raise ValueError("a start curriculum needs at least one demonstration")
        for name in ("share", "start", "step", "promote_at"):
            check_within(f"start curriculum {name}", getattr(self, name), 0.0, 1.0, low_open=True)
        check_positive_int("start curriculum window", self.window)
        self.depth = float(self.start)

    @property
    def done(self) -> bool:
        """Whether every training episode starts at the task's own reset (the depth reached 1)."""
        return self.depth >= 1.0

    def draw(self, generator: np.random.Generator) -> tuple[Demo, int] | None:
        """This episode's start: a demonstration and how many of its steps to replay, or None (the
        task's own reset); drawn from ``generator``."""
        if self.done or generator.random() >= self.share:
            return None
        demo = self.demos[int(generator.integers(len(self.demos)))]
        return demo, self.start_step(demo)

    def start_step(self, demo: Demo) -> int:
        """The steps of ``demo`` replayed before the learner acts, at this depth."""
        return int(math.floor((1.0 - self.depth) * demo.success_step))

    def episode_ended(self, success: bool) -> None:
        """Count one demonstration-started episode's outcome; raise the depth after a good window."""
        if not self.done and window_earns_raise(self.outcomes, success, window=self.window,
                                                promote_at=self.promote_at):
            self.depth = min(1.0, round(self.depth + self.step, 12))

    def state(self) -> dict[str, Any]:
        """What `restore` needs to go on exactly from here."""
        return {"depth": self.depth, "outcomes": list(self.outcomes)}

    def restore(self, state: dict[str, Any]) -> None:
        self.depth = float(state["depth"])
        self.outcomes = [bool(o) for o in state["outcomes"]]


def check_demos_fit(demos: DemoSet, *, task: str, task_kwargs: dict[str, Any]) -> None:
    """A `DemoFileError` where ``demos`` were recorded on another task or with other task arguments
    (the episode length and termination aside: a goal env runs the task with termination off, and
    `check_demos_fit_task` checks each demonstration fits the episode)."""
    if demos.task != task:
        raise DemoFileError(f"--demos: demonstrations of {demos.task!r}, this run's task is {task!r}")
    ignored = ("terminate_on_success", "render_mode", "max_cycles")
    differ = sorted(k for k in set(demos.task_kwargs) | set(task_kwargs)
                    if k not in ignored and demos.task_kwargs.get(k) != task_kwargs.get(k))
    if differ:
        raise DemoFileError(f"--demos: recorded with task arguments {demos.task_kwargs}, this run has "
                            f"{task_kwargs} (differing: {differ})")


def check_demos_fit_task(demos: Sequence[Demo], task: Any) -> None:
    """A `DemoFileError` where a demonstration's actions are not of ``task``'s robots' shapes, or
    its success comes at or after the end of ``task``'s episode."""
    agents, size = len(task.possible_agents), task.action_space(task.possible_agents[0]).shape[0]
    for demo in demos:
        if demo.actions.ndim != 3 or demo.actions.shape[1:] != (agents, size):
            raise DemoFileError(f"--demos: the demonstration of seed {demo.seed} has actions of shape "
                                f"{demo.actions.shape}, expected (steps, {agents}, {size})")
        if task.max_cycles is not None and demo.success_step >= task.max_cycles:
            raise DemoFileError(f"--demos: the demonstration of seed {demo.seed} succeeds at step "
                                f"{demo.success_step}, at or after this task's episode end "
                                f"({task.max_cycles})")
