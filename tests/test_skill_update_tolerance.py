"""The cross-CPU check of the skill updates: every machine's six updates match the recorded ones.

``tests/test_skill_update_digest.py`` pins the bits where they were recorded; this check holds on
every CPU: the stats and parameters of `primitives.cross_cpu.update_arrays` are compared with every
recorded machine's (``tests/data/skill_updates_*.npz``) within its ``UPDATE_RTOL``, a tolerance that
accepts torch's unvectorised kernels and rejects a learning rate 1 % higher (both shown here).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import cross_cpu_references as recorded
import numpy as np
import pytest
import torch
from pins import platform_line

from primitives.config import ALGOS, TrainConfig
from primitives.cross_cpu import UPDATE_RTOL, update_arrays, update_deviation


@pytest.fixture(autouse=True)
def one_thread():
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.mark.parametrize("algo", ALGOS)
def test_updates_match_every_recorded_machine(algo):
    references = recorded.load_update_references(algo)
    assert references, f"{algo}: no reference in {recorded.DATA}"
    ours = update_arrays(algo)
    for machine, reference in references.items():
        gap = update_deviation(ours, reference)
        assert gap <= UPDATE_RTOL, f"{algo}: {gap:.3g} from {machine}'s on {platform_line()}"


def _updates_in_child(algo: str, environment: dict) -> dict[str, np.ndarray]:
    code = ("import sys; import numpy as np, torch; "
            "torch.set_num_threads(1); from primitives.cross_cpu import update_arrays; "
            f"np.savez(sys.argv[1], **update_arrays({algo!r}))")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "updates.npz"
        subprocess.run([sys.executable, "-c", code, str(path)], env=environment, check=True,
                       capture_output=True, timeout=120)
        return dict(np.load(path))


def test_other_kernels_pass_and_a_changed_learning_rate_fails():
    algo = "metra_diayn"
    reference = next(iter(recorded.load_update_references(algo).values()))
    other_kernels = _updates_in_child(algo, {**os.environ, "ATEN_CPU_CAPABILITY": "default"})
    assert update_deviation(other_kernels, reference) <= UPDATE_RTOL
    faster = update_arrays(algo, learning_rate=TrainConfig.learning_rate * 1.01)
    assert update_deviation(faster, reference) > 2 * UPDATE_RTOL


def test_a_missing_array_is_refused():
    reference = next(iter(recorded.load_update_references("metra").values()))
    partial = dict(reference)
    partial.pop("stats")
    with pytest.raises(ValueError, match="stats"):
        update_deviation(partial, reference)
