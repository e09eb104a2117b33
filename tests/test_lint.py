"""The code stays lint-clean: ``ruff check`` with the ``[tool.ruff]`` settings of pyproject.toml."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_check_passes():
    if importlib.util.find_spec("ruff") is None:
        pytest.fail(
            "ruff is not importable by this Python; it is a test dependency: pip install -e '.[test]'"
        )
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "check", str(ROOT)],
        cwd=ROOT, capture_output=True, text=True,
    )
    assert result.returncode == 0, "ruff check found problems:\n" + result.stdout + result.stderr
