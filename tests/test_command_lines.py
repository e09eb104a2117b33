"""Every command on tyro: its ``--help`` runs, it parses the vocabulary's flags into the fields of
its config (docs/index.md "Command-line vocabulary", checked structurally by
tests/test_cli_vocabulary.py), and a bad value is one line naming the flag."""

from __future__ import annotations

import pytest
from helpers import command_module
from test_cli_vocabulary import command_name, entry_points

TASK = "two_ant_reach_v0"


@pytest.mark.parametrize("command", sorted(command_name(path) for path in entry_points()))
def test_help_runs(command, monkeypatch, capsys):
    import sys

    if command == "baselines.rllib_ppo":
        pytest.importorskip("ray")
    module = command_module(command, monkeypatch)
    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setattr(sys, "argv", [command, "--help"])
    import inspect

    with pytest.raises(SystemExit) as exit_:
        module.main(["--help"]) if inspect.signature(module.main).parameters else module.main()
    assert exit_.value.code in (0, None)
    assert "--" in capsys.readouterr().out


class _Parsed(Exception):
    """Raised in place of what a command does after parsing, carrying the parsed config."""

    def __init__(self, config):
        super().__init__("parsed")
        self.config = config


def parsed_config(command: str, argv: list[str], monkeypatch):
    """The config ``command``'s ``main(argv)`` parses."""
    import tyro

    parse = tyro.cli

    def parse_then_stop(*args, **kwargs):
        raise _Parsed(parse(*args, **kwargs))

    module = command_module(command, monkeypatch)
    monkeypatch.setattr(tyro, "cli", parse_then_stop)
    with pytest.raises(_Parsed) as parsed:
        module.main(argv)
    return parsed.value.config


@pytest.mark.parametrize("command, argv, expected", [
    ("primitives.evaluate",
     ["--robot", "ant", "--primitives", "random", "--episodes", "3", "--max-cycles", "7"],
     {"primitives": "random", "episodes": 3, "max_cycles": 7}),
    ("experiments/skill_flips.py", ["--primitives", "p.pt", "--episodes", "2", "--max-cycles", "9"],
     {"primitives": "p.pt", "episodes": 2, "max_cycles": 9}),
    ("experiments/bar_push_calibration.py", ["arm", "--episodes", "3"],
     {"measurement": "arm", "episodes": 3}),
    ("experiments/bar_push_calibration.py", ["images", "--images-dir", "pics"],
     {"measurement": "images", "images_dir": __import__("pathlib").Path("pics")}),
    ("benchmarks/env_throughput.py", ["--env-steps", "50", "--repeats", "2", "--tasks", TASK],
     {"env_steps": 50, "repeats": 2, "tasks": [TASK]}),
    ("benchmarks/batched_stepping.py", ["--env-steps=50", "--num-copies", "2", "--step-threads", "3"],
     {"env_steps": 50, "num_copies": 2, "step_threads": 3}),
    ("benchmarks/render_speed.py", ["--width", "64", "--height", "48", "--tasks", TASK],
     {"width": 64, "height": 48, "tasks": [TASK]}),
    ("benchmarks/trainer_speed.py",
     ["--hidden-size", "32", "--updates", "5", "--bf16", "off", "--batch-size", "64"],
     {"hidden_size": 32, "updates": 5, "bf16": "off", "batch_size": 64}),
])
def test_the_vocabulary_lands_on_the_fields(command, argv, expected, monkeypatch):
    config = parsed_config(command, argv, monkeypatch)
    assert {name: getattr(config, name) for name in expected} == expected


@pytest.mark.parametrize("command, argv, message", [
    ("benchmarks/env_throughput.py", ["--tasks", "three_ant_dance_v0"], "three_ant_dance_v0"),
    ("benchmarks/trainer_speed.py", ["--updates", "0"], "--updates must be >= 1"),
    ("primitives.evaluate", ["--robot", "ant", "--max-cycles", "0"], "--max-cycles must be >= 1"),
    ("primitives.checkpoint", ["--check", "--manifest"], "expected one of --manifest, --check"),
    ("scripts/cross_cpu_tolerance.py", ["record"], "record needs --name or --output-file"),
    ("experiments/hierarchy_failures.py",
     ["--model", "m.zip", "--method", "flat_her", "--action-scale", "0.5"],
     "apply to --method hier_her only"),
    ("experiments/bar_motion.py", ["--episodes", "0"], "--episodes and --skill-interval must be >= 1"),
    ("experiments/bar_motion.py", ["--goal-fraction", "1.5"], "--goal-fraction / --heading-lead"),
    ("experiments/bar_motion.py", ["--task", "two_ant_reach_v0"], "is not a bar push"),
])
def test_a_bad_value_is_one_line_naming_the_flag(command, argv, message, monkeypatch, capsys):
    module = command_module(command, monkeypatch)
    with pytest.raises(SystemExit) as exit_:
        module.main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and message in err[0], err


def test_bar_motion_prints_each_episode_and_the_shares(monkeypatch, capsys):
    module = command_module("experiments/bar_motion.py", monkeypatch)
    module.main(["--task", "two_manipulator_bar_push_v2", "--primitives", "arm_object", "--episodes", "2",
                 "--skill-interval", "5"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("machine: ") and len(lines) == 4
    assert all("largest travel" in line and "largest turn" in line for line in lines[1:3])
    assert "random skills, the task's goals: success " in lines[3] and "mean largest travel" in lines[3]
