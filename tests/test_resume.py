"""Checkpoints and --resume of the SB3 trainers (baselines.run), and the run folder's files."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import torch
from helpers import LinearPrimitive, killed_after_first_checkpoint

from baselines import compare, flat_her, flat_marl, hier_her
from baselines.run import MOVED_MODULES, checkpoints, files

REPO = Path(__file__).resolve().parents[1]


def _policy_tensors(model_zip: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(model_zip) as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def _curve(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "curve.csv") as f:
        return list(csv.DictReader(f))


def _summary(run_dir: Path) -> dict:
    summary = json.loads((run_dir / "summary.json").read_text())
    summary.pop("wall_time_s")
    summary["config"].pop("out")
    summary["config"].pop("resume")
    summary["config"].pop("checkpoint_every")
    return summary


def _assert_same_run(uninterrupted: Path, resumed: Path) -> None:
    a, b = _policy_tensors(uninterrupted / "model.zip"), _policy_tensors(resumed / "model.zip")
    assert a.keys() == b.keys()
    different = [name for name in a if not torch.equal(a[name], b[name])]
    assert not different, different
    assert _curve(uninterrupted) == _curve(resumed)
    assert _summary(uninterrupted) == _summary(resumed)
    # The best model on validation: the same policy (in process, the same file's every tensor).
    best = [_policy_tensors(run / "best_model.zip") for run in (uninterrupted, resumed)]
    assert best[0].keys() == best[1].keys()
    assert not [name for name in best[0] if not torch.equal(best[0][name], best[1][name])]


def test_hier_her_resumed_mid_episode_ends_with_the_same_model_bit_for_bit(tmp_path):
    # 73 skill choices is inside the 15th episode (5 choices of 10 steps each at max_cycles 50).
    # In this process (the env process's resume is tests/test_env_process.py's; the CLI test below
    # resumes with both processes); a small buffer, since SB3 allocates all of it.
    settings = dict(env_steps=2000, learning_starts=500, eval_freq=1000, eval_episodes=1, batch_size=32,
                    max_cycles=50, hidden_size=32, checkpoint_every=730, progress=False,
                    buffer_size=20_000, eval_process=False, env_process=False)
    # The uninterrupted run writes no checkpoint: writing them changes nothing in the training.
    whole = hier_her.HierHerConfig(out=tmp_path / "whole", **{**settings, "checkpoint_every": 0})
    hier_her.train(whole, primitives=LinearPrimitive())
    cut = hier_her.HierHerConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        hier_her.train(cut, primitives=LinearPrimitive())
    state = checkpoints.read_checkpoint(cut.run_dir).state
    assert state["num_timesteps"] == 73 and len(state["episode"].actions) == 73 % 5
    assert not (cut.run_dir / "model.zip").exists()
    resumed = checkpoints.resumed_config(hier_her.HierHerConfig(resume=cut.run_dir, progress=False))
    hier_her.train(resumed, primitives=LinearPrimitive())
    assert not (cut.run_dir / files.CHECKPOINT).exists()  # a finished run drops its checkpoint
    _assert_same_run(whole.run_dir, cut.run_dir)


def test_flat_her_resumed_ends_with_the_same_model_bit_for_bit_on_every_task(tmp_path, env_module):
    # The replayed episode is the second one after the seeded reset: on every task, an episode
    # rebuilt in a fresh env from the generator state before its reset is the one that was cut.
    settings = dict(task=env_module.__name__.rpartition(".")[2], env_steps=200, learning_starts=50,
                    eval_freq=100, eval_episodes=1, batch_size=32, max_cycles=60, hidden_size=32,
                    checkpoint_every=73, progress=False, buffer_size=1_000, eval_process=False)
    whole = flat_her.FlatHerConfig(out=tmp_path / "whole", **{**settings, "checkpoint_every": 0})
    flat_her.train(whole)
    cut = flat_her.FlatHerConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        flat_her.train(cut)
    # train_freq 10: the checkpoint waits for the rollout boundary after step 73
    assert checkpoints.read_checkpoint(cut.run_dir).state["num_timesteps"] == 80
    flat_her.train(checkpoints.resumed_config(flat_her.FlatHerConfig(resume=cut.run_dir, progress=False)))
    _assert_same_run(whole.run_dir, cut.run_dir)


_MARL_SETTINGS = dict(env_steps=300, num_copies=2, n_steps=50, batch_size=100, n_epochs=1, eval_freq=100,
                      eval_episodes=1, max_cycles=40, hidden_size=32, checkpoint_every=100, progress=False)


@pytest.mark.parametrize("variant", [
    dict(algo="ppo", vectorization="supersuit"),
    dict(algo="sac", vectorization="batched", step_threads=2, env_steps=200, learning_starts=100,
         batch_size=32),
], ids=["ppo-supersuit", "sac-batched"])
def test_flat_marl_resumed_mid_episode_ends_with_the_same_model_bit_for_bit(tmp_path, variant):
    settings = {**_MARL_SETTINGS, **variant}
    whole = flat_marl.FlatMarlConfig(out=tmp_path / "whole", **{**settings, "checkpoint_every": 0})
    flat_marl.train(whole)
    cut = flat_marl.FlatMarlConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        flat_marl.train(cut)
    state = checkpoints.read_checkpoint(cut.run_dir).state
    # 100 team steps, 50 of each copy, in episodes of 40: both copies 10 steps into their second
    assert state["num_timesteps"] == 2 * 100 and [len(r.actions) for r in state["episode"]] == [10, 10]
    flat_marl.train(checkpoints.resumed_config(flat_marl.FlatMarlConfig(resume=cut.run_dir, progress=False)))
    _assert_same_run(whole.run_dir, cut.run_dir)


def test_flat_marl_with_worker_processes_resumes_to_the_budget_with_the_same_curve_before_the_checkpoint(
        tmp_path):
    settings = {**_MARL_SETTINGS, "num_workers": 1}
    whole = flat_marl.FlatMarlConfig(out=tmp_path / "whole", **settings)
    flat_marl.train(whole)
    cut = flat_marl.FlatMarlConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        flat_marl.train(cut)
    assert checkpoints.read_checkpoint(cut.run_dir).state["episode"] is None  # the copies are out of reach
    at = 100
    summary = flat_marl.train(checkpoints.resumed_config(flat_marl.FlatMarlConfig(resume=cut.run_dir,
                                                                          progress=False)))
    whole_curve, cut_curve = _curve(whole.run_dir), _curve(cut.run_dir)
    # Not bit for bit past the checkpoint (the copies restart their episodes, see baselines.run),
    # but the same evaluations at the same steps, identical up to the checkpoint.
    assert [r["timesteps"] for r in whole_curve] == [r["timesteps"] for r in cut_curve]
    assert [r for r in whole_curve if int(r["low_level_steps"]) <= at] == \
        [r for r in cut_curve if int(r["low_level_steps"]) <= at]
    assert summary["low_level_steps"] == _summary(whole.run_dir)["low_level_steps"]
    assert summary["gradient_steps"] == _summary(whole.run_dir)["gradient_steps"]
    assert flat_marl.load_sb3_model(cut.run_dir / "model.zip").num_timesteps == 2 * 300


def test_hier_her_cli_killed_mid_training_resumes_and_finishes(tmp_path):
    from stable_baselines3 import SAC

    out = tmp_path / "runs"
    run_dir = out / "hier_her" / "two_ant_reach_v0_s0"
    # In env steps: 200 skill choices, learning after 50, evaluations every 100, checkpoints every 50.
    command = [sys.executable, "-m", "baselines.hier_her", "--env-steps", "2000", "--learning-starts", "500",
               "--eval-freq", "1000", "--eval-episodes", "1", "--checkpoint-every", "500",
               "--buffer-size", "20000",
               "--max-cycles", "50", "--batch-size", "32", "--hidden-size", "32", "--no-progress",
               "--out", str(out)]
    environment = {**os.environ, "PYTHONPATH": str(REPO)}
    process = subprocess.Popen(command, cwd=tmp_path, env=environment, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not (run_dir / files.CHECKPOINT).is_file():
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "no checkpoint after 120 s"
        time.sleep(0.01)
    os.kill(process.pid, signal.SIGKILL)
    assert process.wait() == -signal.SIGKILL
    assert not (run_dir / "summary.json").exists()  # killed before the end
    (run_dir / "curve.csv.tmp-stale").write_text("left by a killed writer")
    # The CLI's checkpoint loads outside the CLI too (compare resumes runs in its own process).
    assert type(checkpoints.read_checkpoint(run_dir).state["config"]) is hier_her.HierHerConfig

    resumed = subprocess.run([sys.executable, "-m", "baselines.hier_her", "--resume", str(run_dir),
                              "--no-progress"], cwd=tmp_path, env=environment, capture_output=True,
                             text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert not list(run_dir.glob("*.tmp*")) and not (run_dir / files.CHECKPOINT).exists()
    assert [int(r["timesteps"]) for r in _curve(run_dir)] == [0, 100, 200]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["trainer_steps"] == 200 and summary["config"]["seed"] == 0
    config = hier_her.HierHerConfig(max_cycles=50)
    model = SAC.load(run_dir / "model.zip", env=hier_her.make_env(config), device="cpu")
    assert model.num_timesteps == 200


def test_run_folder_rules(tmp_path):
    config = hier_her.HierHerConfig(out=tmp_path)
    with pytest.raises(files.RunError, match="no checkpoint.zip in"):
        checkpoints.resumed_config(hier_her.HierHerConfig(resume=tmp_path / "nowhere"))
    config.run_dir.mkdir(parents=True)
    (config.run_dir / files.CHECKPOINT).write_bytes(b"not a zip")
    with pytest.raises(files.RunError, match="--resume"):  # a new run does not overwrite an unfinished one
        files.prepare_run_dir(config.run_dir, resuming=False)
    with pytest.raises(files.RunError, match="not a readable checkpoint"):
        checkpoints.read_checkpoint(config.run_dir)
    (config.run_dir / files.CHECKPOINT).unlink()
    (config.run_dir / "summary.json").write_text('{"method": "mappo", "task": "two_ant_reach_v0"}')
    with pytest.raises(files.RunError, match=r"holds a finished mappo run: a new hier_her run would replace"):
        files.prepare_run_dir(config.run_dir, resuming=False, method="hier_her")
    files.prepare_run_dir(config.run_dir, resuming=False, method="mappo")  # the same method's rerun
    (config.run_dir / "summary.json").write_text("not json")
    files.prepare_run_dir(config.run_dir, resuming=False, method="hier_her")  # no readable summary
    with pytest.raises(ValueError, match="not both"):
        hier_her.HierHerConfig(resume=tmp_path, model=tmp_path / "model.zip")
    with pytest.raises(ValueError, match="checkpoint_every"):
        flat_marl.FlatMarlConfig(checkpoint_every=-1)


def test_resume_refuses_flags_that_contradict_the_saved_run(tmp_path):
    config = flat_her.FlatHerConfig(env_steps=100, learning_starts=20, eval_freq=50, eval_episodes=1,
                                    batch_size=16, max_cycles=20, hidden_size=16, out=tmp_path,
                                    progress=False)
    with killed_after_first_checkpoint():
        flat_her.train(config)
    with pytest.raises(files.RunError, match=r"--learning-rate \(given 0.5, the run has 0.001\)"):
        checkpoints.resumed_config(flat_her.FlatHerConfig(resume=config.run_dir, learning_rate=0.5))
    with pytest.raises(files.RunError, match="a FlatHerConfig run, not HierHerConfig"):
        checkpoints.resumed_config(hier_her.HierHerConfig(resume=config.run_dir))
    same = checkpoints.resumed_config(flat_her.FlatHerConfig(resume=config.run_dir, env_steps=100))
    # compare picks an interrupted run up again
    assert compare._continuing(config) == dataclasses.replace(same, progress=False)
    assert same.env_steps == 100 and same.resume == config.run_dir and same.progress  # a runtime flag


def test_atomic_path_replaces_whole_files_only(tmp_path):
    target = tmp_path / "curve.csv"
    files.atomic_write_text(target, "old")
    with pytest.raises(RuntimeError):
        with files.atomic_path(target) as temp:
            temp.write_text("half")
            raise RuntimeError("killed mid-write")
    assert target.read_text() == "old" and sorted(tmp_path.iterdir()) == [target]
    plain = tmp_path / "plain"
    plain.write_text("")
    assert target.stat().st_mode == plain.stat().st_mode  # a temp file's 0600 is not carried over
    plain.unlink()
    (tmp_path / "model.zip.tmp-123").write_text("stale")
    (tmp_path / "checkpoint.zip.tmp-x").mkdir()
    assert len(files.remove_stale_temp_files(tmp_path)) == 2 and sorted(tmp_path.iterdir()) == [target]


def test_summary_keeps_config_types():
    values = files.config_values(hier_her.HierHerConfig(max_cycles=50))
    assert values["seed"] == 0 and values["max_cycles"] == 50 and values["gamma"] == 0.95
    assert values["progress"] is True and values["action_scale"] is None and values["out"] == "runs"
    json.dumps(values)



@pytest.mark.parametrize("old", sorted(MOVED_MODULES))
def test_a_module_that_moved_into_a_folder_is_not_importable_by_its_former_name(old, tmp_path):
    """No import hook maps a former name to its module. Pickles (state.pkl, replay_buffer.pkl) and
    SB3's saved data name classes by the module they were in when saved, so a checkpoint saved
    before the folders no longer loads: the error names the module it moved to."""
    import importlib

    new = MOVED_MODULES[old]
    with pytest.raises(ModuleNotFoundError, match=rf"^No module named '{old}'$"):
        importlib.import_module(old)
    with pytest.raises(ModuleNotFoundError, match=rf"^{old} moved to {new}; "):
        exec(f"from baselines import {old.rpartition('.')[2]}", {})
    with zipfile.ZipFile(tmp_path / files.CHECKPOINT, "w") as archive:
        archive.writestr("state.pkl", f"c{old}\nSomeClass\n.".encode())
    expected = (rf"checkpoint.zip is not a readable checkpoint \({old} moved to {new}; a file saved before "
                rf"the move names its classes by {old} and loads only with the version that wrote it\)")
    with pytest.raises(files.RunError, match=expected):
        checkpoints.read_checkpoint(tmp_path)
    assert importlib.import_module(new).__name__ == new


def test_an_sb3_model_saved_before_the_folders_is_refused_naming_the_module_it_moved_to(tmp_path):
    """SB3 stores the policy and buffer classes by reference (cloudpickle) in the model's ``data``."""
    import base64

    from baselines.play import load_sb3_model
    from coopskill_envs.core.errors import PolicyError

    reference = base64.b64encode(b"cbaselines.her\nUnreachedGoalHerReplayBuffer\n.").decode()
    with zipfile.ZipFile(tmp_path / "model.zip", "w") as archive:
        archive.writestr("data", json.dumps({"policy_class": {":serialized:": reference}}))
    with pytest.raises(PolicyError, match=r"model.zip is not a readable SB3 PPO or SAC model "
                                          r"\(baselines.her moved to baselines.sac.her; "):
        load_sb3_model(tmp_path / "model.zip")


def test_a_pickle_of_the_former_run_module_loads():
    from baselines.run.episodes import EpisodeRecord

    assert pickle.loads(b"cbaselines.run\nEpisodeRecord\n.") is EpisodeRecord
