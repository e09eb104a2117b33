"""The commands outside the trainers, on tyro: each one's ``--help`` runs and lists the shared
flags (docs/index.md "Command-line vocabulary"), and each renamed flag still works for one version,
warning and naming its replacement."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest
from helpers import command_module

ROOT = Path(__file__).resolve().parent.parent

#: Each command (a module, or a script by its path) and the flags its help must list.
COMMANDS = {
    "coopskill_envs.rollout": {"--task", "--seed", "--episodes", "--max-cycles"},
    "coopskill_envs.play": {"--task", "--seed", "--episodes", "--max-cycles", "--width", "--height"},
    "baselines.play": {"--task", "--seed", "--episodes", "--max-cycles", "--width", "--height"},
    "primitives.evaluate": {"--robot", "--primitives", "--seed", "--episodes", "--max-cycles"},
    "primitives.checkpoint": {"--manifest", "--check", "--add-checksum", "--weights-dir"},
    "scripts/build_docs.py": {"--group", "--check"},
    "scripts/build_env_cards.py": {"--check"},
    "scripts/build_results.py": {"--check", "--store"},
    "scripts/cross_cpu_tolerance.py": {"--tasks", "--name", "--out"},
    "tests/pins.py": set(),
    "experiments/arm_push_ceiling.py": {"--episodes", "--max-cycles", "--seed"},
    "experiments/bar_push_calibration.py": {"--search", "--episodes", "--out"},
    "experiments/bar_planner.py": {"--task", "--robots", "--episodes", "--primitives", "--skill-interval",
                                   "--action-scale", "--task-kwargs", "--spot"},
    "experiments/bar_floors.py": {"--task", "--episodes", "--task-kwargs", "--verbose"},
    "experiments/jaco_bar_planner.py": {"--run", "--episodes", "--action-scale", "--task-kwargs"},
    "experiments/record_demos.py": {"--task", "--episodes", "--demos", "--action-scale", "--over"},
    "experiments/ant_gate_speeds.py": set(),
    "experiments/hierarchy_failures.py": {"--task", "--episodes", "--primitives", "--skill-interval"},
    "experiments/bar_motion.py": {"--task", "--episodes", "--primitives", "--skill-interval",
                                  "--action-scale"},
    "experiments/skill_flips.py": {"--primitives", "--episodes", "--max-cycles", "--seed"},
    "experiments/skill_oracle.py": {"--primitives", "--episodes", "--skill-interval"},
    "benchmarks/batched_stepping.py": {"--tasks", "--env-steps", "--repeats", "--step-threads",
                                       "--max-cycles"},
    "benchmarks/checkpoint_cost.py": {"--method", "--checkpoints"},
    "benchmarks/env_throughput.py": {"--tasks", "--env-steps", "--repeats"},
    "benchmarks/hierarchy_speed.py": {"--tasks", "--env-steps", "--skill-interval", "--repeats"},
    "benchmarks/main_job_speed.py": {"--task", "--seed", "--repeats", "--eval-freq", "--env-steps"},
    "benchmarks/render_speed.py": {"--tasks", "--width", "--height", "--repeats"},
    "benchmarks/trainer_speed.py": {"--hidden-size", "--updates", "--repeats", "--threads", "--bf16"},
}
#: Names the commands above no longer list (each still read, with a warning).
RETIRED = {"--rollouts", "--rounds", "--envs", "--steps", "--size", "--no-bf16", "--env"}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_runs_and_lists_the_shared_flags(command, monkeypatch, capsys):
    module = command_module(command, monkeypatch)
    monkeypatch.setenv("COLUMNS", "200")
    with pytest.raises(SystemExit) as exit_:
        module.main(["--help"])
    assert exit_.value.code in (0, None)
    flags = set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", capsys.readouterr().out))
    assert COMMANDS[command] <= flags, sorted(COMMANDS[command] - flags)
    # play's own --policy (a task-level policy) stays; primitives.evaluate's became --primitives.
    retired = RETIRED | ({"--policy"} if command.endswith(("evaluate", "skill_flips.py")) else set())
    assert not flags & retired, sorted(flags & retired)


class _Parsed(Exception):
    """Raised in place of what a command does after parsing, carrying the parsed config."""

    def __init__(self, config):
        super().__init__("parsed")
        self.config = config


def parsed_config(command: str, argv: list[str], monkeypatch):
    """The config ``command``'s ``main(argv)`` parses, and the FutureWarnings it gave."""
    import tyro

    parse = tyro.cli

    def parse_then_stop(*args, **kwargs):
        raise _Parsed(parse(*args, **kwargs))

    module = command_module(command, monkeypatch)
    monkeypatch.setattr(tyro, "cli", parse_then_stop)
    with warnings.catch_warnings(record=True) as caught, pytest.raises(_Parsed) as parsed:
        warnings.simplefilter("always")
        module.main(argv)
    return parsed.value.config, [str(w.message) for w in caught if issubclass(w.category, FutureWarning)]


