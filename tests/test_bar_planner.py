"""The bar-push planner of `coopskill_envs.scripted` (the figures of `benchmarks/bar_planner.py`):
two arms solve the arm push through their own actuators, a lone arm pushing the bar's side does
not, and a lone arm pressing on the bar's top does (the hole of two_manipulator_bar_push_v0)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.evaluation import eval_seeds
from coopskill_envs import two_manipulator_bar_push_v0
from coopskill_envs.scripted import ArmMacro, ArmPush, PushPlanner, arm_macros

SEEDS = eval_seeds(2)


@pytest.fixture(scope="module")
def arm_env():
    return two_manipulator_bar_push_v0.parallel_env()


def test_two_arms_succeed_through_their_actuators(arm_env):
    planner = PushPlanner(arm_env, lambda e: arm_macros(e, [0, 1]))
    for seed in SEEDS:
        result = planner.run_episode(seed=seed)
        assert result.success, (seed, result.info)
        assert result.simulated_steps > 0
        assert min(result.info["contact_impulse_shares"]) > 0.2  # both pushed
    assert not arm_env.data.xfrc_applied.any()


def test_a_lone_arm_pushing_the_side_fails_on_the_same_seeds(arm_env):
    planner = PushPlanner(arm_env, lambda e: arm_macros(e, [0], press=False))
    for seed in SEEDS[:1]:
        result = planner.run_episode(seed=seed)
        assert not result.success, (seed, result.macros)
        assert result.info["contact_impulse_shares"].tolist() == [1.0, 0.0]


def test_a_lone_arm_walking_the_bar_fails(arm_env):
    """Push the end forward, pull back nearest the centre from the goal side, again and again."""
    walk = [ArmPush(0.38, 1, 0.03), ArmPush(0.2, -1, 0.01)]
    arm_env.reset(seed=SEEDS[0])
    info, k = {}, 0
    while arm_env.agents:
        act = ArmMacro([walk[k % 2], None]).runner(arm_env)
        k += 1
        for _ in range(40):
            actions, done = act(arm_env)
            if done or not arm_env.agents:
                break
            *_, infos = arm_env.step(actions)
            info = infos["arm_0"]
    assert k > 4 and not info["is_success"]
    assert info["bar_distance"] > 0.1


def test_a_lone_arm_pressing_on_the_top_solves_v0(arm_env):
    """The measured hole of v0: one arm presses on its end of the bar and drags it."""
    planner = PushPlanner(arm_env, lambda e: arm_macros(e, [0]))
    result = planner.run_episode(seed=SEEDS[1])
    assert result.success
    assert any(m.pushes[0].press is not None for m in result.macros)
    np.testing.assert_array_equal(result.info["contact_impulse_shares"], [1.0, 0.0])
