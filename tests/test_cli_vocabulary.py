"""docs/index.md's "Command-line vocabulary" is what the commands parse.

The check reads each command's tyro structure, not its help text: the dataclass its ``main``
gives ``tyro.cli`` (caught there, before parsing), its fields and their types. A flag that two
config classes declare is a row of the table; each row lists exactly the commands that take the
flag, its metavar fixes the fields' type (``N`` an int, ``DIR`` a path, ``a|b`` those choices),
and a count of steps says env steps. No command takes a retired flag. A planted command with an
``--out`` that is an int, or an ``--eval-every``, fails (`test_a_planted_inconsistent_flag_fails`).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
import sys
import types
import typing
from pathlib import Path
from typing import Any, Literal

import pytest
import tyro
from helpers import command_module

from coopskill_envs.core import cli

ROOT = Path(__file__).resolve().parent.parent
#: Files with a ``__main__`` block that are not commands: the evaluation worker's process entry,
#: and the usage example in the docstring of `coopskill_envs.core.cli`.
NOT_COMMANDS = {"baselines/run/eval_worker.py", "coopskill_envs/core/cli.py"}
#: Where the project keeps its code: every command is in one of these.
CODE_FOLDERS = ("coopskill_envs", "primitives", "baselines", "benchmarks", "experiments", "scripts", "tests")
#: The packages, whose commands run as ``python -m``; the other folders' run by their path.
PACKAGES = ("coopskill_envs", "primitives", "baselines")
#: The field types a row's metavar stands for (None and tuples of them aside).
METAVARS = {"N": (int,), "X": (float,), "NAME": (str,), "P": (str,), "DIR": (Path, str), "PATH": (Path,),
            "RUN": (Path,), "MODEL": (Path,), "FILE": (Path,), "JSON": (str,), "LOW HIGH": (tuple,)}
#: Flags that count steps: their row's unit must be env steps.
COUNTS = {"--env-steps", "--eval-freq", "--checkpoint-every", "--buffer-size", "--learning-starts",
          "--max-cycles", "--skill-interval", "--rollout-steps"}


def entry_points() -> set[str]:
    """Every file of the project that runs as a command (``if __name__ == "__main__":``)."""
    return {
        path.relative_to(ROOT).as_posix()
        for folder in CODE_FOLDERS for path in sorted((ROOT / folder).rglob("*.py"))
        if re.search(r"^if __name__ == .__main__.:", path.read_text(), re.M)
    } - NOT_COMMANDS


def command_name(path: str) -> str:
    """``baselines/hier_her.py`` -> ``baselines.hier_her``; a script's path as it is."""
    return path[:-3].replace("/", ".") if path.startswith(PACKAGES) else path


class _Caught(Exception):
    pass


@dataclasses.dataclass(frozen=True)
class Command:
    """A command's config class, and whether tyro reads its required fields as positionals."""

    config: type
    positional_required: bool = False
    hints: dict[str, Any] = dataclasses.field(default_factory=dict, compare=False)
    """the fields' types (read while a script's module is importable)"""


def caught_command(name: str, monkeypatch) -> Command:
    """The config class that command ``name``'s ``main`` gives ``tyro.cli``. A first call that reads
    part of the command line (``return_unknown_args``, hier_her's ``--task``) is let through."""
    module = command_module(name if name.endswith(".py") else name, monkeypatch)
    parse, caught = tyro.cli, []

    def catch(f, *args, **kwargs):
        if kwargs.get("return_unknown_args"):
            return parse(f, *args, **kwargs)
        caught.append(Command(f, tyro.conf.PositionalRequiredArgs in (kwargs.get("config") or ()),
                              typing.get_type_hints(f, include_extras=True)))
        raise _Caught

    monkeypatch.setattr(tyro, "cli", catch)
    monkeypatch.setattr(sys, "argv", [name])
    with pytest.raises(_Caught):
        module.main([]) if inspect.signature(module.main).parameters else module.main()
    return caught[0]


@functools.cache
def commands() -> dict[str, Command]:
    """Every command of the project, by name (``baselines.hier_her``, ``benchmarks/x.py``)."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        return {command_name(path): caught_command(command_name(path), monkeypatch)
                for path in sorted(entry_points())}


@dataclasses.dataclass(frozen=True)
class Flag:
    name: str
    """``--name``"""
    hint: Any
    """the field's type"""
    owner: type
    """the class that declares the field"""


