"""The training env in a second process (baselines.envs.env_process): same env, same errors, same runs."""

from __future__ import annotations

import functools
import io
import zipfile

import numpy as np
import pytest
import torch
from helpers import LinearPrimitive, killed_after_first_checkpoint

from baselines import hier_her
from baselines.envs.env_process import EnvProcess, EnvProcessError, env_process_of
from baselines.run import checkpoints, episodes
from baselines.sac.sac_her import algorithm_class
from coopskill_envs.core.errors import ActionError


def _reach_env(**kwargs):
    from baselines.envs.hierarchy import SkillHierarchyEnv

    return SkillHierarchyEnv("two_ant_reach_v0", primitives=LinearPrimitive(),
                             task_kwargs={"max_cycles": 40}, **kwargs)


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return a.dtype == np.asarray(b).dtype and np.array_equal(a, b)
    if isinstance(a, episodes.EpisodeRecord):
        return _same(vars(a), vars(b))
    return a == b


@pytest.fixture
def remote():
    env = EnvProcess(functools.partial(_reach_env))
    yield env
    env.close()


def test_the_env_process_steps_as_the_env_does_in_process(remote):
    here = episodes.EpisodeRecorder(_reach_env())
    rng = np.random.default_rng(0)
    assert _same(remote.reset(seed=5), here.reset(seed=5))
    for step in range(7):  # past the end of the 4-choice episode: steps after it are refused alike
        action = rng.uniform(-1, 1, remote.action_space.shape).astype(np.float32)
        if step % 2:
            remote.step_async(action)
        if step == 4:
            with pytest.raises(RuntimeError, match="finished episode"):
                here.step(action)
            with pytest.raises(RuntimeError, match="finished episode"):
                remote.step(action)
            assert _same(remote.reset(seed=6), here.reset(seed=6))
            continue
        assert _same(remote.step(action), here.step(action))
    assert _same(remote.record, here.record)
    assert remote.steps_per_action == here.env.steps_per_action
    achieved, desired = np.zeros((3, 4)), np.full((3, 4), 0.1)
    assert np.array_equal(remote.compute_reward(achieved, desired, [{}] * 3),
                          here.env.compute_reward(achieved, desired, [{}] * 3))


def test_the_record_leaves_out_a_step_in_flight_and_replays_to_its_start(remote):
    observation, _ = remote.reset(seed=1)
    actions = [np.full(remote.action_space.shape, v, np.float32) for v in (0.5, -0.5, 0.25)]
    for action in actions[:2]:
        observation, *_ = remote.step(action)
    remote.step_async(actions[2])
    record = remote.record
    assert len(record.actions) == 2
    after_third = remote.step(actions[2])[0]
    assert len(remote.record.actions) == 3
    replayed = remote.replay(record)
    assert _same(replayed, observation)
    assert _same(remote.step(actions[2])[0], after_third)


def test_a_bad_action_raises_the_env_s_own_error_in_the_trainer(remote):
    remote.reset(seed=0)
    bad = np.full(remote.action_space.shape, np.nan, np.float32)
    with pytest.raises(ActionError, match="finite"):
        remote.step(bad)
    remote.step_async(np.zeros(3, np.float32))  # the wrong shape, found when it is collected
    with pytest.raises(ActionError):
        remote.step(np.zeros(3, np.float32))
    # The env goes on: the worker answered both and serves the next request.
    assert remote.step(np.zeros(remote.action_space.shape, np.float32))[0]["observation"].size


def test_collecting_another_action_than_the_one_in_flight_is_refused(remote):
    remote.reset(seed=0)
    remote.step_async(np.zeros(remote.action_space.shape, np.float32))
    with pytest.raises(RuntimeError, match="in flight"):
        remote.step_async(np.zeros(remote.action_space.shape, np.float32))
    with pytest.raises(RuntimeError, match="another action"):
        remote.step(np.ones(remote.action_space.shape, np.float32))


