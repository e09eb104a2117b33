"""The primitives' file formats: policy files, training checkpoints, and the shipped weights' manifest.

Both :mod:`primitives.policy` (loading a frozen primitive) and :mod:`primitives.train` (writing and
resuming runs) read and write through this module, which imports neither of them.

* A file is a `torch.save` zip archive holding one dict with a ``"format"`` key
  (:data:`POLICY_FORMAT` or :data:`CHECKPOINT_FORMAT`) and a ``"checksum"``: the sha256 of every
  value in the dict (tensors by name, dtype, shape and bytes; other values by type and repr) in
  sorted key order, computed by :func:`save` and checked by :func:`load`. Files written before
  checksums existed load with a :class:`ChecksumWarning`.
* :func:`save` writes a temporary file ``.<name>.tmp-<pid>-<random>`` in the same folder, fsyncs
  it and renames it over the target, so a kill leaves the old file or the new one, never half of
  one; :func:`remove_stale_temp_files` deletes what a killed writer left.
* The shipped weights (``primitives/weights/*.pt``) are listed with the sha256 of their bytes in
  ``primitives/weights/SHA256SUMS`` (the format of ``sha256sum``), checked whenever a file of that
  folder is loaded.

Every way a file can be wrong raises :class:`CheckpointError`, a `ValueError` naming the file.

``python -m primitives.checkpoint --manifest`` rewrites the manifest after the shipped weights
changed, ``--check`` verifies them, ``--add-checksum FILE...`` adds a checksum to older files.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import os
import pickle
import re
import secrets
import sys
import warnings
import zipfile
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import torch

POLICY_FORMAT = "primitives-policy-v1"
CHECKPOINT_FORMAT = "primitives-checkpoint-v1"
#: The keys each format needs, besides ``format`` and ``checksum``.
REQUIRED_KEYS = {
    POLICY_FORMAT: ("robot", "algo", "skill_dim", "skill_input", "obs_size", "action_size",
                    "hidden_size", "hidden_layers", "policy"),
    CHECKPOINT_FORMAT: ("config", "epoch", "env_steps", "updates", "wall_time", "agent",
                        "optimizer", "replay", "rng"),
}
#: What each format is, for messages that say which file was given instead.
_DESCRIPTIONS = {
    POLICY_FORMAT: "a policy file such as a run's policy.pt",
    CHECKPOINT_FORMAT: "a training checkpoint such as a run's checkpoint.pt",
}
MANIFEST_NAME = "SHA256SUMS"
_REGENERATE = "python -m primitives.checkpoint --manifest"


class CheckpointError(ValueError):
    """A policy, checkpoint or shipped weight file is missing, corrupt, or not one this package wrote."""


class ChecksumWarning(UserWarning):
    """A file written before checksums: it loads, but corruption in it cannot be detected."""


# --- checksums ---------------------------------------------------------------------------------
def checksum(state: Mapping[str, Any]) -> str:
    """``"sha256:<hex>"`` of everything in ``state`` except its own ``"checksum"`` entry."""
    digest = hashlib.sha256()
    _feed(digest, "", {k: v for k, v in state.items() if k != "checksum"})
    return "sha256:" + digest.hexdigest()


def _feed(digest: Any, path: str, value: Any) -> None:
    if isinstance(value, torch.Tensor):
        tensor = value.detach().cpu().contiguous()
        digest.update(f"{path}\0tensor\0{tensor.dtype}\0{tuple(tensor.shape)}\0".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy().data)
    elif isinstance(value, Mapping):
        digest.update(f"{path}\0dict\0{len(value)}\0".encode())
        for key in sorted(value, key=repr):  # keys are str (state dicts) or int (Adam's state)
            _feed(digest, f"{path}/{key!r}", value[key])
    elif isinstance(value, (list, tuple)):
        digest.update(f"{path}\0{type(value).__name__}\0{len(value)}\0".encode())
        for i, item in enumerate(value):
            _feed(digest, f"{path}/{i}", item)
    elif value is None or isinstance(value, (bool, int, float, str)):
        digest.update(f"{path}\0{type(value).__name__}\0{value!r}\0".encode())
    else:
        raise TypeError(f"cannot checksum a {type(value).__name__} at {path or '/'}")


def file_sha256(path: str | os.PathLike) -> str:
    """The sha256 of a file's bytes, as ``sha256sum`` prints it."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


# --- writing -----------------------------------------------------------------------------------
def temp_name(path: Path) -> Path:
    """Where :func:`save` writes before renaming: ``.<name>.tmp-<pid>-<random>`` beside ``path``."""
    return path.with_name(f".{path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}")


