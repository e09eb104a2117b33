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
