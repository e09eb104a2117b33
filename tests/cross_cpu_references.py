"""The recorded arrays of the cross-CPU checks, one file per machine in ``tests/data`` (provenance in
the .txt beside each), and their readers; the checks themselves are `coopskill_envs.cross_cpu`
(the rollouts) and `primitives.cross_cpu` (the skill updates), which
``scripts/cross_cpu_tolerance.py record`` also uses to write these files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data"
#: Reference rollouts, one file per machine they were recorded on (provenance in the .txt beside).
REFERENCE_FILES = sorted(DATA.glob("rollouts_*.npz"))
#: Reference skill updates (`primitives.cross_cpu.update_arrays` of every objective), one file per machine.
UPDATE_REFERENCE_FILES = sorted(DATA.glob("skill_updates_*.npz"))


def load_references(task: str) -> dict[str, dict[str, np.ndarray]]:
    """``{reference file stem: arrays}`` for every recorded machine that has ``task`` (a case name:
    ``"<task> push"`` for the push rollout)."""
    references = {}
    for path in REFERENCE_FILES:
        with np.load(path) as data:
            if f"{task}/observations" in data.files:
                references[path.stem] = {key: data[f"{task}/{key}"] for key in ("observations", "rewards")}
    return references


def load_update_references(algo: str) -> dict[str, dict[str, np.ndarray]]:
    """``{reference file stem: arrays}`` of ``algo``'s recorded skill updates, per machine."""
    references = {}
    for path in UPDATE_REFERENCE_FILES:
        with np.load(path) as data:
            prefix = f"{algo}/"
            arrays = {key[len(prefix):]: data[key] for key in data.files if key.startswith(prefix)}
            if arrays:
                references[path.stem] = arrays
    return references
