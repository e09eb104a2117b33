"""Each method module exports one `METHOD` that `baselines.compare` iterates."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from baselines import compare
from baselines.run.method import Budget, Method

BUDGET = Budget(env_steps=20_000, skill_interval=10, evaluations=4, eval_episodes=3)


def test_every_method_has_its_own_run_folder(tmp_path):
    folders = {}
    for name, method in compare.METHODS.items():
        assert isinstance(method, Method) and method.name == name
        config = method.make_config("two_ant_reach_v0", 1, BUDGET, tmp_path)
        assert config.task == "two_ant_reach_v0" and config.seed == 1
        assert Path(config.run_dir).is_relative_to(tmp_path)
        folders[name] = config.run_dir
    assert len(set(folders.values())) == len(folders), folders


@pytest.mark.parametrize("name", sorted(compare.METHODS))
def test_every_trainer_lays_its_run_out_as_out_method_task_seed(name, tmp_path):
    """One layout for every trainer (docs/index.md, ``--out``): two methods given one ``--out`` never
    share a folder. hier_her_diayn is hier_her's trainer over other primitives, under out/diayn."""
    config = compare.METHODS[name].make_config("two_ant_reach_v0", 1, BUDGET, tmp_path)
    parent = tmp_path / "diayn" if name == "hier_her_diayn" else tmp_path
    assert Path(config.run_dir) == parent / config.method / "two_ant_reach_v0_s1"


def test_rllib_ppo_lays_its_run_out_as_the_other_trainers(tmp_path):
    from baselines.rllib_ppo import RllibPpoConfig

    config = RllibPpoConfig(task="two_manipulator_bar_push_v2", seed=3, out=tmp_path)
    assert config.run_dir == tmp_path / "rllib_ppo" / "two_manipulator_bar_push_v2_s3"
    assert RllibPpoConfig().run_dir == Path("runs/rllib_ppo/two_ant_reach_v0_s0")


def test_the_hierarchy_and_the_flat_baseline_get_the_same_budget(tmp_path):
    hier = compare.METHODS["hier_her"].make_config("two_ant_reach_v0", 0, BUDGET, tmp_path)
    flat = compare.METHODS["flat_her"].make_config("two_ant_reach_v0", 0, BUDGET, tmp_path)
    assert hier.trainer_steps * hier.skill_interval == flat.trainer_steps == BUDGET.env_steps
    # As many gradient steps: one per skill choice, one per skill_interval task steps.
    assert hier.trainer_steps // hier.in_trainer_steps("train_freq") == flat.trainer_steps // flat.train_freq


def test_a_method_that_does_not_apply_is_skipped_with_its_reason(tmp_path, capsys):
    calls = []
    method = Method("never", lambda task, seed, budget, out: calls.append(task),
                    train=lambda config: {}, skip_reason=lambda task: "not for this task")
    config = compare.CompareConfig(methods=("random_skills",), seeds=(0,), eval_episodes=1, out=tmp_path,
                                   table=tmp_path / "t.md", plot=tmp_path / "p.png")
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(compare.METHODS, "never", method)
        results = compare.run(dataclasses.replace(config, methods=("never", "random_skills")))
    assert set(results) == {("two_ant_reach_v0", "random_skills")} and calls == []
    assert "two_ant_reach_v0 never: not for this task, skipped" in capsys.readouterr().out


def test_methods_are_found_by_their_modules(tmp_path, monkeypatch):
    """A module of `baselines` that exports ``METHOD`` joins the comparison with no other edit."""
    import baselines
    from baselines.compare import find_methods

    assert set(compare.METHODS) == {"flat_her", "flat_marl", "hier_her", "hier_her_diayn", "ippo", "mappo",
                                   "random_skills"}
    (tmp_path / "toy_method.py").write_text(
        "from baselines.run.method import Method\n"
        "METHOD = Method('toy', lambda task, seed, budget, out: None, lambda config: {})\n"
    )
    monkeypatch.setattr(baselines, "__path__", [*baselines.__path__, str(tmp_path)])
    try:
        found = find_methods()
    finally:
        import sys

        sys.modules.pop("baselines.toy_method", None)
    assert set(found) == set(compare.METHODS) | {"toy"}
    assert found["toy"].train(None) == {}


