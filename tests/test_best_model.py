"""The best model on validation (`baselines.run.evaluation`): validation seeds apart from the
evaluation's, ``best_model.zip`` beside ``model.zip``, the summary's ``best_eval``, ``--eval``
reproducing it, in process and with the evaluation process, and through a resume."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers import LinearPrimitive, killed_after_first_checkpoint

from baselines import hier_her, mappo
from baselines.ppo import torchrl_ppo
from baselines.run import checkpoints, evaluation
from baselines.run.evaluation import best_row, eval_seeds, is_new_best, validation_seeds

_SETTINGS = dict(env_steps=2000, learning_starts=500, eval_freq=1000, eval_episodes=1, validation_episodes=2,
                 batch_size=32, max_cycles=50, hidden_size=32, progress=False, buffer_size=20_000,
                 env_process=False)


def _row(timesteps, validation=None, final=0.0):
    row = {"timesteps": timesteps, "success_rate": 0.5}
    if validation is not None:
        row.update(validation_success_rate=validation, validation_final_success_rate=final)
    return row


def test_the_best_row_is_the_best_validation_and_the_earliest_of_equals():
    rows = [_row(0, 0.1), _row(1, 0.4), _row(2, 0.4), _row(3, 0.4, final=0.3), _row(4, 0.2), _row(5)]
    assert best_row(rows)["timesteps"] == 3  # the final success breaks the tie of 0.4
    assert best_row(rows[:3])["timesteps"] == 1  # the earliest of equals
    assert [is_new_best(rows[:n]) for n in range(1, 7)] == [True, True, False, True, False, False]
    assert best_row([_row(0), _row(1)]) is None  # a run without validation keeps no best model
    # a curve read back from curve.csv: validation columns blank where a row has none
    assert best_row([{"validation_success_rate": "", "validation_final_success_rate": ""}]) is None


def test_validation_seeds_are_apart_from_the_evaluations_and_the_training_episodes():
    validation = set(validation_seeds(1000))
    assert len(validation) == 1000
    assert not validation & set(eval_seeds(1000)) and min(validation) > max(eval_seeds(10**6))
    assert min(validation) > 10**6  # training episodes count up from the run's seed


def _actor_tensors(model_zip: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(model_zip) as archive:
        policy = torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)
    return {name: tensor for name, tensor in policy.items() if name.startswith("actor.")}


def _same(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[name], b[name]) for name in a)


@pytest.fixture
def best_at_step_100(monkeypatch):
    """Rank the validations so that the evaluation at trainer step 100 of 200 is the best: a
    middle one, neither the first policy nor the saved last one (an untrained policy's validation
    figures are all 0)."""
    def key(row):
        if row.get("validation_success_rate") in (None, ""):
            return None
        return (1.0 if int(row["timesteps"]) == 100 else 0.0, 0.0)

    monkeypatch.setattr(evaluation, "validation_key", key)


def test_best_model_holds_the_best_validations_policy_in_and_out_of_process(tmp_path, monkeypatch,
                                                                            best_at_step_100):
    probes, seen_seeds = [], []
    evaluate, outcomes = evaluation.evaluate, evaluation.episode_outcomes

    def spy_evaluate(predict, env, *, episodes, on_step=None):
        observation, _ = env.reset(seed=123)
        probes.append(np.asarray(predict(observation)).copy())
        return evaluate(predict, env, episodes=episodes, on_step=on_step)

    def spy_outcomes(predict, env, seeds, **kwargs):
        seen_seeds.append(list(seeds))
        return outcomes(predict, env, seeds, **kwargs)

    monkeypatch.setattr(evaluation, "evaluate", spy_evaluate)
    monkeypatch.setattr(evaluation, "episode_outcomes", spy_outcomes)
    here = hier_her.HierHerConfig(out=tmp_path / "here", eval_process=False, **_SETTINGS)
    summary = hier_her.train(here, primitives=LinearPrimitive())
    assert seen_seeds == [eval_seeds(1), validation_seeds(2)] * 3  # an evaluation, then its validation
    assert summary["best_eval"]["timesteps"] == 100 and summary["best_model"] == "best_model.zip"
    assert "validation_success_rate" not in summary["best_eval"]  # validation figures are not results
    assert "validation_success_rate" not in summary["final_eval"]
    env = hier_her.make_env(here, primitives=LinearPrimitive())
    from stable_baselines3 import SAC

    best = SAC.load(here.run_dir / "best_model.zip", env=env, device="cpu")
    observation, _ = env.reset(seed=123)
    np.testing.assert_array_equal(best.predict(observation, deterministic=True)[0], probes[1])
    assert not np.array_equal(probes[1], probes[2]) and not np.array_equal(probes[1], probes[0])

    # --eval of best_model.zip gives the summary's best figures (on the evaluation seeds)
    evaluated = hier_her.evaluate_saved(hier_her.HierHerConfig(model=here.run_dir / "best_model.zip",
                                                               **_SETTINGS), primitives=LinearPrimitive())
    for name in ("success_rate", "final_success_rate", "any_step_success_rate", "mean_return"):
        assert evaluated[name] == summary["best_eval"][name], name

    # The evaluation process evaluates a snapshot: its best model holds the same actor.
    there = hier_her.HierHerConfig(out=tmp_path / "there", eval_process=True, **_SETTINGS)
    summary_there = hier_her.train(there, primitives=LinearPrimitive())
    assert summary_there["best_eval"] == summary["best_eval"]
    best_there = _actor_tensors(there.run_dir / "best_model.zip")
    assert _same(best_there, _actor_tensors(here.run_dir / "best_model.zip"))
    assert not _same(best_there, _actor_tensors(there.run_dir / "model.zip"))


def test_no_validation_no_best_model(tmp_path):
    settings = {**_SETTINGS, "validation_episodes": 0}
    config = hier_her.HierHerConfig(out=tmp_path, eval_process=False, **settings)
    summary = hier_her.train(config, primitives=LinearPrimitive())
    assert "best_eval" not in summary and not (config.run_dir / "best_model.zip").exists()
    with pytest.raises(ValueError, match="--validation-episodes must be an integer >= 0"):
        hier_her.HierHerConfig(validation_episodes=-1)


def test_a_resumed_run_keeps_the_uninterrupted_runs_best_model(tmp_path, best_at_step_100):
    whole = hier_her.HierHerConfig(out=tmp_path / "whole", eval_process=False, checkpoint_every=0,
                                   **_SETTINGS)
    hier_her.train(whole, primitives=LinearPrimitive())
    cut = hier_her.HierHerConfig(out=tmp_path / "cut", eval_process=False, checkpoint_every=1300,
                                 **_SETTINGS)
    with killed_after_first_checkpoint():
        hier_her.train(cut, primitives=LinearPrimitive())
    # cut at trainer step 130: after the best evaluation (100), before the last
    assert checkpoints.read_checkpoint(cut.run_dir).state["num_timesteps"] == 130
    resumed = checkpoints.resumed_config(hier_her.HierHerConfig(resume=cut.run_dir, progress=False))
    hier_her.train(resumed, primitives=LinearPrimitive())
    runs = (whole.run_dir, cut.run_dir)
    assert _same(*(_actor_tensors(run / "best_model.zip") for run in runs))
    best = [json.loads((run / "summary.json").read_text())["best_eval"] for run in runs]
    assert best[0] == best[1] and best[0]["timesteps"] == 100


def test_torchrl_ppo_keeps_its_best_model_too(tmp_path, best_at_step_100):
    settings = dict(env_steps=150, num_copies=1, rollout_steps=50, minibatches=1, n_epochs=1, hidden_size=16,
                    max_cycles=25, eval_freq=50, eval_episodes=1, validation_episodes=1, progress=False,
                    device="cpu")
    config = mappo.MappoConfig(out=tmp_path, **settings)
    summary = torchrl_ppo.train(config)
    assert summary["best_eval"]["timesteps"] == 100 and summary["best_model"] == "best_model.pt"
    assert summary["final_eval"]["timesteps"] == 150
    best = torch.load(config.run_dir / "best_model.pt", weights_only=False)
    last = torch.load(config.run_dir / "model.pt", weights_only=False)
    assert not all(torch.equal(best["policy"][k], last["policy"][k]) for k in last["policy"])
    evaluated = torchrl_ppo.evaluate_saved(mappo.MappoConfig(model=config.run_dir / "best_model.pt",
                                                             **{**settings, "validation_episodes": 0}))
    assert evaluated["success_rate"] == summary["best_eval"]["success_rate"]
