"""Per-task defaults of the hierarchy (`baselines.hier_her.TASK_DEFAULTS`): the recipe of each task,
flags on top of it, and a smoke training of every recipe at a tiny budget."""

from __future__ import annotations

import dataclasses

import pytest

from baselines import hier_her

RECIPE_TASKS = sorted(hier_her.TASK_DEFAULTS)


def test_every_recipe_names_a_task_and_config_fields():
    hier_her.check_task_defaults(hier_her.TASK_DEFAULTS)
    with pytest.raises(ValueError, match="task must be one of"):
        hier_her.check_task_defaults({"three_ant_dance_v0": {}})
    with pytest.raises(ValueError, match=r"TASK_DEFAULTS\['two_ant_reach_v0'\] names \['skills_per_robot'\]"):
        hier_her.check_task_defaults({"two_ant_reach_v0": {"skills_per_robot": 3}})


def test_flags_override_the_tasks_recipe(monkeypatch):
    monkeypatch.setitem(hier_her.TASK_DEFAULTS, "two_manipulator_bar_push_v2",
                        {"algo": "tqc", "env_steps": 40_000, "tau": 0.05})
    config = hier_her.parse_config(["--task", "two_manipulator_bar_push_v2", "--env-steps", "20000"])
    assert (config.algo, config.env_steps, config.tau) == ("tqc", 20_000, 0.05)
    config = hier_her.parse_config(["--task=two_manipulator_bar_push_v2", "--algo", "sac"])
    assert (config.algo, config.env_steps) == ("sac", 40_000)
    # Other tasks keep the class defaults.
    reach = hier_her.parse_config([])
    assert (reach.task, reach.algo, reach.env_steps) == ("two_ant_reach_v0", "sac", 150_000)
    assert hier_her.HierHerConfig.for_task("two_manipulator_bar_push_v2", seed=3).algo == "tqc"


def test_reach_trains_on_the_class_defaults():
    """The reach results (docs/history.md) were measured on the class defaults: no recipe may
    change them without new reach runs."""
    assert "two_ant_reach_v0" not in hier_her.TASK_DEFAULTS
    assert hier_her.HierHerConfig.for_task("two_ant_reach_v0") == hier_her.HierHerConfig()


@pytest.mark.parametrize("task", RECIPE_TASKS)
def test_task_recipe_trains(task, tmp_path):
    """Each recipe as it is (its learner, primitive, skill interval, action scale), at a tiny budget."""
    recipe = hier_her.TASK_DEFAULTS[task]
    interval = recipe.get("skill_interval", 10)
    tiny = {"env_steps": 240 * interval, "learning_starts": 60 * interval, "eval_freq": 120 * interval}
    config = hier_her.HierHerConfig.for_task(
        task, **tiny, eval_episodes=1, batch_size=16, out=tmp_path, progress=False, max_cycles=200,
        eval_process=False,
    )
    for name, value in recipe.items():
        if name not in tiny:
            assert getattr(config, name) == value, name
    summary = hier_her.train(config)
    assert summary["algo"] == config.algo
    assert summary["final_eval"]["timesteps"] == config.trainer_steps
    evaluated = hier_her.evaluate_saved(dataclasses.replace(
        hier_her.HierHerConfig.for_task(task, max_cycles=200, eval_episodes=1),
        model=config.run_dir / "model.zip"))
    assert evaluated["episodes"] == 1
