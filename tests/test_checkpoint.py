"""primitives.checkpoint: every corrupt or foreign file is a CheckpointError naming the file, shipped
weights are checked against their manifest, files carry checksums, and loading a frozen policy
imports no trainer."""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

import primitives
from primitives import checkpoint
from primitives.checkpoint import (
    CHECKPOINT_FORMAT,
    MANIFEST_NAME,
    POLICY_FORMAT,
    CheckpointError,
    ChecksumWarning,
)


@pytest.fixture(scope="module")
def ant_state() -> dict:
    state = checkpoint.load(primitives.shipped_weights("ant"), POLICY_FORMAT)
    return {k: v for k, v in state.items() if k != "checksum"}


@pytest.fixture()
def policy_file(tmp_path, ant_state) -> Path:
    return checkpoint.save(ant_state, tmp_path / "policy.pt")


def _record_data_offset(path: Path, suffix: str) -> tuple[int, int]:
    """Where the bytes of the zip record whose name ends in ``suffix`` start, and how many."""
    with zipfile.ZipFile(path) as archive:
        info = next(i for i in archive.infolist() if i.filename.endswith(suffix))
    raw = path.read_bytes()
    name_length, extra_length = struct.unpack("<HH", raw[info.header_offset + 26:info.header_offset + 30])
    return info.header_offset + 30 + name_length + extra_length, info.file_size


def _flip_byte(path: Path, suffix: str, index: int) -> None:
    start, size = _record_data_offset(path, suffix)
    assert index < size
    raw = bytearray(path.read_bytes())
    raw[start + index] ^= 0x10
    path.write_bytes(bytes(raw))


def _make_truncated(path: Path, state: dict) -> None:
    checkpoint.save(state, path)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _make_not_a_zip(path: Path, state: dict) -> None:
    path.write_text("weights, honestly\n")


def _make_random_bytes(path: Path, state: dict) -> None:
    path.write_bytes(np.random.default_rng(0).bytes(4096))


def _make_empty(path: Path, state: dict) -> None:
    path.write_bytes(b"")


def _make_zip_not_torch(path: Path, state: dict) -> None:
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("readme.txt", "not a torch archive")


class _Opaque:
    pass


def _make_pickled_object(path: Path, state: dict) -> None:
    torch.save({"format": POLICY_FORMAT, "payload": _Opaque()}, path)


def _make_list(path: Path, state: dict) -> None:
    torch.save([torch.zeros(3)], path)


def _make_no_format(path: Path, state: dict) -> None:
    torch.save({k: v for k, v in state.items() if k != "format"}, path)


def _make_no_policy(path: Path, state: dict) -> None:
    torch.save({k: v for k, v in state.items() if k != "policy"}, path)


def _make_wrong_format(path: Path, state: dict) -> None:
    torch.save({**state, "format": CHECKPOINT_FORMAT}, path)


def _make_unknown_format(path: Path, state: dict) -> None:
    torch.save({**state, "format": "primitives-policy-v0"}, path)


def _make_wrong_shape(path: Path, state: dict) -> None:
    tensors = dict(state["policy"])
    tensors["net.weights.0"] = torch.zeros(30, 128)
    checkpoint.save({**state, "policy": tensors}, path)  # a valid checksum: the shapes are what is wrong


def _make_wrong_parameter_names(path: Path, state: dict) -> None:
    tensors = {k.replace("net.", "mlp."): v for k, v in state["policy"].items()}
    checkpoint.save({**state, "policy": tensors}, path)


def _make_bad_size_field(path: Path, state: dict) -> None:
    checkpoint.save({**state, "hidden_size": "128"}, path)


def _make_flipped_tensor_byte(path: Path, state: dict) -> None:
    checkpoint.save(state, path)
    _flip_byte(path, "data/1", 1000)


def _make_flipped_pickle_byte(path: Path, state: dict) -> None:
    checkpoint.save(state, path)
    _flip_byte(path, "data.pkl", 40)


def _make_edited_tensor(path: Path, state: dict) -> None:
    """One weight changed and the file re-saved whole (zip CRCs right) without a new checksum."""
    checkpoint.save(state, path)
    edited = torch.load(path, weights_only=True)
    edited["policy"]["net.weights.1"][3, 4] += 1e-3
    torch.save(edited, path)


def _make_edited_metadata(path: Path, state: dict) -> None:
    checkpoint.save(state, path)
    edited = torch.load(path, weights_only=True)
    edited["skill_input"] = "xy"
    torch.save(edited, path)