def test_the_plot_shades_the_seeds_range(tmp_path, monkeypatch):
    import matplotlib.axes

    config = compare.CompareConfig(methods=("hier_her",), seeds=(0, 1), out=tmp_path, plot=tmp_path / "p.png")
    summaries = []
    for seed, rates in ((0, [0.0, 0.2, 0.6]), (1, [0.0, 0.4, 0.8])):
        run_dir = compare._run_dir(config, "hier_her", "two_ant_reach_v0", seed)
        run_dir.mkdir(parents=True)
        rows = "".join(f"{i},{i * 10},{rate}\n" for i, rate in enumerate(rates))
        (run_dir / "curve.csv").write_text("timesteps,low_level_steps,success_rate\n" + rows)
        summaries.append({"seed": seed, "final_eval": {"success_rate": rates[-1]}})
    bands = []
    original = matplotlib.axes.Axes.fill_between

    def recording(self, x, low, high, **kwargs):
        bands.append((low, high))
        return original(self, x, low, high, **kwargs)

    monkeypatch.setattr(matplotlib.axes.Axes, "fill_between", recording)
    compare.write_plot(config, {("two_ant_reach_v0", "hier_her"): summaries})
    assert config.plot.stat().st_size > 1000
    [(low, high)] = bands
    assert list(low) == [0.0, 0.2, 0.6] and list(high) == [0.0, 0.4, 0.8]


def test_the_table_gives_each_row_the_budget_its_runs_trained_for(tmp_path):
    """Runs linked in from elsewhere may have another budget than --env-steps: the row says so."""
    config = compare.CompareConfig(methods=("mappo",), seeds=(0, 1), out=tmp_path, table=tmp_path / "t.md",
                                   plot=tmp_path / "p.png")
    final = {"success_rate": 0.5, "final_success_rate": 0.25, "any_step_success_rate": 0.5}

    def summary(seed, steps):
        return {"seed": seed, "low_level_steps": steps, "wall_time_s": 10.0, "gradient_steps": 5,
                "final_eval": final}

    compare.write_table(config, {
        ("two_ant_reach_v0", "mappo"): [summary(0, 151_200), summary(1, 300_000)],
        ("two_ant_reach_v0", "random_skills"): [summary(0, 0)],
    })
    rows = config.table.read_text().splitlines()
    assert "| two_ant_reach_v0 | mappo | 2 | 151,200, 300,000 | 0.50 ± 0.00 |" in rows[4]
    assert "| two_ant_reach_v0 | random_skills | 1 | 0 | 0.50 ± 0.00 |" in rows[5]


def test_the_comparison_runs_each_tasks_recipe_at_its_own_skill_interval(tmp_path):
    """By default (skill_interval None) the hierarchy runs the task's recipe (the arm's d = 5, TQC), and
    the flat SAC baseline and the random skills follow that interval; a given interval overrides it."""
    from baselines.hier_her import TASK_DEFAULTS

    budget = compare.CompareConfig(env_steps=150_000, out=tmp_path).budget
    arm, ant = "two_manipulator_bar_push_v2", "two_ant_bar_push_v2"
    hier = compare.METHODS["hier_her"].make_config(arm, 0, budget, tmp_path)
    assert (hier.skill_interval, hier.algo, hier.primitives) == (5, "tqc", TASK_DEFAULTS[arm]["primitives"])
    assert hier.env_steps == 150_000 and hier.train_freq == 5
    assert compare.METHODS["flat_her"].make_config(arm, 0, budget, tmp_path).train_freq == 5
    random = compare.METHODS["random_skills"].make_config(arm, 0, budget, tmp_path)
    assert (random.skill_interval, random.primitives) == (5, TASK_DEFAULTS[arm]["primitives"])
    assert compare.METHODS["hier_her"].make_config(ant, 0, budget, tmp_path).skill_interval == 10
    fixed = dataclasses.replace(budget, skill_interval=10)
    assert compare.METHODS["hier_her"].make_config(arm, 0, fixed, tmp_path).skill_interval == 10
    assert compare.METHODS["flat_her"].make_config(arm, 0, fixed, tmp_path).train_freq == 10
    with pytest.raises(ValueError, match="skill_interval must be >= 1 or None, got 0"):
        compare.CompareConfig(skill_interval=0)
