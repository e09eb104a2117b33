"""Every command line reports a user's mistake as one line and exit status 2 (coopskill_envs.core.cli)."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from coopskill_envs.core.cli import run_main, usage_message

REPO = Path(__file__).resolve().parents[1]

#: (module, arguments, what the line must name): a missing file where the command reads one.
USER_ERRORS = [
    ("coopskill_envs.play", ["--model", "missing.zip", "--video", "out.mp4"], "missing.zip"),
    ("baselines.play", ["--model", "missing.zip", "--video", "out.mp4"], "no file at missing.zip"),
    ("coopskill_envs.rollout", ["--episodes", "0"], "episodes"),
    ("baselines.hier_her", ["--model", "missing.zip"], "missing.zip"),
    ("baselines.hier_her", ["--resume", "missing_run"], "missing_run"),
    ("baselines.hier_her", ["--primitives", "missing.pt", "--env-steps", "100"], "missing.pt"),
    ("baselines.flat_her", ["--model", "missing.zip"], "missing.zip"),
    ("baselines.flat_marl", ["--model", "missing.zip"], "missing.zip"),
    ("baselines.flat_marl", ["--resume", "missing_run"], "missing_run"),
    ("baselines.mappo", ["--model", "missing.pt"], "missing.pt"),
    ("baselines.ippo", ["--resume", "missing_run"], "missing_run"),
    ("baselines.random_skills", ["--primitives", "missing.pt"], "missing.pt"),
    ("baselines.compare", ["--methods", "magic"], "magic"),
    ("baselines.rllib_ppo", ["--task", "three_ant_dance_v0"], "three_ant_dance_v0"),
    ("primitives.train", ["--resume", "missing.pt"], "missing.pt"),
    ("primitives.evaluate", ["--robot", "ant", "--primitives", "missing.pt"], "missing.pt"),
    ("primitives.checkpoint", ["--add-checksum", "missing.pt"], "missing.pt"),
    ("primitives.checkpoint", ["--check", "--manifest"], "--manifest and --check"),
    ("baselines.hier_her", ["--env-steps", "many"], "many"),  # tyro's own parse error
    ("coopskill_envs.play", ["--task", "three_ant_dance_v0", "--video", "out.mp4"], "three_ant_dance_v0"),
]


def _run(tmp_path, module, arguments, **environment):
    return subprocess.run(
        [sys.executable, "-m", module, *arguments], cwd=tmp_path, capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(REPO), **environment}, timeout=120,
    )


@pytest.mark.parametrize("module, arguments, named", USER_ERRORS,
                         ids=[f"{m}:{' '.join(a)}" for m, a, _ in USER_ERRORS])
def test_user_error_is_one_line_and_status_2(tmp_path, module, arguments, named):
    result = _run(tmp_path, module, arguments)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and named in lines[0], result.stderr
    assert "Traceback" not in result.stderr


def test_debug_flag_and_variable_show_the_traceback(tmp_path):
    flagged = _run(tmp_path, "baselines.flat_her", ["--model", "missing.zip", "--debug"])
    assert "Traceback" in flagged.stderr and "no saved model at missing.zip" in flagged.stderr
    variable = _run(tmp_path, "primitives.evaluate", ["--robot", "ant", "--primitives", "missing.pt"],
                    COOPSKILL_DEBUG="1")
    assert "Traceback" in variable.stderr and variable.returncode != 0


def test_a_model_of_another_task_is_one_line(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    PPO("MlpPolicy", make_vec_env("Pendulum-v1"), n_steps=8, batch_size=8, device="cpu").save(
        tmp_path / "pendulum.zip")
    result = _run(tmp_path, "baselines.play", ["--model", "pendulum.zip", "--video", "out.mp4"])
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.count("\n") == 1 and "pendulum.zip" in result.stderr


def test_parser_messages_become_one_line():
    argparse_text = "usage: play [-h] [--env {a,b}]\nplay: error: argument --env: invalid choice: 'c'\n"
    assert usage_message(argparse_text) == "argument --env: invalid choice: 'c'"
    tyro_box = (
        "\u256d\u2500 Value error \u2500\u2500\u2500\u256e\n"
        "\u2502 Error parsing --timesteps: invalid literal for  \u2502\n"
        "\u2502 int() with base 10: 'many'                     \u2502\n"
        "\u2502 \u2500\u2500\u2500\u2500\u2500\u2500\u2500\u2500 \u2502\n"
        "\u2502 Argument helptext:                             \u2502\n"
        "\u2570\u2500\u2500\u2500\u2500\u2500\u2500\u2500\u2500\u256f\n"
    )
    expected = "Error parsing --timesteps: invalid literal for int() with base 10: 'many'"
    assert usage_message(tyro_box) == expected


def test_installed_scripts_report_errors_the_same_way():
    # tomllib is Python 3.11+; the package supports 3.10
    section = (REPO / "pyproject.toml").read_text().split("[project.scripts]\n")[1].split("\n[")[0]
    scripts = dict(re.findall(r'^([\w-]+) = "([\w.:]+)"$', section, re.M))
    assert set(scripts) == {"coopskill-rollout", "coopskill-play"}
    for target in scripts.values():
        module, _, function = target.partition(":")
        entry = getattr(importlib.import_module(module), function)
        assert entry.__name__ == "cli" and "run_main" in entry.__code__.co_names, target


#: Every command that takes a seed, with the arguments that make it otherwise valid (``{out}`` is a
#: folder under the test's own), and the flag its message must name.
SEED_COMMANDS = [
    ("baselines.hier_her", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.hier_her", ["--task", "two_manipulator_bar_push_v2", "--seed", "-1", "--out", "{out}"],
     "--seed"),
    ("baselines.flat_her", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.flat_her", ["--task", "two_ant_bar_push_v2", "--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.flat_marl", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.mappo", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.ippo", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.rllib_ppo", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.random_skills", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("baselines.compare", ["--seeds", "0", "-1", "--out", "{out}"], "--seeds"),
    ("baselines.play", ["--seed", "-1", "--policy", "random", "--video", "{out}/a.mp4"], "--seed"),
    ("coopskill_envs.rollout", ["--seed", "-1"], "--seed"),
    ("coopskill_envs.play", ["--seed", "-1", "--video", "{out}/a.mp4"], "--seed"),
    ("primitives.train", ["--seed", "-1", "--out", "{out}"], "--seed"),
    ("primitives.evaluate", ["--robot", "ant", "--seed", "-1", "--json", "{out}/e.json"], "--seed"),
    ("experiments.skill_flips", ["--seed", "-1"], "--seed"),
    ("experiments.arm_push_ceiling", ["--seed", "-1"], "--seed"),
    ("benchmarks.main_job_speed", ["--seed", "-1"], "--seed"),
    ("baselines.hier_her", ["--seed", str(2**32), "--out", "{out}"], "--seed"),
]


@pytest.mark.parametrize("module, arguments, flag", SEED_COMMANDS,
                         ids=[f"{m}:{' '.join(a)}" for m, a, _ in SEED_COMMANDS])
def test_a_bad_seed_is_one_line_status_2_and_writes_nothing(tmp_path, monkeypatch, capsys, module, arguments,
                                                           flag):
    """``--seed -1`` used to give a 50-line traceback from inside gymnasium and leave an empty run
    folder; every command checks its seed when it parses it, before it writes anything. In the
    test's process, through `run_main` as the command runs it (three commands also as processes,
    below)."""
    if module == "baselines.rllib_ppo":
        pytest.importorskip("ray")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [module, *(a.format(out=tmp_path / "out") for a in arguments)])
    main = importlib.import_module(module).main
    with pytest.raises(SystemExit) as exit_:
        run_main(main)
    lines = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2, lines
    assert len(lines) == 1 and lines[0].startswith("error: ") and flag in lines[0], lines
    assert "must be an integer in [0, 2**32 - 1]" in lines[0], lines
    assert not any(tmp_path.iterdir()), sorted(p.name for p in tmp_path.rglob("*"))


@pytest.mark.parametrize("module", ["baselines.hier_her", "coopskill_envs.rollout", "primitives.train"])
def test_a_bad_seed_as_a_process(tmp_path, module):
    out = [] if module == "coopskill_envs.rollout" else ["--out", "out"]
    result = _run(tmp_path, module, ["--seed", "-1", *out])
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1 and "--seed" in lines[0], result.stderr
    assert not any(tmp_path.iterdir())


def test_every_command_with_a_seed_flag_is_checked():
    from test_cli_vocabulary import commands, flags

    seeded = {name.removesuffix(".py").replace("/", ".") for name, command in commands().items()
              if {"--seed", "--seeds"} & set(flags(command))}
    checked = {module for module, _, _ in SEED_COMMANDS}
    assert seeded <= checked, sorted(seeded - checked)