CASES = {
    "empty": (_make_empty, "is empty"),
    "truncated": (_make_truncated, "not a zip archive"),
    "not a zip": (_make_not_a_zip, "not a zip archive"),
    "random bytes": (_make_random_bytes, "not a zip archive"),
    "a zip, not torch": (_make_zip_not_torch, "corrupt or unreadable torch file"),
    "unpicklable object": (_make_pickled_object, r"weights_only.*_Opaque"),
    "not a dict": (_make_list, "holds a list"),
    "no format key": (_make_no_format, "no 'format' key"),
    "no policy key": (_make_no_policy, r"without the key\(s\) \['policy'\]"),
    "a checkpoint's format": (_make_wrong_format,
                              "its format is 'primitives-checkpoint-v1', that of a training"),
    "an unknown format": (_make_unknown_format, "its format is 'primitives-policy-v0'"),
    "wrong tensor shape": (_make_wrong_shape, r"'net.weights.0' has shape \(30, 128\), the network "
                                              r"expects \(29, 128\)"),
    "wrong parameter names": (_make_wrong_parameter_names, r"missing parameters \['net.biases.0'"),
    "bad size field": (_make_bad_size_field, "'hidden_size' is '128', expected a positive integer"),
    "flipped tensor byte": (_make_flipped_tensor_byte, r"checksum mismatch in zip record '.*data/1'"),
    "flipped pickle byte": (_make_flipped_pickle_byte, r"checksum mismatch in zip record '.*data.pkl'"),
    "edited tensor": (_make_edited_tensor, "checksum mismatch: the file records sha256:"),
    "edited metadata": (_make_edited_metadata, "checksum mismatch: the file records sha256:"),
}


def _assert_refused(path: Path, message: str) -> CheckpointError:
    with pytest.raises(CheckpointError, match=message) as info:
        primitives.load(path)
    assert isinstance(info.value, ValueError)
    assert str(path) in str(info.value), "the message does not name the file"
    return info.value


@pytest.mark.parametrize("case", CASES)
def test_corrupt_wrong_or_tampered_files_are_refused_naming_the_file(case, tmp_path, ant_state):
    make, message = CASES[case]
    path = tmp_path / "policy.pt"
    make(path, ant_state)
    _assert_refused(path, message)


def test_missing_file_and_directory(tmp_path):
    _assert_refused(tmp_path / "nope.pt", "does not exist")
    folder = tmp_path / "run.pt"
    folder.mkdir()
    _assert_refused(folder, "is a directory, expected a .pt file")


def test_a_policy_given_as_checkpoint_says_so(policy_file):
    with pytest.raises(CheckpointError, match="its format is 'primitives-policy-v1', that of a policy file"):
        checkpoint.load(policy_file, CHECKPOINT_FORMAT)


def test_saved_files_round_trip_with_their_checksum(policy_file, ant_state):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        state = checkpoint.load(policy_file, POLICY_FORMAT)
    assert state["checksum"] == checkpoint.checksum(ant_state)
    for name, tensor in ant_state["policy"].items():
        assert torch.equal(state["policy"][name], tensor)
    assert not list(policy_file.parent.glob(".*tmp*"))


def test_checksum_sees_every_value():
    base = {"format": POLICY_FORMAT, "policy": {"w": torch.ones(2, 3)}, "trained": {"epochs": 3}}
    digest = checkpoint.checksum(base)
    assert checkpoint.checksum({**base, "checksum": "sha256:0"}) == digest, "its own entry counts"
    variants = [
        {**base, "policy": {"w": torch.ones(3, 2)}},                    # shape
        {**base, "policy": {"w": torch.ones(2, 3, dtype=torch.float64)}},  # dtype
        {**base, "policy": {"v": torch.ones(2, 3)}},                    # name
        {**base, "trained": {"epochs": 3.0}},                           # type of a value
        {**base, "trained": {"epochs": 4}},                             # value
    ]
    changed = base["policy"]["w"].clone()
    changed.view(-1).view(torch.uint8)[5] ^= 1  # one bit of one float
    variants.append({**base, "policy": {"w": changed}})
    assert all(checkpoint.checksum(v) != digest for v in variants)