def _stale_temp_pattern(name: str) -> re.Pattern[str]:
    # Also the pattern of the writer before this one, ``.<name>.tmp<pid>``, which a kill left behind.
    return re.compile(re.escape(f".{name}.tmp") + r"(-\d+-[0-9a-f]+|\d+)")


def remove_stale_temp_files(folder: str | os.PathLike, names: Sequence[str]) -> list[Path]:
    """Delete the temporary files that a killed :func:`save` of ``folder/<name>`` left; returns them.

    Only files named like :func:`temp_name`'s are touched. One folder has one writer (a run dir has
    one trainer), so any such file is stale when that writer starts.
    """
    folder = Path(folder)
    removed = []
    for name in names:
        pattern = _stale_temp_pattern(name)
        for candidate in folder.glob(f".{glob.escape(name)}.tmp*"):
            if pattern.fullmatch(candidate.name) and candidate.is_file():
                candidate.unlink(missing_ok=True)
                removed.append(candidate)
    return removed


def save(state: dict[str, Any], path: str | os.PathLike) -> Path:
    """Write ``state`` with its :func:`checksum` to ``path`` atomically; ``state`` is not modified."""
    if state.get("format") not in REQUIRED_KEYS:
        raise ValueError(f"{path}: state has format {state.get('format')!r}, expected one of "
                         f"{sorted(REQUIRED_KEYS)}")
    path = Path(path)
    state = {**state, "checksum": checksum(state)}
    tmp = temp_name(path)
    try:
        with open(tmp, "wb") as f:
            torch.save(state, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    _fsync_folder(path.parent)
    return path


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable (POSIX; Windows cannot open a folder)."""
    if os.name != "posix":
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


# --- reading -----------------------------------------------------------------------------------
def shipped_weights_dir() -> Path:
    """The folder of the weights shipped inside the package, beside its :data:`MANIFEST_NAME`."""
    return Path(str(resources.files("primitives") / "weights"))


def load(path: str | os.PathLike, expected_format: str, *, verify_manifest: bool = True) -> dict[str, Any]:
    """The dict in a file of ``expected_format``, checked; :class:`CheckpointError` if anything is off.

    A file inside :func:`shipped_weights_dir` is first checked against the manifest (unless
    ``verify_manifest`` is false: :func:`write_manifest` reads files not yet listed).
    """
    path = Path(path)
    _check_is_file(path)
    if verify_manifest and _is_shipped(path):
        verify_shipped(path)
    state = _read(path)
    _check_structure(path, state, expected_format)
    stored = state.get("checksum")
    if stored is None:
        warnings.warn(
            f"{path}: has no checksum (written before checksums existed), so corruption in it "
            f"cannot be detected; add one with `python -m primitives.checkpoint --add-checksum {path}`",
            ChecksumWarning, stacklevel=2,
        )
        return state
    if not isinstance(stored, str):
        raise CheckpointError(f"{path}: 'checksum' is a {type(stored).__name__}, expected 'sha256:<hex>'")
    try:
        actual = checksum(state)
    except TypeError as err:
        raise CheckpointError(f"{path}: {err}") from err
    if stored != actual:
        raise CheckpointError(
            f"{path}: checksum mismatch: the file records {stored}, its contents hash to {actual}; "
            "the file is corrupt or was edited"
        )
    return state


def _read(path: Path) -> Any:
    """The unpickled content of a complete, intact torch archive at ``path`` (an existing file)."""
    _check_archive(path)
    try:
        # Plain tensors, dicts, lists and numbers are all these files hold (the numpy generators'
        # states are dicts of ints), so nothing needs allow-listing and no code runs on load.
        return torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        reason = re.search(r"WeightsUnpickler error: (.*?\.)(?:\s|$)", str(err))
        raise CheckpointError(
            f"{path}: cannot be unpickled as plain tensors and values (weights_only): "
            + (reason.group(1) if reason else str(err).strip().split("\n")[0])
        ) from err
    except Exception as err:  # torch raises RuntimeError, OSError, EOFError, ... on bad archives
        raise CheckpointError(
            f"{path}: corrupt or unreadable torch file: {type(err).__name__}: {err}"
        ) from err


def _check_is_file(path: Path) -> None:
    if path.is_dir():
        raise CheckpointError(f"{path}: is a directory, expected a .pt file")
    if not path.exists():
        raise CheckpointError(f"{path}: does not exist")
    if not path.is_file():
        raise CheckpointError(f"{path}: is not a regular file")
    try:
        with open(path, "rb"):
            pass
    except OSError as err:
        raise CheckpointError(f"{path}: cannot be read: {err.strerror or err}") from err
    if path.stat().st_size == 0:
        raise CheckpointError(f"{path}: is empty (0 bytes): corrupt, e.g. a write that never finished")


def _check_archive(path: Path) -> None:
    """The zip layer: present, complete, and every record's CRC-32 right (torch checks none)."""
    if not zipfile.is_zipfile(path):
        raise CheckpointError(
            f"{path}: corrupt or not a torch file: not a zip archive (truncated, or not written by "
            "torch.save)"
        )
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                with archive.open(info) as record:
                    try:
                        while record.read(1 << 20):  # zipfile compares the CRC-32 at the end
                            pass
                    except zipfile.BadZipFile as err:
                        raise CheckpointError(
                            f"{path}: checksum mismatch in zip record {info.filename!r} ({err}): "
                            "the file is corrupt"
                        ) from err
    except CheckpointError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as err:
        raise CheckpointError(f"{path}: corrupt zip archive: {err}") from err


def _check_structure(path: Path, state: Any, expected_format: str) -> None:
    if not isinstance(state, dict):
        raise CheckpointError(
            f"{path}: holds a {type(state).__name__}, expected a dict with format {expected_format!r}"
        )
    if "format" not in state:
        raise CheckpointError(f"{path}: the dict has no 'format' key: not a {expected_format} file "
                              f"(keys: {sorted(map(str, state))[:12]})")
    found = state["format"]
    if found != expected_format:
        hint = _DESCRIPTIONS.get(found)
        raise CheckpointError(
            f"{path}: not a {expected_format} file ({_DESCRIPTIONS[expected_format]}): its format "
            f"is {found!r}" + (f", that of {hint}" if hint else "")
        )
    missing = [key for key in REQUIRED_KEYS[expected_format] if key not in state]
    if missing:
        raise CheckpointError(f"{path}: {expected_format} file without the key(s) {missing} it needs")
    if expected_format == POLICY_FORMAT:
        for key in ("skill_dim", "obs_size", "action_size", "hidden_size", "hidden_layers"):
            value = state[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise CheckpointError(f"{path}: {key!r} is {value!r}, expected a positive integer")
        tensors = state["policy"]
        if not isinstance(tensors, Mapping) or not all(
            isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in tensors.items()
        ):
            raise CheckpointError(f"{path}: 'policy' is not a dict of parameter names to tensors")


def load_module_state(module: torch.nn.Module, tensors: Mapping[str, torch.Tensor], *,
                      path: str | os.PathLike | None, what: str) -> None:
    """``module.load_state_dict(tensors)``, with a :class:`CheckpointError` naming the file, the
    parameter and both shapes instead of torch's ``size mismatch``."""
    where = f"{path}: " if path is not None else ""
    expected = module.state_dict()
    missing = sorted(set(expected) - set(tensors))
    unexpected = sorted(set(tensors) - set(expected))
    if missing or unexpected:
        raise CheckpointError(f"{where}{what} does not match the network: missing parameters "
                              f"{missing}, unexpected {unexpected}")
    for name, target in expected.items():
        given = tensors[name]
        if tuple(given.shape) != tuple(target.shape):
            raise CheckpointError(
                f"{where}{what} parameter {name!r} has shape {tuple(given.shape)}, the network "
                f"expects {tuple(target.shape)}"
            )
    module.load_state_dict(tensors)


# --- the shipped weights' manifest -------------------------------------------------------------
def _is_shipped(path: Path) -> bool:
    return path.resolve().parent == shipped_weights_dir().resolve()


def read_manifest(folder: str | os.PathLike) -> dict[str, str]:
    """File name -> sha256 from ``folder/SHA256SUMS`` (lines ``<hex>  <name>``, as ``sha256sum``)."""
    manifest = Path(folder) / MANIFEST_NAME
    if not manifest.is_file():
        raise CheckpointError(f"{manifest}: missing, so the shipped weights cannot be verified; "
                              f"write it with `{_REGENERATE}`")
    entries = {}
    for number, line in enumerate(manifest.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        match = re.fullmatch(r"([0-9a-f]{64}) [ *](\S.*)", line)
        if match is None:
            raise CheckpointError(f"{manifest}:{number}: expected '<64 hex digits>  <file name>', "
                                  f"got {line!r}")
        entries[match.group(2)] = match.group(1)
    return entries


def verify_shipped(path: str | os.PathLike) -> None:
    """Check a shipped weight file's bytes against the manifest in its folder."""
    path = Path(path)
    manifest = path.parent / MANIFEST_NAME
    entries = read_manifest(path.parent)
    if path.name not in entries:
        raise CheckpointError(
            f"{path}: shipped weight file not listed in {manifest} (listed: {sorted(entries)}); if "
            f"it was added on purpose, run `{_REGENERATE}`"
        )
    actual = file_sha256(path)
    if actual != entries[path.name]:
        raise CheckpointError(
            f"{path}: sha256 mismatch against {manifest}: expected {entries[path.name]}, got "
            f"{actual}; the file is corrupt or was replaced without `{_REGENERATE}`"
        )


def check_shipped(folder: str | os.PathLike | None = None) -> list[Path]:
    """Verify every shipped weight file: each ``.pt`` is listed, each listed file exists, hashes
    match, and each loads as a policy with a valid tensor checksum. Returns the files."""
    folder = Path(folder) if folder is not None else shipped_weights_dir()
    entries = read_manifest(folder)
    absent = sorted(name for name in entries if not (folder / name).is_file())
    if absent:
        raise CheckpointError(f"{folder / MANIFEST_NAME}: lists {absent}, which are not in {folder}")
    files = sorted(folder.glob("*.pt"))
    for path in files:
        verify_shipped(path)
        _load_with_checksum(path)
    return files


def write_manifest(folder: str | os.PathLike | None = None) -> Path:
    """Rewrite ``folder/SHA256SUMS`` (default: the shipped weights) from the ``.pt`` files there.

    Each file must load as a policy with a valid tensor checksum first, so a corrupt file is never
    listed.
    """
    folder = Path(folder) if folder is not None else shipped_weights_dir()
    files = sorted(folder.glob("*.pt"))
    for path in files:
        _load_with_checksum(path)
    text = "".join(f"{file_sha256(path)}  {path.name}\n" for path in files)
    manifest = folder / MANIFEST_NAME
    tmp = temp_name(manifest)
    try:
        tmp.write_text(text)
        os.replace(tmp, manifest)
    finally:
        tmp.unlink(missing_ok=True)
    return manifest


def _load_with_checksum(path: Path) -> dict[str, Any]:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ChecksumWarning)
        try:
            return load(path, POLICY_FORMAT, verify_manifest=False)
        except ChecksumWarning as warning:
            raise CheckpointError(f"{path}: has no checksum; shipped files need one: run "
                                  f"`python -m primitives.checkpoint --add-checksum {path}`") from warning


def add_checksum(path: str | os.PathLike) -> str:
    """Rewrite a policy file or checkpoint that has no checksum with one; returns the checksum.

    Only worth doing for a file known to be intact: the checksum vouches for what is there now.
    """
    path = Path(path)
    _check_is_file(path)
    state = _read(path)
    fmt = state.get("format") if isinstance(state, dict) else None
    if fmt not in REQUIRED_KEYS:
        raise CheckpointError(f"{path}: format {fmt!r} is neither {POLICY_FORMAT!r} nor "
                              f"{CHECKPOINT_FORMAT!r}")
    if "checksum" in state:
        load(path, fmt, verify_manifest=False)  # raises if the one there is wrong
        return state["checksum"]
    _check_structure(path, state, fmt)
    save(state, path)
    return checksum(state)


# --- CLI ---------------------------------------------------------------------------------------
@dataclasses.dataclass
class CheckpointToolConfig:
    """One of --manifest, --check or --add-checksum."""

    manifest: bool = False
    """rewrite primitives/weights/SHA256SUMS from the .pt files there"""
    check: bool = False
    """verify every shipped weight file against the manifest and its checksum"""
    add_checksum: list[Path] | None = None
    """FILE ...: rewrite policy files or checkpoints written without a checksum with one"""
    weights_dir: Path | None = None
    """the folder for --manifest and --check; None: the package's weights"""

    def __post_init__(self) -> None:
        given = [flag for flag, on in (("--manifest", self.manifest), ("--check", self.check),
                                       ("--add-checksum", self.add_checksum is not None)) if on]
        if len(given) != 1:
            raise ValueError(f"expected one of --manifest, --check, --add-checksum FILE..., got "
                             f"{' and '.join(given) or 'none'}")
        if self.add_checksum is not None and not self.add_checksum:
            raise ValueError("--add-checksum expects one file or more, got none")


def main(argv: list[str] | None = None) -> int:
    import tyro

    from coopskill_envs.core.cli import usage_errors_on_one_line

    with usage_errors_on_one_line():
        args = tyro.cli(CheckpointToolConfig, args=argv, prog="python -m primitives.checkpoint",
                        description="Verify the shipped weights, rewrite their SHA256SUMS manifest, or "
                                    "add checksums.", config=(tyro.conf.FlagCreatePairsOff,))
    try:
        if args.manifest:
            manifest = write_manifest(args.weights_dir)
            print(manifest.read_text(), end="")
        elif args.check:
            for path in check_shipped(args.weights_dir):
                print(f"{path}: OK")
        else:
            for path in args.add_checksum:
                print(f"{path}: {add_checksum(path)}")
    except CheckpointError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    from coopskill_envs.core.cli import run_main

    # run_main runs the imported module's main, so that its CheckpointError is the one callers catch.
    run_main(main)
