"""Files written whole or not at all: a temp file beside the target, renamed over it at the end.

The one atomic writer of the project: the run layer's checkpoints and records
(`baselines.run`), the doc pictures' recorded states (`coopskill_envs.play.SceneStates`) and the
test data's recorders use it, so that a kill mid-write never leaves a truncated file behind.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

#: In the name of every temp file of :func:`atomic_path` (a killed writer's are found by it).
TEMP_MARK = ".tmp"


def run_folder(out: str | os.PathLike, method: str, task: str, seed: int) -> Path:
    """Where a new run goes: ``out/<method>/<task>_s<seed>``, the one layout of every command that
    writes a run (the trainers, ``random_skills``, and ``primitives.train`` with its objective as
    the method and its robot as the task), so two methods given one ``--out`` never share a folder."""
    return Path(out) / method / f"{task}_s{seed}"


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """A temp path beside ``path`` to write to; renamed over ``path`` when the block ends without
    an exception, deleted otherwise."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # Named, not created (as mkstemp would, with mode 0600): the writer creates it with the
    # permissions any new file gets.
    temp = path.with_name(f"{path.name}{TEMP_MARK}-{secrets.token_hex(6)}")
    try:
        yield temp
        os.replace(temp, path)
    finally:
        temp.unlink(missing_ok=True)