def test_files_without_checksum_load_with_a_warning_until_one_is_added(tmp_path, ant_state):
    path = tmp_path / "old_policy.pt"
    torch.save(ant_state, path)  # as written before checksums
    with pytest.warns(ChecksumWarning, match="has no checksum"):
        primitives.load(path)
    assert checkpoint.main(["--add-checksum", str(path)]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        policy = primitives.load(path)
    shipped = primitives.load("ant")
    obs = np.linspace(-1, 1, 27)
    np.testing.assert_array_equal(policy(obs, np.array([0.6, 0.8])), shipped(obs, np.array([0.6, 0.8])))


def test_a_failed_save_keeps_the_old_file_and_leaves_no_temp(tmp_path, ant_state, monkeypatch):
    path = checkpoint.save(ant_state, tmp_path / "policy.pt")
    before = path.read_bytes()

    def save_that_dies(obj, f):
        f.write(b"PK half a file")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", save_that_dies)
    with pytest.raises(OSError, match="disk full"):
        checkpoint.save({**ant_state, "algo": "diayn"}, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.pt"]


def test_stale_temp_files_are_recognised_by_their_writer_only(tmp_path):
    names = [
        ".checkpoint.pt.tmp-4242-0badc0de",  # this writer's
        ".checkpoint.pt.tmp8121",  # the writer before it
        ".policy.pt.tmp-17-00ff00ff",
        ".checkpoint.pt.tmp-notes",  # not a name either writer makes
        ".events.tmp-1-abcdef01",
        "checkpoint.pt",
    ]
    for name in names:
        (tmp_path / name).write_bytes(b"x")
    removed = checkpoint.remove_stale_temp_files(tmp_path, ["checkpoint.pt", "policy.pt"])
    assert sorted(p.name for p in removed) == sorted(names[:3])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names[3:])
    assert checkpoint.temp_name(tmp_path / "policy.pt").name.startswith(".policy.pt.tmp-")


# --- the shipped weights and their manifest ----------------------------------------------------
def test_shipped_weights_are_all_listed_checksummed_and_verified():
    folder = checkpoint.shipped_weights_dir()
    files = checkpoint.check_shipped()
    assert [p.name for p in files] == ["ant.pt", "ant_diayn.pt", "arm.pt", "arm_object.pt", "arm_speed.pt"]
    assert sorted(checkpoint.read_manifest(folder)) == [p.name for p in files]
    for path in files:
        state = torch.load(path, weights_only=True)
        assert state["checksum"] == checkpoint.checksum(state)
    assert checkpoint.main(["--check"]) == 0


@pytest.fixture()
def weights_copy(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "weights"
    shutil.copytree(checkpoint.shipped_weights_dir(), folder)
    monkeypatch.setattr(checkpoint, "shipped_weights_dir", lambda: folder)
    return folder


def test_a_shipped_file_with_a_wrong_hash_is_refused(weights_copy):
    assert primitives.load("ant").robot == "ant"
    expected = checkpoint.read_manifest(weights_copy)["ant.pt"]
    # A byte of the record torch never reads for the weights: only the manifest can notice.
    _flip_byte(weights_copy / "ant.pt", "serialization_id", 3)
    actual = checkpoint.file_sha256(weights_copy / "ant.pt")
    for given in ("ant", weights_copy / "ant.pt"):
        with pytest.raises(CheckpointError, match="sha256 mismatch") as info:
            primitives.load(given)
        message = str(info.value)
        assert str(weights_copy / "ant.pt") in message and expected in message and actual in message
    assert primitives.load("arm").robot == "arm", "the other files are still fine"


def test_an_unlisted_shipped_file_is_refused_until_the_manifest_is_rewritten(weights_copy, capsys):
    shutil.copy(weights_copy / "ant.pt", weights_copy / "ant_v2.pt")
    with pytest.raises(CheckpointError, match=r"ant_v2.pt: shipped weight file not listed in .*SHA256SUMS"):
        primitives.load("ant_v2")
    assert checkpoint.main(["--check"]) == 2
    assert "ant_v2.pt: shipped weight file not listed" in capsys.readouterr().err
    assert checkpoint.main(["--manifest"]) == 0
    assert primitives.load("ant_v2").robot == "ant"
    (weights_copy / "ant_v2.pt").unlink()
    with pytest.raises(CheckpointError, match=r"lists \['ant_v2.pt'\], which are not in"):
        checkpoint.check_shipped()


def test_the_manifest_refuses_a_file_without_checksum(weights_copy, ant_state):
    torch.save(ant_state, weights_copy / "ant.pt")
    before = (weights_copy / MANIFEST_NAME).read_text()
    with pytest.raises(CheckpointError, match="has no checksum; shipped files need one"):
        checkpoint.write_manifest()
    assert (weights_copy / MANIFEST_NAME).read_text() == before


def test_a_missing_or_malformed_manifest_is_refused(weights_copy):
    manifest = weights_copy / MANIFEST_NAME
    manifest.write_text("0123  ant.pt\n")
    with pytest.raises(CheckpointError, match=r"SHA256SUMS:1: expected '<64 hex digits>  <file name>'"):
        primitives.load("ant")
    manifest.unlink()
    with pytest.raises(CheckpointError, match="SHA256SUMS: missing"):
        primitives.load("ant")


def test_loading_a_frozen_policy_imports_no_trainer():
    root = str(Path(primitives.__file__).resolve().parents[1])  # this checkout, not an installed copy
    code = (
        f"import sys; sys.path.insert(0, {root!r})\n"
        "import primitives.policy\n"
        "primitives.load('ant')\n"
        "print(sorted(m for m in ('primitives.train', 'primitives.replay', 'primitives.rollout',"
        " 'primitives.agent', 'scipy') if m in sys.modules))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                            timeout=120)
    assert result.stdout.strip() == "[]", result.stdout


def test_checkpoint_error_is_still_importable_from_the_trainer():
    from primitives.train import CheckpointError as TrainCheckpointError

    assert TrainCheckpointError is CheckpointError and issubclass(CheckpointError, ValueError)
