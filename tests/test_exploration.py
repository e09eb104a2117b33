"""The exploration share of training (`baselines.run.exploration`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines import flat_her
from baselines.run.exploration import explores


def _view(x: float, y: float, heading: float) -> np.ndarray:
    """A bar pose's goal view: centre, then the doubled heading's cosine and sine (modulo pi)."""
    return np.array([x, y, math.cos(2 * heading), math.sin(2 * heading)])


TOLERANCES = dict(position_tolerance=0.04, heading_tolerance=0.04)


@pytest.mark.parametrize(("achieved", "expected"), [
    (_view(0.0, 0.0, 0.0), False),  # never moved
    (_view(0.29, 0.0, 0.0), False),  # short of half the goal's 0.6 m
    (_view(0.0, -0.31, 0.0), True),  # half the distance, in any direction
    (_view(0.0, 0.0, 0.26), True),  # half the goal's 0.5 rad turn
    (_view(0.0, 0.0, 0.24 + math.pi), False),  # headings are modulo pi
])
def test_an_episode_explores_past_half_its_goals_travel_or_turn(achieved, expected):
    start, goal = _view(0.0, 0.0, 0.0), _view(0.6, 0.0, 0.5)
    assert explores(start, achieved, goal, **TOLERANCES) is expected


def test_a_goal_within_tolerance_of_one_quantity_does_not_count_it():
    start = _view(1.0, 1.0, 0.3)
    pure_turn = _view(1.0, 1.0, 0.9)  # no travel asked: standing still must not count as half of it
    assert not explores(start, start, pure_turn, **TOLERANCES)
    assert explores(start, _view(1.0, 1.0, 0.62), pure_turn, **TOLERANCES)
    pure_shift = _view(1.5, 1.0, 0.3)
    assert not explores(start, start, pure_shift, **TOLERANCES)


def test_flat_her_reports_the_share_of_training_episodes_that_explored(tmp_path):
    config = flat_her.FlatHerConfig(
        task="two_manipulator_bar_push_v2", env_steps=300, learning_starts=100, eval_freq=300,
        eval_episodes=1, batch_size=32, out=tmp_path, progress=False, max_cycles=50, buffer_size=1_000,
        eval_process=False,
    )
    summary = flat_her.train(config)
    assert summary["training_episodes"] == 300 // 50
    assert 0.0 <= summary["exploration_share"] <= 1.0
    reach = flat_her.FlatHerConfig(env_steps=100, learning_starts=50, eval_freq=100, eval_episodes=1,
                                   batch_size=32, out=tmp_path, progress=False, max_cycles=50,
                                   buffer_size=1_000, eval_process=False)
    assert "exploration_share" not in flat_her.train(reach)  # no bar: nothing to measure
