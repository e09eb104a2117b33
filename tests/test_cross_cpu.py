"""The cross-CPU check: every current task's seeded rollout matches the recorded ones within a tolerance.

Always on, on every machine: the first ``cross_cpu.HORIZON`` steps of the rollout are compared
with every reference recorded for the task (``tests/data/rollouts_*.npz``, one file per machine,
provenance in the .txt beside it) within ``cross_cpu.ATOL``. The tests below also show that the
tolerance accepts a last-bit change of the start, and rejects a 1 % change of the dynamics.
"""

from __future__ import annotations

import cross_cpu
import pytest
from pins import platform_line

import coopskill_envs

TASKS = sorted(coopskill_envs.list_envs())


@pytest.fixture(scope="module")
def rollouts():
    cache = {}

    def rollout(task, perturb=None):
        key = (task, perturb)
        if key not in cache:
            cache[key] = cross_cpu.task_rollout(task, steps=cross_cpu.HORIZON, perturb=perturb)
        return cache[key]

    return rollout


def test_every_current_task_has_a_reference():
    for task in TASKS:
        assert cross_cpu.load_references(task), f"{task}: no reference rollout in {cross_cpu.DATA}"


@pytest.mark.parametrize("task", TASKS)
def test_rollout_matches_every_recorded_machine(task, rollouts):
    references = cross_cpu.load_references(task)
    assert references
    for machine, reference in references.items():
        gap = cross_cpu.deviation(rollouts(task), reference)
        assert gap <= cross_cpu.ATOL, (
            f"{task}: the first {cross_cpu.HORIZON} steps differ from {machine}'s by {gap:.3g} "
            f"(tolerance {cross_cpu.ATOL:g}) on {platform_line()}")


@pytest.mark.parametrize("task", TASKS)
def test_a_last_bit_change_of_the_start_passes(task, rollouts):
    gap = cross_cpu.deviation(rollouts(task, cross_cpu.shift_start), rollouts(task))
    assert gap <= cross_cpu.ATOL / 10


@pytest.mark.parametrize(("task", "change"),
                         [(task, change) for task in TASKS for change in cross_cpu.dynamics_changes(task)])
def test_a_one_percent_change_of_the_dynamics_fails(task, change, rollouts):
    perturbed = rollouts(task, cross_cpu.dynamics_changes(task)[change])
    for reference in cross_cpu.load_references(task).values():
        assert cross_cpu.deviation(perturbed, reference) > 10 * cross_cpu.ATOL


@pytest.mark.parametrize("task", TASKS)
def test_every_current_task_names_a_change_the_check_catches(task):
    assert cross_cpu.dynamics_changes(task)


def test_a_wrong_shaped_rollout_is_refused(rollouts):
    task = TASKS[0]
    reference = next(iter(cross_cpu.load_references(task).values()))
    wrong = {**rollouts(task), "observations": rollouts(task)["observations"][..., :-1]}
    with pytest.raises(ValueError, match="observations: shape"):
        cross_cpu.deviation(wrong, reference)