TASK = "two_ant_reach_v0"


@pytest.mark.parametrize("command, argv, expected", [
    ("primitives.evaluate", ["--robot", "ant", "--policy", "random", "--rollouts", "3", "--steps", "7"],
     {"primitives": "random", "episodes": 3, "max_cycles": 7}),
    ("experiments/skill_flips.py", ["--policy", "p.pt", "--rollouts", "2", "--steps", "9"],
     {"primitives": "p.pt", "episodes": 2, "max_cycles": 9}),
    ("experiments/arm_push_ceiling.py", ["--rollouts", "2", "--steps", "9"],
     {"episodes": 2, "max_cycles": 9}),
    ("experiments/bar_push_calibration.py", ["arm", "--seeds", "3"], {"measurement": "arm", "episodes": 3}),
    ("benchmarks/env_throughput.py", ["--steps", "50", "--rounds", "2", "--envs", TASK],
     {"env_steps": 50, "repeats": 2, "tasks": [TASK]}),
    ("benchmarks/batched_stepping.py", ["--steps=50", "--rounds", "2", "--envs", TASK, "--threads", "3"],
     {"env_steps": 50, "repeats": 2, "tasks": [TASK], "step_threads": 3}),
    ("benchmarks/render_speed.py", ["--size", "64", "--rounds", "2", "--envs", TASK],
     {"width": 64, "height": 64, "repeats": 2, "tasks": [TASK]}),
    ("benchmarks/trainer_speed.py", ["--width", "32", "--steps", "5", "--no-bf16", "--batch", "64"],
     {"hidden_size": 32, "updates": 5, "bf16": "off", "batch_size": 64}),
    ("benchmarks/main_job_speed.py", ["--skill-choices", "300"], {"env_steps": 3000}),
])
def test_a_renamed_flag_warns_and_lands_on_the_new_field(command, argv, expected, monkeypatch):
    config, messages = parsed_config(command, argv, monkeypatch)
    assert {name: getattr(config, name) for name in expected} == expected
    olds = [arg.partition("=")[0] for arg in argv if arg.startswith("--") and arg != "--robot"]
    for old in olds:
        assert any(message.startswith(f"{old} is deprecated") for message in messages), (old, messages)


@pytest.mark.parametrize("command, argv", [
    ("benchmarks/env_throughput.py", ["--env-steps", "50", "--repeats", "2", "--tasks", TASK]),
    ("benchmarks/render_speed.py", ["--width", "64", "--height", "48", "--tasks", TASK]),
    ("benchmarks/trainer_speed.py", ["--hidden-size", "32", "--updates", "5", "--bf16", "off"]),
    ("primitives.evaluate", ["--robot", "arm", "--primitives", "random", "--episodes", "2"]),
])
def test_the_new_names_give_no_warning(command, argv, monkeypatch):
    _, messages = parsed_config(command, argv, monkeypatch)
    assert messages == []


@pytest.mark.parametrize("command, argv, message", [
    ("benchmarks/env_throughput.py", ["--tasks", "three_ant_dance_v0"], "three_ant_dance_v0"),
    ("benchmarks/trainer_speed.py", ["--updates", "0"], "--updates must be >= 1"),
    ("primitives.evaluate", ["--robot", "ant", "--max-cycles", "0"], "--max-cycles must be >= 1"),
    ("primitives.checkpoint", ["--check", "--manifest"], "expected one of --manifest, --check"),
    ("scripts/cross_cpu_tolerance.py", ["record"], "record needs --name or --out"),
    ("experiments/hierarchy_failures.py", ["m.zip", "--method", "flat_her", "--action-scale", "0.5"],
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
