"""Every task's seeded rollout is pinned bit for bit, on the platforms it was recorded on.

The first digests were recorded on 2026-12-15 at c5bf9f8, before the reliability, speed and
architecture work, so that refactors of the env layer are shown to leave the dynamics,
observations, rewards and infos of every task exactly as they were. A deliberate change to a task
gets a new version with its own digest; the old version's digest stays.

Beside each bar task's random rollout, whose ants never touch the gate, its scripted pair push
(``"<task> push"``, `cross_cpu.pair_push`) is pinned too, so that the object's own physics is.

The bits hold on one CPU and build only, so each pin is keyed to its platform
(``tests/pins.py``, ``tests/data/pins.json``): on a platform without a pin the exact test skips and
says so, and ``tests/test_cross_cpu.py`` compares the rollout within a tolerance instead.
"""

from __future__ import annotations

import pytest
from digests import task_rollout_digest
from pins import all_cases, require_exact_pin

import coopskill_envs
from coopskill_envs import cross_cpu

PINNED_TASKS = sorted(all_cases()["rollouts"])


@pytest.mark.parametrize("name", PINNED_TASKS)
def test_seeded_rollout_is_unchanged(name):
    assert task_rollout_digest(name) == require_exact_pin("rollouts", name)


def test_every_registered_task_is_pinned():
    """A new task (or version) joins the pins when it is added, a bar task with its push rollout."""
    assert set(coopskill_envs.list_envs()) <= set(PINNED_TASKS)
    assert {cross_cpu.case_name(task, push=True) for task in cross_cpu.push_tasks()} <= set(PINNED_TASKS)
