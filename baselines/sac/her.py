"""Hindsight relabelling that skips goals the transition's start already reaches.

On the bar pushes the bar lies still for most of an episode, so SB3's ``future`` strategy mostly
relabels a transition with the pose the bar already has: a reward of 1 whatever the robots did.
Those relabels teach only "leave it where it is": the critics' values of such transitions sit
near their ceiling, ``1 / (1 - gamma)``, and carry no preference between actions (measured on
two_manipulator_bar_push_v1, docs/history.md). `UnreachedGoalHerReplayBuffer` draws the
relabelled goal again, up to ``redraws`` times, while the transition's start state already
reaches it, so that relabels are mostly poses the bar had to be moved to. The reward of every
relabelled transition is still the task's sparse ``compute_reward``; only which achieved goals
are replayed changes.
"""

from __future__ import annotations

import numpy as np
from stable_baselines3 import HerReplayBuffer


class UnreachedGoalHerReplayBuffer(HerReplayBuffer):
    """`HerReplayBuffer` whose relabelled goals are redrawn while the transition's start reaches
    them; ``redraws=0`` is SB3's buffer exactly (the same draws from the same generator)."""

    def __init__(self, *args, redraws: int = 0, **kwargs) -> None:
        if redraws < 0:
            raise ValueError(f"redraws must be >= 0, got {redraws}")
        super().__init__(*args, **kwargs)
        self.redraws = int(redraws)

    def _sample_goals(self, batch_indices: np.ndarray, env_indices: np.ndarray) -> np.ndarray:
        goals = super()._sample_goals(batch_indices, env_indices)
        if self.redraws == 0:
            return goals
        start = self.observations["achieved_goal"][batch_indices, env_indices]
        redraw = np.arange(len(goals))
        for _ in range(self.redraws):
            redraw = redraw[self.reached(start[redraw], goals[redraw])]
            if len(redraw) == 0:
                break
            goals[redraw] = super()._sample_goals(batch_indices[redraw], env_indices[redraw])
        return goals

    def reached(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        """Where ``achieved`` already reaches ``desired``, by the env's own sparse reward."""
        infos = [{}] * len(achieved)
        rewards = self.env.env_method("compute_reward", achieved, desired, infos, indices=[0])[0]
        return np.asarray(rewards) > 0
