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
RETIRED = {"--lr", "--torch-threads", "--num-threads", "--progress-bar", "--no-progress-bar", "--net-width",
           "--net-depth",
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
    # Replay, warm-up, updates, evaluations and checkpoints, counted in env steps, in skill choices.
    assert [config.in_trainer_steps(name) for name in config.ENV_STEP_FIELDS] == [300_000, 1_000, 1, 1_500,
                                                                                  None]


@pytest.mark.parametrize("module, attribute, argv, field, value", [
    ("baselines.hier_her", "baselines.sac.sac_her:run_cli", ["--no-progress-bar"], "progress", False),
    ("baselines.hier_her", "baselines.sac.sac_her:run_cli", ["--torch-threads", "3"], "threads", 3),
    ("baselines.flat_her", "baselines.sac.sac_her:run_cli", ["--timesteps=400"], "env_steps", 400),
    ("baselines.flat_her", "baselines.sac.sac_her:run_cli", ["--progress-bar"], "progress", True),
    ("baselines.flat_marl", "train", ["--timesteps", "500"], "env_steps", 500),
    ("baselines.flat_marl", "train", ["--num-threads", "2"], "step_threads", 2),
    ("baselines.flat_marl", "train", ["--torch-threads", "2"], "threads", 2),
    ("baselines.compare", "run", ["--low-level-steps", "2000"], "env_steps", 2000),
    ("baselines.hier_her", "baselines.sac.sac_her:run_cli", ["--net-width", "64"], "hidden_size", 64),
    ("baselines.flat_marl", "train", ["--net-width=64"], "hidden_size", 64),
    ("baselines.mappo", "baselines.ppo.torchrl_ppo:train", ["--net-width", "64"], "hidden_size", 64),
    ("baselines.ippo", "baselines.ppo.torchrl_ppo:train", ["--net-depth", "3"], "hidden_layers", 3),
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
            train.main(["--lr", "0.01", "--env-steps", "16000", "--num-envs", "4", "--max-cycles", "100"])
    config = parsed.value.value
    assert config.learning_rate == 0.01 and config.epochs == 40  # 16000 // (4 * 100)
    with pytest.warns(FutureWarning, match="--episode-length is deprecated.*--max-cycles"):
        with pytest.raises(_Parsed) as parsed:
            train.main(["--episode-length", "50", "--env-steps", "1000", "--num-envs", "4"])
    assert (parsed.value.value.max_cycles, parsed.value.value.epochs) == (50, 5)
    with pytest.warns(FutureWarning, match="--run-dir is deprecated.*--out"):
        with pytest.raises(_Parsed) as parsed:
            train.main(["--run-dir", "runs/mine"])
    assert parsed.value.value.resolved_run_dir() == "runs/mine"
    with pytest.raises(_Parsed) as parsed:
        train.main(["--out", "elsewhere", "--robot", "arm", "--seed", "3"])
    assert parsed.value.value.resolved_run_dir() == "elsewhere/arm_metra_s3"
    with pytest.raises(ValueError, match="--epochs or --env-steps, not both"):
        train.main(["--epochs", "3", "--env-steps", "1000"])


def test_primitives_old_checkpoint_config_reads_lr():
    from primitives.config import TrainConfig

    values = dataclasses.asdict(TrainConfig())
    values["lr"] = values.pop("learning_rate") * 2
    values["episode_length"] = values.pop("max_cycles") + 1
    old = TrainConfig.from_dict(values)
    default = TrainConfig()
    assert (old.learning_rate, old.max_cycles) == (default.learning_rate * 2, default.max_cycles + 1)


@pytest.mark.parametrize("main, target", [(rollout.main, "random_rollouts"), (env_play.main, None)])
def test_env_is_a_deprecated_task(main, target, monkeypatch, tmp_path):
    if target is None:  # play: stop where the task is loaded
        monkeypatch.setattr(coopskill_envs, "load_env_module", _raise_parsed)
    else:
        monkeypatch.setattr(rollout, target, _raise_parsed)
    with pytest.warns(FutureWarning, match="--env is deprecated.*--task"):
        with pytest.raises(_Parsed) as parsed:
            main(["--env", "two_ant_bar_push_v2", "--strip", str(tmp_path / "s.png")] if target is None
                 else ["--env", "two_ant_bar_push_v2"])
    assert parsed.value.value == "two_ant_bar_push_v2"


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


ROOT = Path(__file__).resolve().parent.parent
#: Files with a ``__main__`` block that are not commands: the evaluation worker's process entry,
#: and the usage example in the docstring of `coopskill_envs.core.cli`.
NOT_COMMANDS = {"baselines/run/eval_worker.py", "coopskill_envs/core/cli.py"}
#: Where the project keeps its code: every command is in one of these.
CODE_FOLDERS = ("coopskill_envs", "primitives", "baselines", "benchmarks", "experiments", "scripts", "tests")


def entry_points() -> set[str]:
    """Every file of the project that runs as a command (``if __name__ == "__main__":``)."""
    return {
        path.relative_to(ROOT).as_posix()
        for folder in CODE_FOLDERS for path in sorted((ROOT / folder).rglob("*.py"))
        if re.search(r"^if __name__ == .__main__.:", path.read_text(), re.M)
    } - NOT_COMMANDS


def command_file(command: str) -> str:
    """``baselines.hier_her`` -> ``baselines/hier_her.py``; a script's path as it is."""
    return command if command.endswith(".py") else command.replace(".", "/") + ".py"


def test_every_entry_point_is_checked_and_parses_with_tyro():
    """The trainers' flags are checked here (EXPECTED), the other commands' in
    tests/test_command_lines.py; a command added anywhere must join one of them."""
    from test_command_lines import COMMANDS

    checked = {command_file(command) for command in (*EXPECTED, *COMMANDS)}
    assert entry_points() == checked, sorted(entry_points() ^ checked)
    on_argparse = sorted(
        path for path in entry_points()
        if re.search(r"^\s*(import argparse|from argparse)", (ROOT / path).read_text(), re.M)
    )
    assert on_argparse == []


def vocabulary_table() -> list[tuple[set[str], list[str]]]:
    """docs/index.md's "Command-line vocabulary" table: each row's flags and commands."""
    text = (ROOT / "docs" / "index.md").read_text()
    section = text.split("## Command-line vocabulary", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) != 3 or not cells[0].startswith("`--"):
            continue
        flags = set(re.findall(r"--[a-z][a-z0-9-]*", cells[0]))
        commands = re.findall(r"`([\w./]+)`", cells[2])
        rows.append((flags, commands))
    return rows


def documented_command(name: str) -> str:
    """A command as the table names it: a method of `baselines` by its short name."""
    if "/" in name or "." in name:
        return name
    return f"baselines.{name}"


def test_the_vocabulary_table_is_what_the_commands_parse(monkeypatch, capsys):
    """Every flag of a row is in the ``--help`` of every command of that row."""
    from test_command_lines import command_module

    rows = vocabulary_table()
    assert len(rows) >= 10
    flags_of: dict[str, set[str]] = {}
    for flags, commands in rows:
        for name in commands:
            command = documented_command(name)
            if command not in flags_of:
                if command.endswith(".py") or command in {"coopskill_envs.rollout", "coopskill_envs.play",
                                                          "baselines.play", "primitives.evaluate",
                                                          "primitives.checkpoint"}:
                    module = command_module(command, monkeypatch)
                    monkeypatch.setenv("COLUMNS", "200")
                    with pytest.raises(SystemExit):
                        module.main(["--help"])
                    text = capsys.readouterr().out
                else:
                    text = _help(command, monkeypatch, capsys)
                flags_of[command] = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", text))
            assert flags <= flags_of[command], (name, sorted(flags - flags_of[command]))
