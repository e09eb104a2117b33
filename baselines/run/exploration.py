"""How far training explores: the share of training episodes whose bar travels or turns past half
of what its goal asks.

Sparse reward teaches nothing until an episode gets near a goal, and HER's relabelled goals are
only as far as the bar went. So the first question of a run that scores 0 is whether its training
episodes ever move the bar as far as the goals ask. `ExplorationLog` answers it for the bar tasks
(`coopskill_envs.tasks.bar.BarPushEnv`, whose goal view starts with the bar's pose view): an
episode *explores* when, at the end of some step (for the hierarchy, of some skill choice), the bar
is at least half the goal's distance from where it started, or turned by at least half the goal's
turn. A goal that asks no more than the task's tolerance of one of them (a pure turn, a pure
shift) is not counted on that one: a bar that never moved would pass it.

The log records ``train/exploration_share`` (the last `RECENT_EPISODES` episodes) to tensorboard,
and the run's summary the share over all its training episodes (`ExplorationLog.summary`). A
checkpoint holds its counts and each episode's start, so a resumed run reports the uninterrupted
run's figures.
"""

from __future__ import annotations

import collections
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from coopskill_envs.tasks.bar import BarPushEnv, centre_distance, heading_error

#: Episodes of the logged running share.
RECENT_EPISODES = 100

#: How much of the goal's travel or turn an episode must make to count as exploring.
EXPLORED_FRACTION = 0.5


def explores(start: np.ndarray, achieved: np.ndarray, desired: np.ndarray, *, position_tolerance: float,
             heading_tolerance: float) -> bool:
    """Whether a bar at ``achieved`` has come half the way its goal ``desired`` asks from ``start``
    (goal views, pose first: see the module docstring), in travel or in turn."""
    need_travel, need_turn = centre_distance(desired, start), heading_error(desired, start)
    travelled = need_travel > position_tolerance and (
        centre_distance(achieved, start) >= EXPLORED_FRACTION * need_travel)
    turned = need_turn > heading_tolerance and heading_error(achieved, start) >= EXPLORED_FRACTION * need_turn
    return bool(travelled or turned)


def bar_task_of(env: Any) -> BarPushEnv | None:
    """The bar task under a goal or skill env (its ``task``), or None for another task."""
    task = getattr(env, "task", None)
    return task if isinstance(task, BarPushEnv) else None


class ExplorationLog(BaseCallback):
    """Counts the training episodes that explore (see the module docstring), from SB3's step locals.

    Args:
        task: the training env's bar task (its tolerances; `bar_task_of`).
    """

    def __init__(self, task: BarPushEnv) -> None:
        super().__init__()
        self.position_tolerance, self.heading_tolerance = task.position_tolerance, task.heading_tolerance
        self.episodes = 0
        self.explored = 0
        self.recent: collections.deque[bool] = collections.deque(maxlen=RECENT_EPISODES)
        #: Per training env, its episode's starting goal view and whether it has explored so far.
        self.starts: list[np.ndarray] | None = None
        self.exploring: list[bool] = []

    def _on_training_start(self) -> None:
        if self.starts is None:  # a resumed run has them from its checkpoint
            last = self.model._last_obs["achieved_goal"]
            self.starts = [np.array(row, dtype=np.float64) for row in last]
            self.exploring = [False] * len(self.starts)

    def _on_step(self) -> bool:
        observations, dones, infos = self.locals["new_obs"], self.locals["dones"], self.locals["infos"]
        for i, done in enumerate(dones):
            seen = infos[i]["terminal_observation"] if done else {k: v[i] for k, v in observations.items()}
            self.exploring[i] |= explores(
                self.starts[i], seen["achieved_goal"], seen["desired_goal"],
                position_tolerance=self.position_tolerance, heading_tolerance=self.heading_tolerance,
            )
            if done:
                self.episodes += 1
                self.explored += self.exploring[i]
                self.recent.append(self.exploring[i])
                self.starts[i] = np.array(observations["achieved_goal"][i], dtype=np.float64)
                self.exploring[i] = False
                self.logger.record("train/exploration_share", float(np.mean(self.recent)))
        return True

    def summary(self) -> dict[str, Any]:
        """The run summary's figures: training episodes ended, and the share that explored."""
        return {"training_episodes": self.episodes,
                "exploration_share": self.explored / self.episodes if self.episodes else None}

    def state_dict(self) -> dict[str, Any]:
        """What a checkpoint keeps (`baselines.run.checkpoints.Checkpointer`'s ``stateful``)."""
        return {"episodes": self.episodes, "explored": self.explored, "recent": list(self.recent),
                "starts": None if self.starts is None else [start.copy() for start in self.starts],
                "exploring": list(self.exploring)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.episodes, self.explored = state["episodes"], state["explored"]
        self.recent = collections.deque(state["recent"], maxlen=RECENT_EPISODES)
        self.starts = None if state["starts"] is None else [np.array(s) for s in state["starts"]]
        self.exploring = list(state["exploring"])
