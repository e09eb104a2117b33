"""Smoke trainings of a few hundred steps for each trainer (long runs are benchmarks)."""

from __future__ import annotations

import csv
import dataclasses
import json
import os

import numpy as np
import pytest
from helpers import LinearPrimitive

from baselines import flat_her, hier_her


class _SuccessOnlyInsideIntervals:
    """An env whose goal holds inside every interval of the second step, never at its end."""

    def reset(self, seed=None, options=None):
        self.t = 0
        return 0, {}

    def step(self, action):
        self.t += 1
        info = {"is_success": False, "success_during_interval": self.t == 2}
        return 0, 0.0, False, self.t == 3, info


def test_evaluation_counts_success_inside_skill_intervals_apart():
    from baselines.run.evaluation import evaluate

    result = evaluate(lambda observation: 0, _SuccessOnlyInsideIntervals(), episodes=3)
    assert (result.success_rate, result.any_step_success_rate, result.final_success_rate) == (0, 1, 0)


class _SharedPushes:
    """An env that succeeds at its second step; episode ``seed % 3``: the shares at that step are
    (0.5, 0.5), (0.9, 0.1) or, with a late success only, (0.25, 0.75)."""

    SHARES = {0: [(0.3, 0.7), (0.5, 0.5), (1.0, 0.0)], 1: [(0.5, 0.5), (0.9, 0.1), (0.5, 0.5)],
              2: [(0.9, 0.1), (0.9, 0.1), (0.25, 0.75)]}

    def reset(self, seed=None, options=None):
        self.t, self.kind = 0, seed % 3
        return 0, {}

    def step(self, action):
        self.t += 1
        success = self.t >= (3 if self.kind == 2 else 2)
        shares = self.SHARES[self.kind][self.t - 1]
        info = {"is_success": success, "task_info": {"contact_impulse_shares": shares}}
        return 0, 0.0, False, self.t == 3, info


def test_cooperative_success_reads_the_shares_at_the_first_success():
    from baselines.run.evaluation import eval_seeds, evaluate

    episodes = 6
    result = evaluate(lambda observation: 0, _SharedPushes(), episodes=episodes)
    kinds = [seed % 3 for seed in eval_seeds(episodes)]
    assert result.success_rate == 1.0
    # kind 0: 0.5 at its success (its final 0.0 does not count); kind 1: 0.1; kind 2: 0.25.
    assert result.cooperative_success_rate == pytest.approx(sum(k in (0, 2) for k in kinds) / episodes)
    assert result.mean_cooperation == pytest.approx(
        np.mean([{0: 0.0, 1: 0.5, 2: 0.25}[k] for k in kinds]))