def flags(command: Command) -> dict[str, Flag]:
    """A command's flags (its fields but the positionals and the suppressed), by ``--name``."""
    config = command.config
    hints = command.hints or typing.get_type_hints(config, include_extras=True)
    out = {}
    for field in dataclasses.fields(config):
        hint = hints[field.name]
        markers = typing.get_args(hint)[1:] if typing.get_origin(hint) is typing.Annotated else ()
        required = field.default is dataclasses.MISSING and field.default_factory is dataclasses.MISSING
        if (tyro.conf.Positional in markers or tyro.conf.Suppress in markers
                or (required and command.positional_required)):
            continue
        owner = next(c for c in config.__mro__ if field.name in c.__dict__.get("__annotations__", {}))
        out["--" + field.name.replace("_", "-")] = Flag(field.name, hint, owner)
    return out


@dataclasses.dataclass(frozen=True)
class Row:
    flags: tuple[str, ...]
    metavar: str
    unit: str
    commands: frozenset[str]


def vocabulary_table() -> list[Row]:
    """docs/index.md's "Command-line vocabulary" table: flag | meaning | unit | commands."""
    text = (ROOT / "docs" / "index.md").read_text()
    section = text.split("## Command-line vocabulary", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        if len(cells) != 4 or not cells[0].startswith("`--"):
            continue
        first = cells[0].split("`")[1].replace("\\|", "|")
        # A switch's ``--no-`` form is tyro's, of the same field.
        names = tuple(n for n in re.findall(r"--[a-z][a-z0-9-]*", cells[0]) if not n.startswith("--no-"))
        metavar = first.partition(" ")[2]
        listed = frozenset(documented_command(name) for name in re.findall(r"`([\w./]+)`", cells[3]))
        rows.append(Row(names, metavar, cells[2], listed))
    return rows


def documented_command(name: str) -> str:
    """A command as the table names it: a method of `baselines` by its short name."""
    return name if "/" in name or "." in name else f"baselines.{name}"


def _base(hint: Any) -> list[Any]:
    """A type's members, None left out (``int | None`` -> [int])."""
    if typing.get_origin(hint) is typing.Annotated:
        hint = typing.get_args(hint)[0]
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return [member for arg in typing.get_args(hint) if arg is not type(None) for member in _base(arg)]
    return [hint]


def type_problem(flag: Flag, metavar: str) -> str | None:
    """Why ``flag``'s type is not the one its row's ``metavar`` names, or None."""
    members = _base(flag.hint)
    if not metavar:
        return None if members == [bool] else f"a switch, but {flag.hint}"
    if "|" in metavar:
        choices = set(metavar.split("|"))
        given = {value for member in members if typing.get_origin(member) is Literal
                 for value in typing.get_args(member)}
        return None if given == choices else f"choices {sorted(choices)}, but {flag.hint}"
    many = metavar.endswith(" ...")
    allowed = METAVARS.get(metavar.removesuffix(" ..."))
    if allowed is None:
        return f"metavar {metavar!r} is not one of {sorted(METAVARS)}"
    for member in members:
        origin = typing.get_origin(member)
        if many and origin in (list, tuple):
            member = typing.get_args(member)[0]
        elif many or origin not in (None, tuple, Literal):
            return f"{metavar}, but {flag.hint}"
        named = (str in allowed and origin is Literal
                 and all(isinstance(v, str) for v in typing.get_args(member)))
        if not (origin is tuple and tuple in allowed) and member not in allowed and not named:
            return f"{metavar}, but {flag.hint}"
    return None


def retired_flags_of(name: str) -> dict[str, str]:
    """The flags retired from command ``name``: the shared table and the command's own."""
    with pytest.MonkeyPatch.context() as monkeypatch:
        module = command_module(name, monkeypatch)
    return {**cli.RETIRED_FLAGS, **getattr(module, "RETIRED_FLAGS", {})}


def vocabulary_problems(all_commands: dict[str, Command], rows: list[Row],
                        retired: dict[str, dict[str, str]]) -> list[str]:
    """Every way the commands and the table disagree, as lines (empty: they agree)."""
    problems = []
    taken: dict[str, dict[str, Flag]] = {name: flags(command) for name, command in all_commands.items()}
    owners: dict[str, set[type]] = {}
    for command_flags in taken.values():
        for flag_name, flag in command_flags.items():
            owners.setdefault(flag_name, set()).add(flag.owner)
    in_table = {flag for row in rows for flag in row.flags}
    for flag_name, classes in sorted(owners.items()):
        if len(classes) > 1 and flag_name not in in_table:
            problems.append(f"{flag_name} is declared by {sorted(c.__qualname__ for c in classes)} but is "
                            "no row of the table")
    for row in rows:
        for flag_name in row.flags:
            having = frozenset(name for name, command_flags in taken.items() if flag_name in command_flags)
            if having != row.commands:
                problems.append(f"{flag_name}: the table lists {sorted(row.commands - having)} that lack it "
                                f"and misses {sorted(having - row.commands)}")
            for name in sorted(having):
                problem = type_problem(taken[name][flag_name], row.metavar if flag_name == row.flags[0]
                                       else _own_metavar(row, flag_name))
                if problem:
                    problems.append(f"{name} {flag_name}: the table says {problem}")
        if set(row.flags) & COUNTS and "env steps" not in row.unit:
            problems.append(f"{row.flags}: a count of steps, whose unit {row.unit!r} is not env steps")
    for name, command_flags in sorted(taken.items()):
        for flag_name in sorted(set(command_flags) & set(retired.get(name, cli.RETIRED_FLAGS))):
            problems.append(f"{name} takes {flag_name}, a retired flag")
    return problems


def _own_metavar(row: Row, flag_name: str) -> str:
    """The metavar of a row's second flag: a switch pair's is none, a list's the first's."""
    return "" if flag_name.startswith("--no-") or not row.metavar else row.metavar


@pytest.fixture(scope="module")
def retired() -> dict[str, dict[str, str]]:
    return {name: retired_flags_of(name) for name in commands()}


def test_every_entry_point_is_a_tyro_command_of_one_dataclass():
    assert set(commands()) == {command_name(path) for path in entry_points()}
    assert all(dataclasses.is_dataclass(command.config) for command in commands().values())
    assert len(commands()) >= 34
    argparse = re.compile(r"^\s*(import argparse|from argparse)", re.M)
    on_argparse = sorted(path for path in entry_points() if argparse.search((ROOT / path).read_text()))
    assert on_argparse == []


def test_the_vocabulary_table_is_what_the_commands_parse(retired):
    rows = vocabulary_table()
    assert len(rows) >= 40
    assert vocabulary_problems(commands(), rows, retired) == []


def test_a_planted_inconsistent_flag_fails(retired):
    @dataclasses.dataclass
    class Planted:
        out: int = 0
        """a count where every other command has a folder"""
        eval_every: int = 1
        """a retired name"""
        tau: float = 0.1
        """a flag of two trainers only: the table's row does not list this command"""

    planted = {**commands(), "experiments/planted.py": Command(Planted)}
    problems = vocabulary_problems(planted, vocabulary_table(), retired)
    assert any(p.startswith("experiments/planted.py --out: the table says DIR") for p in problems), problems
    assert any("takes --eval-every, a retired flag" in p for p in problems), problems
    assert any(p.startswith("--tau: the table lists [] that lack it and misses ['experiments/planted.py']")
               for p in problems), problems


def test_no_config_renames_or_converts_in_post_init():
    """The trainers' configs check their values; none sets a field (a rename or a unit conversion
    of a flag belongs to the one migration of saved configs, `baselines.run.checkpoints`)."""
    for name, command in commands().items():
        for klass in command.config.__mro__:
            post_init = klass.__dict__.get("__post_init__")
            if post_init is None or not name.startswith("baselines."):
                continue
            source = inspect.getsource(post_init)
            assert not re.search(r"^\s*self\.\w+(\s*,\s*self\.\w+)*\s*=", source, re.M), (name, klass)


@pytest.mark.parametrize("command, argv, replacement", [
    ("baselines.hier_her", ["--timesteps", "300"], "--env-steps"),
    ("baselines.hier_her", ["--eval", "model.zip"], "--model"),
    ("baselines.flat_her", ["--progress-bar"], "--progress"),
    ("baselines.flat_marl", ["--num-cpus", "2"], "--num-workers"),
    ("baselines.flat_marl", ["--net-width=64"], "--hidden-size"),
    ("baselines.mappo", ["--net-depth", "3"], "--hidden-layers"),
    ("baselines.rllib_ppo", ["--num-cpus", "2"], "--ray-cpus"),
    ("baselines.rllib_ppo", ["--iterations", "3"], "--env-steps"),
    ("baselines.compare", ["--low-level-steps", "2000"], "--env-steps"),
    ("primitives.train", ["--lr", "0.01"], "--learning-rate"),
    ("primitives.train", ["--run-dir", "runs/mine"], "--out"),
    ("primitives.train", ["--eval-every", "3"], "--eval-freq"),
    ("primitives.train", ["--discount", "0.9"], "--gamma"),
    ("primitives.evaluate", ["--robot", "ant", "--steps", "7"], "--max-cycles"),
    ("coopskill_envs.rollout", ["--env", "two_ant_reach_v0"], "--task"),
    ("benchmarks/trainer_speed.py", ["--steps", "5"], "--updates"),
    ("benchmarks/trainer_speed.py", ["--width", "32"], "--hidden-size"),
    ("benchmarks/batched_stepping.py", ["--threads", "3"], "--step-threads"),
    ("benchmarks/env_throughput.py", ["--steps", "50"], "--env-steps"),
    ("experiments/bar_push_calibration.py", ["images", "--out", "x"], "--images-dir"),
    ("scripts/cross_cpu_tolerance.py", ["record", "--out", "x.npz"], "--output-file"),
])
def test_a_retired_flag_is_one_line_naming_its_replacement(command, argv, replacement, monkeypatch, capsys):
    module = command_module(command, monkeypatch)
    monkeypatch.setattr(sys, "argv", [command, *argv])
    with pytest.raises(SystemExit) as exit_:
        cli.run_main(module.main)
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    old = [arg for arg in argv if arg.startswith("--")][-1].partition("=")[0]
    assert err == [err[0]] and err[0].startswith(f"error: {old} was removed; use {replacement}"), err


def test_the_main_job_is_unchanged():
    """``python -m baselines.hier_her`` with no flags: 15,000 skill choices of 10 steps, as before."""
    from baselines import hier_her

    config = hier_her.parse_config([])
    assert config == hier_her.HierHerConfig()
    assert (config.env_steps, config.skill_interval, config.trainer_steps) == (150_000, 10, 15_000)
    # Replay, warm-up, updates, evaluations and checkpoints, counted in env steps, in skill choices.
    assert [config.in_trainer_steps(name) for name in config.ENV_STEP_FIELDS] == [300_000, 1_000, 1, 1_500,
                                                                                  None]


def test_hier_her_reads_the_task_first_and_parses_over_its_recipe():
    from baselines import hier_her

    config = hier_her.parse_config(["--seed", "2", "--task", "two_manipulator_bar_push_v2", "--algo", "sac"])
    recipe = hier_her.HierHerConfig.for_task("two_manipulator_bar_push_v2", seed=2, algo="sac")
    assert config == recipe and config.skill_interval == 5


def test_a_checkpoint_config_of_an_older_version(tmp_path, monkeypatch):
    """A config unpickled from an old checkpoint has its old attributes: a renamed field is read
    under its new name (the one migration, `baselines.run.checkpoints.current_config`), a field
    whose unit changed is refused, naming the change."""
    from baselines import flat_marl, hier_her
    from baselines.run import checkpoints, files

    old = hier_her.HierHerConfig(skill_interval=5, learning_rate=0.002)
    state = vars(old)
    state["progress_bar"], state["torch_threads"], state["eval"] = state.pop("progress"), 2, None
    del state["threads"], state["model"]
    current = checkpoints.current_config(old)
    assert (current.progress, current.threads, current.model, current.learning_rate) == (True, 2, None, 0.002)

    monkeypatch.setattr(checkpoints, "read_checkpoint",
                        lambda path: checkpoints.Checkpoint(Path(path), {"config": old}))
    resumed = checkpoints.resumed_config(hier_her.HierHerConfig(resume=tmp_path, progress=False))
    assert resumed.skill_interval == 5 and resumed.resume == tmp_path and not resumed.progress

    state["step_unit"] = "trainer_steps"
    with pytest.raises(files.RunError, match="older version .*counted skill choices"):
        checkpoints.current_config(old)
    state["step_unit"] = "env_steps"
    assert checkpoints.current_config(old).threads == 2
    state["unknown_field"] = 1
    with pytest.raises(files.RunError, match="unknown_field"):
        checkpoints.current_config(old)

    marl = flat_marl.FlatMarlConfig()
    vars(marl)["num_cpus"] = vars(marl).pop("num_workers")
    with pytest.raises(files.RunError, match="agent transitions"):
        checkpoints.current_config(marl)


def test_primitives_old_checkpoint_config_is_migrated():
    from primitives.config import TrainConfig

    values = dataclasses.asdict(TrainConfig())
    values["lr"] = values.pop("learning_rate") * 2
    values["discount"] = values.pop("gamma")
    values["run_dir"] = ""
    values["eval_every"], values["checkpoint_every"] = 25, 20  # epochs, then
    del values["eval_freq"]
    old, default = TrainConfig.from_dict(values), TrainConfig()
    assert old.learning_rate == default.learning_rate * 2
    assert (old.eval_freq, old.checkpoint_every) == (default.eval_freq, default.checkpoint_every)
    values["run_dir"] = "runs/mine"
    with pytest.raises(ValueError, match="run_dir"):
        TrainConfig.from_dict(values)


def test_primitives_train_run_folder_and_resume(monkeypatch, tmp_path):
    from primitives import train

    parsed = []
    monkeypatch.setattr(train.Trainer, "__init__", lambda self, config, **kw: parsed.append(config) or
                        (_ for _ in ()).throw(_Caught()))
    with pytest.raises(_Caught):
        train.main(["--out", "elsewhere", "--robot", "arm", "--seed", "3"])
    assert parsed[0].resolved_run_dir() == "elsewhere/metra/arm_s3"
    (tmp_path / "checkpoint.pt").write_bytes(b"")
    with pytest.raises(ValueError, match="takes the run's folder"):
        train.main(["--resume", str(tmp_path / "checkpoint.pt")])
