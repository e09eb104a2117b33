"""Every benchmark and experiment script says which machine and instruction set it ran on."""

from __future__ import annotations

from pathlib import Path

import pytest

BENCHMARKS = sorted((Path(__file__).resolve().parent.parent / "benchmarks").glob("*.py"))


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda path: path.name)
def test_prints_the_machine_line(script):
    # coopskill_envs.core.machine.machine_line, or the trainers' line that extends it with the
    # matrix units (primitives.precision.machine_line).
    assert "machine_line()" in script.read_text(), f"{script.name} does not print machine_line()"