def test_hier_her_smoke(tmp_path):
    config = hier_her.HierHerConfig(
        env_steps=3000, learning_starts=1000, eval_freq=1500, eval_episodes=2, batch_size=32,
        out=tmp_path, progress=False, max_cycles=100, buffer_size=10_000,
        # In this process: the evaluation and env processes have tests of their own, and
        # starting them is most of a small run's time.
        eval_process=False, env_process=False,
    )
    summary = hier_her.train(config, primitives=LinearPrimitive())
    run = config.run_dir
    for name in ("model.zip", "curve.csv", "curve.png", "summary.json"):
        assert (run / name).is_file(), name
    with open(run / "curve.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["timesteps"]) for r in rows] == [0, 150, 300]
    assert int(rows[-1]["low_level_steps"]) == 300 * config.skill_interval
    assert 0.0 <= float(rows[-1]["success_rate"]) <= float(rows[-1]["any_step_success_rate"]) <= 1.0
    assert json.loads((run / "summary.json").read_text())["trainer_steps"] == 300
    assert summary["final_eval"]["timesteps"] == 300
    # One SAC update after each step past learning_starts (train_freq 1), in one learning loop of
    # one model: a second loop would start a second tensorboard run.
    assert summary["gradient_steps"] == 300 - config.in_trainer_steps("learning_starts") == 300 - 100
    assert sorted(path.name for path in (run / "tb").iterdir()) == ["sac_her_1"]

    video = tmp_path / "rollout.gif"
    evaluated = hier_her.evaluate_saved(
        hier_her.HierHerConfig(model=run / "model.zip", video=video, eval_episodes=2,
                               max_cycles=30),  # 30 frames: rendering is most of the time
        primitives=LinearPrimitive(),
    )
    assert set(evaluated) >= {"success_rate", "final_success_rate", "episodes"}
    assert video.stat().st_size > 1000


def test_last_curve_row_evaluates_the_saved_model(tmp_path, monkeypatch):
    from stable_baselines3 import SAC

    from baselines.run import evaluation

    probe_actions = []
    original = evaluation.evaluate

    def spy(predict, env, *, episodes, on_step=None):
        observation, _ = env.reset(seed=123)
        probe_actions.append(np.asarray(predict(observation)).copy())
        return original(predict, env, episodes=episodes, on_step=on_step)

    monkeypatch.setattr(evaluation, "evaluate", spy)
    config = hier_her.HierHerConfig(
        env_steps=2000, learning_starts=500, eval_freq=1000, eval_episodes=1, batch_size=32,
        out=tmp_path, progress=False, max_cycles=50, eval_process=False,  # the spy is in-process
    )
    hier_her.train(config, primitives=LinearPrimitive())
    with open(config.run_dir / "curve.csv") as f:
        assert [int(r["timesteps"]) for r in csv.DictReader(f)] == [0, 100, 200]
    env = hier_her.make_env(config, primitives=LinearPrimitive())
    saved = SAC.load(config.run_dir / "model.zip", env=env, device="cpu")
    observation, _ = env.reset(seed=123)
    np.testing.assert_array_equal(saved.predict(observation, deterministic=True)[0], probe_actions[-1])
    assert not np.array_equal(probe_actions[-2], probe_actions[-1])  # the policy did change


def test_hier_her_bad_config_and_bad_model(tmp_path):
    with pytest.raises(ValueError, match="task must be one of"):
        hier_her.HierHerConfig(task="three_ant_dance_v0")
    with pytest.raises(ValueError, match="skill_interval"):
        hier_her.HierHerConfig(skill_interval=0)
    with pytest.raises(ValueError, match="action_scale"):
        hier_her.HierHerConfig(action_scale=1.5)
    with pytest.raises(ValueError, match="train_freq must be a positive integer, got 0"):
        flat_her.FlatHerConfig(train_freq=0)
    with pytest.raises(ValueError, match="no saved model"):
        hier_her.evaluate_saved(hier_her.HierHerConfig(model=tmp_path / "missing.zip"))
    corrupt = tmp_path / "corrupt.zip"
    corrupt.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable SB3 model"):
        hier_her.evaluate_saved(hier_her.HierHerConfig(model=corrupt), primitives=LinearPrimitive())


def test_flat_her_smoke(tmp_path):
    config = flat_her.FlatHerConfig(
        env_steps=300, learning_starts=100, eval_freq=300, eval_episodes=1, batch_size=32,
        out=tmp_path, progress=False, max_cycles=60, buffer_size=1_000, eval_process=False,
    )
    summary = flat_her.train(config)
    assert (config.run_dir / "model.zip").is_file()
    assert summary["low_level_steps"] == 300
    # one update per 10 task steps after learning_starts: the hierarchy's count at skill_interval 10
    assert summary["gradient_steps"] == (300 - 100) // 10
    assert config.run_dir.parent.name == "flat_her"


def test_compare_smoke_writes_table_and_plot(tmp_path):
    from baselines import compare

    config = compare.CompareConfig(
        methods=("hier_her", "flat_marl", "random_skills"), seeds=(0,), env_steps=1200,
        evaluations=2,
        eval_episodes=1, out=tmp_path, table=tmp_path / "results.md", plot=tmp_path / "results.png",
    )
    results = compare.run(config)
    assert set(results) == {("two_ant_reach_v0", m) for m in ("hier_her", "flat_marl", "random_skills")}
    table = (tmp_path / "results.md").read_text()
    assert "| two_ant_reach_v0 | hier_her | 1 |" in table
    assert "| two_ant_reach_v0 | flat_marl | 1 |" in table
    assert (tmp_path / "results.png").stat().st_size > 1000
    # a second run reuses the summaries instead of training again
    assert compare.run(config)[("two_ant_reach_v0", "hier_her")][0]["final_eval"] == \
        results[("two_ant_reach_v0", "hier_her")][0]["final_eval"]
    # without training, the runs that are missing are left out (seed 1 never ran)
    found = compare.run(dataclasses.replace(config, seeds=(0, 1), train_missing=False))
    assert [len(summaries) for summaries in found.values()] == [1, 1, 1]
    assert "| two_ant_reach_v0 | hier_her | 1 |" in (tmp_path / "results.md").read_text()


def test_compare_rejects_unknown_method():
    from baselines import compare

    with pytest.raises(ValueError, match="unknown methods"):
        compare.CompareConfig(methods=("hier_her", "magic"))


def test_compare_skips_the_diayn_hierarchy_where_no_diayn_primitive_is_shipped(tmp_path):
    from baselines import compare
    from baselines.hier_her_diayn import diayn_primitive

    assert diayn_primitive("two_ant_reach_v0").name == "ant_diayn.pt"
    assert diayn_primitive("two_manipulator_bar_push_v2") is None
    config = compare.CompareConfig(
        tasks=("two_manipulator_bar_push_v2",), methods=("hier_her_diayn", "random_skills"), seeds=(0,),
        eval_episodes=1, out=tmp_path, table=tmp_path / "results.md", plot=tmp_path / "results.png",
    )
    assert set(compare.run(config)) == {("two_manipulator_bar_push_v2", "random_skills")}


@pytest.mark.parametrize("bf16", ["on", "off"])
def test_hier_her_trains_and_evaluates_with_tqc(tmp_path, bf16):
    """--algo tqc: sb3-contrib's TQC (bf16 on: BF16TQC) in the same run layer; --eval reads it back."""
    from sb3_contrib import TQC

    config = hier_her.HierHerConfig(
        algo="tqc", tau=0.05, bf16=bf16, env_steps=1500, learning_starts=500, eval_freq=750, eval_episodes=1,
        batch_size=32, out=tmp_path, progress=False, max_cycles=100, buffer_size=10_000,
        eval_process=False, env_process=False,
    )
    summary = hier_her.train(config, primitives=LinearPrimitive())
    assert (summary["algo"], summary["bf16"]) == ("tqc", bf16 == "on")
    env = hier_her.make_env(config, primitives=LinearPrimitive())
    model = TQC.load(config.run_dir / "model.zip", env=env)
    assert model.tau == 0.05
    # --eval reads the learner from the file: no --algo needed.
    evaluated = hier_her.evaluate_saved(
        hier_her.HierHerConfig(model=config.run_dir / "model.zip", eval_episodes=1, max_cycles=100),
        primitives=LinearPrimitive(),
    )
    assert evaluated["episodes"] == 1
    assert hier_her.sac_her.saved_algorithm(config.run_dir / "model.zip") == "tqc"
    with pytest.raises(ValueError, match="algo must be one of"):
        hier_her.HierHerConfig(algo="ddpg")
    with pytest.raises(ValueError, match="tau must be in"):
        hier_her.HierHerConfig(tau=0.0)


class _RenderedSuccessAtSeed(_SuccessOnlyInsideIntervals):
    """Renders a frame whose value is the step; succeeds at step 2 of the second evaluation seed only."""

    def reset(self, seed=None, options=None):
        from baselines.run.evaluation import eval_seeds

        self.succeeds = seed == eval_seeds(2)[1]
        return super().reset(seed=seed)

    def step(self, action):
        observation, reward, terminated, truncated, info = super().step(action)
        info["is_success"] = self.succeeds and self.t == 2
        return observation, reward, terminated, truncated, info

    def render(self):
        return np.full((6, 8, 3), 40 * self.t, dtype=np.uint8)


def test_success_strip_shows_the_first_successful_episode_up_to_its_success(tmp_path):
    import imageio.v2 as imageio

    from baselines.run.evaluation import eval_seeds
    from baselines.sac.sac_her import write_success_strip

    path = tmp_path / "strip.png"
    seed = write_success_strip(lambda observation: 0, _RenderedSuccessAtSeed(), path, episodes=3, frames=3)
    assert seed == eval_seeds(2)[1]
    picture = imageio.imread(path)
    assert picture.shape == (6, 3 * 8 + 2 * 4, 3)
    assert [int(picture[0, x, 0]) for x in (0, 12, 24)] == [0, 40, 80]  # start, step 1, the success
    assert write_success_strip(lambda observation: 0, _RenderedSuccessAtSeed(), tmp_path / "none.png",
                               episodes=1, frames=3) is None
    assert not (tmp_path / "none.png").exists()


def test_eval_refuses_env_settings_other_than_the_runs(tmp_path):
    """``--model MODEL`` with other primitives, skill interval or action scale than the run recorded
    in its summary.json would act over other skills with the same spaces: refused, naming the
    flags to pass; the run's own settings (a policy path given relative or absolute) pass."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"not a model")
    policy = tmp_path / "K.pt"
    trained = {"task": "two_ant_bar_push_v2", "primitives": str(policy), "skill_interval": 10,
               "action_scale": 0.6}
    (run / "summary.json").write_text(json.dumps({"method": "hier_her", "config": trained}))
    config = hier_her.HierHerConfig.for_task("two_ant_bar_push_v2", model=run / "model.zip")
    with pytest.raises(ValueError, match=r"trained with --primitives .*K\.pt --action-scale 0\.6 .*"
                                         r"primitives='shipped', action_scale=None"):
        hier_her.evaluate_saved(config)
    same = hier_her.HierHerConfig.for_task("two_ant_bar_push_v2", model=run / "model.zip",
                                           primitives=os.path.relpath(policy), action_scale=0.6)
    with pytest.raises(ValueError, match="is not a readable SB3 model"):  # past the check
        hier_her.evaluate_saved(same)
    (run / "summary.json").unlink()  # a model copied alone: nothing to check against
    with pytest.raises(ValueError, match="is not a readable SB3 model"):
        hier_her.evaluate_saved(config)
