"""Every command speaks docs/index.md's "Command-line vocabulary"; each deprecated flag warns,
names its replacement and lands on the new field (in the new unit)."""

from __future__ import annotations

import dataclasses
import re
import sys
from pathlib import Path

import pytest

import coopskill_envs
from coopskill_envs import play as env_play
from coopskill_envs import rollout

TASK, SEED, OUT = "--task", "--seed", "--out"
BUDGET, LR, THREADS, DEVICE = "--env-steps", "--learning-rate", "--threads", "--device"
PROGRESS = ("--progress", "--no-progress")

#: The shared flags each command must have (where the flag applies; see docs/index.md for why the
#: others keep their own).
EXPECTED = {
    "baselines.hier_her": {TASK, SEED, OUT, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "baselines.flat_her": {TASK, SEED, OUT, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "baselines.flat_marl": {TASK, SEED, OUT, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "baselines.mappo": {TASK, SEED, OUT, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "baselines.ippo": {TASK, SEED, OUT, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "baselines.random_skills": {TASK, SEED, OUT},
    "baselines.compare": {OUT, BUDGET, "--tasks", "--seeds"},
    "baselines.rllib_ppo": {TASK, SEED, OUT, BUDGET, LR},
    "primitives.train": {SEED, BUDGET, LR, THREADS, DEVICE, *PROGRESS},
    "primitives.evaluate": {SEED},
    "coopskill_envs.rollout": {TASK, SEED},
    "coopskill_envs.play": {TASK, SEED},
    "baselines.play": {TASK, SEED},
}
#: Old names that no command may list any more (``--timesteps`` stays listed as a documented
#: deprecated field: its unit conversion needs the parsed skill interval).
RETIRED = {"--lr", "--torch-threads", "--num-threads", "--progress-bar", "--no-progress-bar",
           "--low-level-steps", "--env"}


def _help(module: str, monkeypatch, capsys) -> str:
    import importlib

    if module == "baselines.rllib_ppo":
        pytest.importorskip("ray")
    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setattr(sys, "argv", [module, "--help"])
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exit_:
        main() if module.startswith("baselines.") and module != "baselines.play" else main(["--help"])
    assert exit_.value.code in (0, None)
    return capsys.readouterr().out


@pytest.mark.parametrize("module", sorted(EXPECTED))
def test_every_command_has_the_shared_flags(module, monkeypatch, capsys):
    flags = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", _help(module, monkeypatch, capsys)))
    assert EXPECTED[module] <= flags, sorted(EXPECTED[module] - flags)
    assert not flags & RETIRED, sorted(flags & RETIRED)


class _Parsed(Exception):
    """Raised by a stand-in for what a command does after parsing, carrying what it got."""

    def __init__(self, value):
        super().__init__("parsed")
        self.value = value


def _raise_parsed(*args, **kwargs):
    raise _Parsed(args[0] if args else kwargs)


def _parse(module_name: str, attribute: str, argv: list[str], monkeypatch):
    """What ``module.main`` parsed ``argv`` into, with ``attribute`` (the work after the parse:
    ``name`` of the module, or ``other.module:name``) replaced."""
    import importlib

    module = importlib.import_module(module_name)
    owner, _, name = attribute.rpartition(":")
    monkeypatch.setattr(importlib.import_module(owner) if owner else module, name, _raise_parsed)
    monkeypatch.setattr(sys, "argv", [module_name, *argv])
    with pytest.raises(_Parsed) as parsed:
        module.main()
    return parsed.value.value


_SAC_HER = "baselines.sac.sac_her:run_cli"


def test_hier_her_timesteps_was_skill_choices(monkeypatch):
    with pytest.warns(FutureWarning, match=r"--timesteps is deprecated .*use --env-steps \(x 10"):
        config = _parse("baselines.hier_her", _SAC_HER, ["--timesteps", "300"], monkeypatch)
    assert (config.env_steps, config.trainer_steps, config.timesteps) == (3000, 300, None)
    with pytest.warns(FutureWarning):
        config = _parse("baselines.hier_her", _SAC_HER, ["--timesteps", "300", "--skill-interval", "5"],
                        monkeypatch)
    assert (config.env_steps, config.trainer_steps) == (1500, 300)


def test_the_main_job_is_unchanged():
    """``python -m baselines.hier_her`` with no flags: 15,000 skill choices of 10 steps, as before."""
    from baselines import hier_her

    config = hier_her.HierHerConfig()
    assert (config.env_steps, config.skill_interval, config.trainer_steps) == (150_000, 10, 15_000)


@pytest.mark.parametrize("module, attribute, argv, field, value", [
    ("baselines.hier_her", "baselines.sac.sac_her:run_cli", ["--no-progress-bar"], "progress", False),
    ("baselines.hier_her", "baselines.sac.sac_her:run_cli", ["--torch-threads", "3"], "threads", 3),
    ("baselines.flat_her", "baselines.sac.sac_her:run_cli", ["--timesteps=400"], "env_steps", 400),
    ("baselines.flat_her", "baselines.sac.sac_her:run_cli", ["--progress-bar"], "progress", True),
    ("baselines.flat_marl", "train", ["--timesteps", "500"], "env_steps", 500),
    ("baselines.flat_marl", "train", ["--num-threads", "2"], "step_threads", 2),
    ("baselines.flat_marl", "train", ["--torch-threads", "2"], "threads", 2),
    ("baselines.compare", "run", ["--low-level-steps", "2000"], "env_steps", 2000),
])
def test_deprecated_flags_warn_and_map(module, attribute, argv, field, value, monkeypatch):
    old = argv[0].partition("=")[0]
    with pytest.warns(FutureWarning, match=f"{old} is deprecated"):
        config = _parse(module, attribute, argv, monkeypatch)
    assert getattr(config, field) == value


def test_rllib_lr_and_env_steps(monkeypatch):
    pytest.importorskip("ray")
    with pytest.warns(FutureWarning, match="--lr is deprecated.*--learning-rate"):
        config = _parse("baselines.rllib_ppo", "train", ["--lr", "0.01", "--env-steps", "8001"], monkeypatch)
    assert config.learning_rate == 0.01 and config.iterations == 3  # ceil(8001 / 4000)


def test_primitives_train_lr_and_env_steps(monkeypatch):
    from primitives import train

    monkeypatch.setattr(train, "Trainer", _raise_parsed)
    with pytest.warns(FutureWarning, match="--lr is deprecated.*--learning-rate"):
        with pytest.raises(_Parsed) as parsed:
            train.main(["--lr", "0.01", "--env-steps", "16000", "--num-envs", "4", "--episode-length", "100"])
    config = parsed.value.value
    assert config.learning_rate == 0.01 and config.epochs == 40  # 16000 // (4 * 100)
    with pytest.raises(ValueError, match="--epochs or --env-steps, not both"):
        train.main(["--epochs", "3", "--env-steps", "1000"])


def test_primitives_old_checkpoint_config_reads_lr():
    from primitives.config import TrainConfig

    values = dataclasses.asdict(TrainConfig())
    values["lr"] = values.pop("learning_rate") * 2
    assert TrainConfig.from_dict(values).learning_rate == TrainConfig().learning_rate * 2


@pytest.mark.parametrize("main, target", [(rollout.main, "random_rollouts"), (env_play.main, None)])
def test_env_is_a_deprecated_task(main, target, monkeypatch, tmp_path):
    if target is None:  # play: stop where the task is loaded
        monkeypatch.setattr(coopskill_envs, "load_env_module", _raise_parsed)
    else:
        monkeypatch.setattr(rollout, target, _raise_parsed)
    with pytest.warns(FutureWarning, match="--env is deprecated.*--task"):
        with pytest.raises(_Parsed) as parsed:
            main(["--env", "two_ant_bar_push_v1", "--strip", str(tmp_path / "s.png")] if target is None
                 else ["--env", "two_ant_bar_push_v1"])
    assert parsed.value.value == "two_ant_bar_push_v1"


def test_a_checkpoint_config_from_before_the_renames_resumes(tmp_path, monkeypatch):
    """A config unpickled from an old checkpoint has the old attributes and none of the new."""
    from baselines import hier_her
    from baselines.run import checkpoints, files

    old = hier_her.HierHerConfig(skill_interval=5, learning_rate=0.002)
    state = vars(old)
    for new in ("env_steps", "progress", "threads", "bf16", "device", "eval_process", "log_every_s",
                "step_unit"):
        del state[new]
    # Counted in skill choices then.
    state.update(timesteps=300, progress_bar=False, torch_threads=2, eval_freq=1500, learning_starts=1000,
                 buffer_size=300_000, train_freq=1, checkpoint_every=None)
    current = checkpoints.current_config(old)
    assert (current.env_steps, current.trainer_steps) == (1500, 300)
    assert (current.eval_freq, current.learning_starts, current.buffer_size, current.train_freq) == (
        7500, 5000, 1_500_000, 5)
    in_choices = [current.in_trainer_steps(name) for name in current.ENV_STEP_FIELDS]
    assert in_choices == [300_000, 1000, 1, 1500, None]
    assert (current.progress, current.threads) == (False, 2)
    assert current.learning_rate == 0.002 and current.timesteps is None
    assert (current.bf16, current.device) == ("off", "cpu")  # what a run before --bf16/--device did

    monkeypatch.setattr(checkpoints, "read_checkpoint",
                        lambda path: checkpoints.Checkpoint(Path(path), {"config": old}))
    resumed = checkpoints.resumed_config(hier_her.HierHerConfig(resume=tmp_path, progress=False))
    assert resumed.env_steps == 1500 and resumed.resume == tmp_path and not resumed.progress
    state["unknown_field"] = 1
    with pytest.raises(files.RunError, match="unknown_field"):
        checkpoints.current_config(old)
