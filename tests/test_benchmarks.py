"""Every benchmark and experiment script says which machine and instruction set it ran on.

`benchmarks/` holds the side-by-side ratio benchmarks; `experiments/` the measurements behind the
cards and results (planners, floors, calibrations, failure analyses).
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = sorted([*(ROOT / "benchmarks").glob("*.py"), *(ROOT / "experiments").glob("*.py")])


def test_benchmarks_are_ratio_benchmarks_and_experiments_live_apart():
    for script in (ROOT / "benchmarks").glob("*.py"):
        assert "ratio" in script.read_text(), (
            f"{script.name}: a benchmark prints a ratio; a script that does not is an experiment")


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda path: f"{path.parent.name}/{path.name}")
def test_prints_the_machine_line(script):
    # coopskill_envs.core.machine.machine_line, or the trainers' line that extends it with the
    # matrix units (primitives.precision.machine_line).
    assert "machine_line()" in script.read_text(), f"{script.name} does not print machine_line()"


def test_env_throughput_runs_and_its_step_pieces_are_one_step(monkeypatch, capsys):
    """A short run prints its ratio rows; the pieces `step_pieces` times, done one after the
    other, are `env.step`: the same trajectory bit for bit."""
    import numpy as np
    from helpers import command_module

    import coopskill_envs
    from coopskill_envs.cross_cpu import random_actions

    module = command_module("benchmarks/env_throughput.py", monkeypatch)
    task = "two_manipulator_bar_push_v2"
    module.main(["--env-steps", "30", "--repeats", "1", "--chunk", "10", "--no-peer", "--tasks", task,
                 "--pieces"])
    out = capsys.readouterr().out
    assert f"| {task} |" in out and "| all but the physics |" in out
    rng = np.random.default_rng(0)
    stepped, pieced = (coopskill_envs.load_env_module(task).parallel_env() for _ in range(2))
    stepped.reset(seed=3)
    bank = [random_actions(stepped, rng) for _ in range(40)]
    for actions in bank:
        stepped.step(actions)
        if not stepped.agents:
            stepped.reset()
    pieced.reset(seed=3)
    assert set(module.step_pieces(pieced, bank)) == set(module.STEP_PIECES)
    assert np.concatenate((pieced.data.qpos, pieced.data.qvel)).tobytes() == np.concatenate(
        (stepped.data.qpos, stepped.data.qvel)).tobytes()