def test_a_dead_env_process_raises_env_process_error(remote):
    remote.reset(seed=0)
    remote._process.kill()
    remote._process.join()
    with pytest.raises(EnvProcessError, match="exited"):
        remote.step(np.zeros(remote.action_space.shape, np.float32))


def test_an_env_that_fails_to_build_and_an_unpicklable_factory_are_clear_errors():
    from baselines.envs.hierarchy import SkillHierarchyEnv

    with pytest.raises(ValueError, match="no_such_task_v0"):
        SkillHierarchyEnv("no_such_task_v0")  # what the worker meets, here first for the message
    with pytest.raises(ValueError, match="picklable env factory"):
        EnvProcess(lambda: _reach_env())


def _policy_tensors(run_dir) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(run_dir / "model.zip") as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


_SETTINGS = dict(env_steps=1500, learning_starts=400, eval_freq=500, eval_episodes=1, batch_size=32,
                 max_cycles=50, hidden_size=32, progress=False, eval_process=False, buffer_size=20_000)


def test_training_with_the_env_process_is_deterministic_and_prefetches(tmp_path):
    runs = []
    for name in ("a", "b"):
        config = hier_her.HierHerConfig(out=tmp_path / name, **_SETTINGS)
        assert "Prefetched" in algorithm_class(config).__name__
        summary = hier_her.train(config, primitives=LinearPrimitive())
        runs.append((_policy_tensors(config.run_dir), (config.run_dir / "curve.csv").read_text(),
                     summary["final_eval"]))
    (a, curve_a, final_a), (b, curve_b, final_b) = runs
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert curve_a == curve_b and final_a == final_b
    # The in-process path learns from the same transitions one gradient step apart: other weights.
    plain = hier_her.HierHerConfig(out=tmp_path / "plain", **_SETTINGS, env_process=False)
    assert "Prefetched" not in algorithm_class(plain).__name__
    hier_her.train(plain, primitives=LinearPrimitive())
    c = _policy_tensors(plain.run_dir)
    assert any(not torch.equal(a[k], c[k]) for k in a)


def test_prefetching_overlaps_every_gradient_step_with_an_env_step(tmp_path):
    config = hier_her.HierHerConfig(out=tmp_path, **{**_SETTINGS, "env_steps": 800})
    model = hier_her.sac_her.build_model(config, _monitored(EnvProcess(functools.partial(_reach_env))))
    started = []
    env = env_process_of(model)
    original = env.step_async
    env.step_async = lambda action: (started.append(model.num_timesteps), original(action))
    model.learn(config.trainer_steps)
    env.close()
    # A step is started at every gradient step (from the first one, after the warm-up), each
    # before the step it overlaps is collected.
    assert started == list(range(config.in_trainer_steps("learning_starts") + 1, config.trainer_steps + 1))


def _monitored(env):
    from stable_baselines3.common.monitor import Monitor

    return Monitor(env)


def test_resumed_with_an_action_in_flight_ends_with_the_same_model_bit_for_bit(tmp_path):
    settings = {**_SETTINGS, "env_steps": 1200, "checkpoint_every": 730}
    whole = hier_her.HierHerConfig(out=tmp_path / "whole", **{**settings, "checkpoint_every": 0})
    hier_her.train(whole, primitives=LinearPrimitive())

    cut = hier_her.HierHerConfig(out=tmp_path / "cut", **settings)
    with killed_after_first_checkpoint():
        hier_her.train(cut, primitives=LinearPrimitive())
    state = checkpoints.read_checkpoint(cut.run_dir).state
    assert state["prefetched_action"] is not None  # the step of choice 74 was in flight
    assert len(state["episode"].actions) == 73 % 5
    hier_her.train(checkpoints.resumed_config(hier_her.HierHerConfig(resume=cut.run_dir, progress=False)),
                   primitives=LinearPrimitive())
    a, b = _policy_tensors(whole.run_dir), _policy_tensors(cut.run_dir)
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (whole.run_dir / "curve.csv").read_text() == (cut.run_dir / "curve.csv").read_text()
