"""The run's folder and the files it writes: one temp file renamed over its target, stale temp files
removed, the summary, the refusal to start over an unfinished run.

**Files.** Everything a run writes (``curve.csv``, ``curve.png``, ``model.zip``, ``summary.json``,
``checkpoint.zip``) goes to a temp file in the same folder, ``<name>.tmp-<random>``, that is then
renamed over the target (`atomic_path`): a kill leaves the old file or the new one, never half of
one. Temp files left by a killed run are removed when a run starts or resumes in the folder
(`prepare_run_dir`), which also refuses a new run over another method's finished run (a flat_marl
SAC run and a PPO one of the same task and seed share ``out/flat_marl/<task>_s<seed>``). ``summary.json``
keeps each config value's JSON type (`config_values`).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
from pathlib import Path
from typing import Any

from coopskill_envs.core.files import TEMP_MARK, atomic_path
from primitives.precision import DEVICES

#: The checkpoint file in a run folder.
CHECKPOINT = "checkpoint.zip"


class RunError(ValueError):
    """A run folder that cannot be started or resumed, or a checkpoint that cannot be read."""


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as temp:
        temp.write_text(text)


def remove_stale_temp_files(run_dir: Path) -> list[Path]:
    """Delete the temp files (and folders) of `atomic_path` that a killed run left in ``run_dir``."""
    removed = []
    for stale in Path(run_dir).glob(f"*{TEMP_MARK}*"):
        if stale.is_dir():
            shutil.rmtree(stale)
        else:
            stale.unlink(missing_ok=True)
        removed.append(stale)
    return removed


def check_run_options(config: Any) -> None:
    """The checks of `baselines.run.options.RunOptions` (``video``, ``model``, ``resume``,
    ``checkpoint_every``, ``log_every_s``, ``device``, ``validation_episodes``): a ValueError
    naming the option and value."""
    validation = getattr(config, "validation_episodes", None)
    if validation is not None and (isinstance(validation, bool) or not isinstance(validation, int)
                                   or validation < 0):
        raise ValueError(f"--validation-episodes must be an integer >= 0 (or None: as --eval-episodes), "
                         f"got {validation!r}")
    if config.video is not None and config.model is None:
        raise ValueError("--video needs --model MODEL")
    if config.checkpoint_every is not None and config.checkpoint_every < 0:
        raise ValueError(f"checkpoint_every must be >= 0 or None, got {config.checkpoint_every}")
    if config.resume is not None and config.model is not None:
        raise ValueError("give --resume RUN_FOLDER or --model MODEL, not both")
    if not config.log_every_s > 0:
        raise ValueError(f"log_every_s must be positive, got {config.log_every_s}")
    if config.device not in DEVICES:
        raise ValueError(f"device must be one of {list(DEVICES)}, got {config.device!r}")


def finished_method(run_dir: Path) -> str | None:
    """The ``method`` of the finished run in ``run_dir`` (its ``summary.json``), or None where there
    is none or it cannot be read."""
    try:
        summary = json.loads((Path(run_dir) / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    method = summary.get("method") if isinstance(summary, dict) else None
    return method if isinstance(method, str) else None


def prepare_run_dir(run_dir: Path, *, resuming: bool, method: str | None = None) -> None:
    """Create ``run_dir`` and clear stale temp files; refuse to start a new run over the
    checkpoint of an unfinished one (that is what ``--resume`` is for), or, given this run's
    ``method``, over a finished run of another method, whose files it would replace."""
    run_dir = Path(run_dir)
    if resuming and not (run_dir / CHECKPOINT).is_file():
        raise RunError(f"--resume: no {CHECKPOINT} in {run_dir} (a finished run deletes its checkpoint)")
    run_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_temp_files(run_dir)
    if not resuming and (run_dir / CHECKPOINT).is_file():
        raise RunError(
            f"{run_dir} holds the checkpoint of an unfinished run: pass --resume {run_dir} to "
            f"continue it, or delete {run_dir / CHECKPOINT} to start over"
        )
    finished = None if resuming or method is None else finished_method(run_dir)
    if finished is not None and finished != method:
        raise RunError(
            f"{run_dir} holds a finished {finished} run: a new {method} run would replace its files; "
            f"give it another --out"
        )


def config_values(config: Any) -> dict[str, Any]:
    """A config dataclass as JSON values of their own types (paths as strings, tuples as lists)."""

    def plain(value: Any) -> Any:
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if isinstance(value, (tuple, list)):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {str(k): plain(v) for k, v in value.items()}
        return value

    return {f.name: plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


def write_summary(run_dir: Path, summary: dict[str, Any]) -> None:
    """Write ``summary.json``, with the machine line of where it ran where the summary has none
    (a stored run names its machine: scripts/build_results.py refuses one that does not)."""
    from primitives.precision import machine_line

    summary = {**summary, "machine": summary.get("machine") or machine_line()}
    atomic_write_text(Path(run_dir) / "summary.json", json.dumps(summary, indent=2) + "\n")


def finish_run(run_dir: Path, summary: dict[str, Any]) -> None:
    """Write ``summary.json``, then drop the checkpoint: the run is complete."""
    write_summary(run_dir, summary)
    (Path(run_dir) / CHECKPOINT).unlink(missing_ok=True)


