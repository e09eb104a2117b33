"""Every task's seeded rollout is pinned bit for bit.

The digests were recorded on 2026-12-15 at c5bf9f8, before the reliability, speed and architecture
work, so that refactors of the env layer are shown to leave the dynamics, observations, rewards
and infos of every task exactly as they were. A deliberate change to a task gets a new version
(``_v1``) with its own digest; the old version's digest stays.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest
from helpers import rollout_digest

import coopskill_envs
from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushV0Env
from coopskill_envs.tasks.two_manipulator_bar_push import TwoManipulatorBarPushV0Env

#: SHA-256 of ``rollout_digest(module, seed=2026, steps=600)``: observations, rewards, flags, infos.
PINNED_DIGESTS = {
    "two_ant_reach_v0": "fc85b5957b9e48bed66f9a16f12dff684165a36459889c1c7d5af57b9916c3ce",
    "two_ant_bar_push_v0": "e5bfff6e2f5ddaa3e5520e96b922515748090c065987e22e20a011b49516ce98",
    "two_manipulator_bar_push_v0": "4212a94ec19b9979834297019197489e62cc0a7217db840597eb6d3a66b96843",
    # Recorded when v1 was added (branch bar-planners), from the task class at its v1 defaults.
    "two_manipulator_bar_push_v1": "6b16b99512f5ada2b677746456b02d01fb4fb7e56395e873009178d8ac361669",
    # Recorded when v1 was added (branch antv1), from the task class at its v1 defaults.
    "two_ant_bar_push_v1": "0210e12b8339d14bb93764c5116cdbb839db8edbd2c604330b82c56bc88a51aa",
}


#: Retired versions, whose public modules raise: their task classes keep their dynamics.
RETIRED_TASKS = {
    "two_ant_bar_push_v0": SimpleNamespace(parallel_env=TwoAntBarPushV0Env),
    "two_manipulator_bar_push_v0": SimpleNamespace(parallel_env=TwoManipulatorBarPushV0Env),
}


@pytest.mark.parametrize("name", sorted(PINNED_DIGESTS))
def test_seeded_rollout_is_unchanged(name):
    module = RETIRED_TASKS.get(name) or coopskill_envs.load_env_module(name)
    assert rollout_digest(module, seed=2026, steps=600) == PINNED_DIGESTS[name]


def test_every_registered_task_is_pinned():
    """A new task (or version) joins the pins when it is added."""
    assert set(coopskill_envs.list_envs()) <= set(PINNED_DIGESTS)
