"""The cross-CPU check: every current task's seeded rollout, and each bar task's scripted pair push,
matches the recorded ones within a tolerance.

Always on, on every machine: the first ``cross_cpu.HORIZON`` steps of the rollout are compared
with every reference recorded for the case (``tests/data/rollouts_*.npz``, one file per machine,
provenance in the .txt beside it) within ``cross_cpu.ATOL``. The tests below also show that the
tolerance accepts a last-bit change of the start, and rejects a 1 % change of the dynamics: the
mutation test, over every physical parameter that `cross_cpu.dynamics_changes` names (the gate's
mass, slide and hinge friction and the arm task's bar mass and friction through the push
rollouts, which move the object; each robot's gear through both).
"""

from __future__ import annotations

import cross_cpu_references as recorded
import numpy as np
import pytest
from pins import platform_line

import coopskill_envs
from coopskill_envs import cross_cpu

TASKS = sorted(coopskill_envs.list_envs())
#: The rollout cases: each current task's random rollout and each bar task's push.
CASES = sorted([*TASKS, *(cross_cpu.case_name(task, push=True) for task in cross_cpu.push_tasks())])


@pytest.fixture(scope="module")
def rollouts():
    cache = {}

    def rollout(case, change=None):
        """The case's first HORIZON steps; ``change``: the name of one of its dynamics changes, or
        ``"shift"`` for the start shifted by 1e-14."""
        if (case, change) not in cache:
            perturb = (None if change is None else cross_cpu.shift_start if change == "shift"
                       else cross_cpu.dynamics_changes(case)[change])
            cache[case, change] = cross_cpu.task_rollout(case, steps=cross_cpu.case_horizon(case),
                                                         perturb=perturb)
        return cache[case, change]

    return rollout


def test_every_current_task_has_a_reference():
    for task in CASES:
        assert recorded.load_references(task), f"{task}: no reference rollout in {recorded.DATA}"


def test_every_bar_task_has_a_push_that_moves_its_object():
    """The push rollout is there to show the object's physics: its object moves and turns within
    the compared steps (the random rollout of the ant gate never moves the gate)."""
    for task in cross_cpu.push_tasks():
        env = cross_cpu.make_task(task)
        case = cross_cpu.case_name(task, push=True)
        results = cross_cpu.case_results(env, case, steps=cross_cpu.case_horizon(case))
        poses = [env.bar_pose().copy() for _ in results]
        env.close()
        travel = np.hypot(*(poses[-1][:2] - poses[0][:2]))
        turn = abs(poses[-1][2] - poses[0][2])
        assert travel > 0.01 or turn > 0.02, (task, travel, turn)


@pytest.mark.parametrize("task", CASES)
def test_rollout_matches_every_recorded_machine(task, rollouts):
    references = recorded.load_references(task)
    assert references
    for machine, reference in references.items():
        gap = cross_cpu.deviation(rollouts(task), reference, cross_cpu.case_horizon(task))
        assert gap <= cross_cpu.ATOL, (
            f"{task}: the first {cross_cpu.case_horizon(task)} steps differ from {machine}'s by {gap:.3g} "
            f"(tolerance {cross_cpu.ATOL:g}) on {platform_line()}")


@pytest.mark.parametrize("task", CASES)
def test_a_last_bit_change_of_the_start_passes(task, rollouts):
    gap = cross_cpu.deviation(rollouts(task, "shift"), rollouts(task), cross_cpu.case_horizon(task))
    assert gap <= cross_cpu.ATOL / 10


@pytest.mark.parametrize(("task", "change"),
                         [(task, change) for task in CASES for change in cross_cpu.dynamics_changes(task)])
def test_a_one_percent_change_of_the_dynamics_fails(task, change, rollouts):
    perturbed = rollouts(task, change)
    for reference in recorded.load_references(task).values():
        assert cross_cpu.deviation(perturbed, reference, cross_cpu.case_horizon(task)) > 10 * cross_cpu.ATOL


@pytest.mark.parametrize("task", CASES)
def test_every_current_task_names_a_change_the_check_catches(task):
    assert cross_cpu.dynamics_changes(task)


@pytest.mark.parametrize("task", cross_cpu.push_tasks())
def test_every_physical_parameter_of_the_issue_is_mutated(task):
    """The mutation test covers the object's own parameters and each robot's gear on every bar
    task (issue 38: 1 % more gate mass, gate friction, hinge friction, the arm's bar mass, each
    robot's gear), and each robot's gear on every task's random rollout."""
    push = set(cross_cpu.dynamics_changes(cross_cpu.case_name(task, push=True)))
    robot = "ant" if "ant" in task else "jaco" if "jaco" in task else "arm"
    expected = {f"{robot}_0 gear x1.01", f"{robot}_1 gear x1.01",
                *(["gate mass x1.01", "gate slide friction x1.01", "gate hinge friction x1.01"]
                  if robot == "ant" else ["bar mass x1.01", "bar slide friction x1.01"])}
    assert expected <= push, sorted(expected - push)
    for case in TASKS:
        if "ant" in case:
            assert {"ant_0 gear x1.01", "ant_1 gear x1.01"} <= set(cross_cpu.dynamics_changes(case)), case


def test_a_wrong_shaped_rollout_is_refused(rollouts):
    task = TASKS[0]
    reference = next(iter(recorded.load_references(task).values()))
    wrong = {**rollouts(task), "observations": rollouts(task)["observations"][..., :-1]}
    with pytest.raises(ValueError, match="observations: shape"):
        cross_cpu.deviation(wrong, reference)
