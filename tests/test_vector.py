"""Batched stepping: the threaded copies are bit for bit the sequential ones, and SB3 can use them."""

from __future__ import annotations

import numpy as np
import pytest

from coopskill_envs import two_ant_reach_v0
from coopskill_envs.core.errors import ActionError, ResetError, ResetOptionError, ResetTypeError
from coopskill_envs.vector import BatchedParallelEnv

COPIES = 4
#: Short episodes, so that every copy is reset automatically during the test.
MAX_CYCLES = 15
STEPS = 40


def _batched_actions(batch: BatchedParallelEnv, steps: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (steps, *batch.action_shape)).astype(np.float32)


def _sequential_reference(env_module, actions: np.ndarray, seed: int) -> list[tuple]:
    """The copies stepped one after another with env.step, reset the way autoreset does."""
    envs = [env_module.parallel_env(max_cycles=MAX_CYCLES) for _ in range(COPIES)]
    agents = envs[0].possible_agents
    for c, env in enumerate(envs):
        env.reset(seed=seed + c)
    records = []
    for step_actions in actions:
        rows = []
        for env, copy_actions in zip(envs, step_actions):
            obs, rewards, terminations, truncations, _ = env.step(dict(zip(agents, copy_actions)))
            terminal = None
            if not env.agents:
                terminal = np.stack([obs[a] for a in agents])
                obs, _ = env.reset()
            rows.append((np.stack([obs[a] for a in agents]), [rewards[a] for a in agents],
                         [terminations[a] for a in agents], [truncations[a] for a in agents], terminal))
        records.append(rows)
    for env in envs:
        env.close()
    return records


@pytest.mark.parametrize("num_threads", [1, 2])
def test_batched_equals_sequential_bitwise(env_module, num_threads):
    name = env_module.__name__.rpartition(".")[2]
    with BatchedParallelEnv(name, COPIES, num_threads=num_threads, max_cycles=MAX_CYCLES) as batch:
        actions = _batched_actions(batch, STEPS, seed=3)
        reference = _sequential_reference(env_module, actions, seed=7)
        observations, _ = batch.reset(seed=7)
        assert observations.shape == batch.observation_shape
        resets = 0
        for t, step_actions in enumerate(actions):
            observations, rewards, terminations, truncations, infos = batch.step(step_actions)
            for c, (obs, rew, term, trunc, terminal) in enumerate(reference[t]):
                assert observations[c].tobytes() == obs.tobytes(), f"step {t}, copy {c}"
                assert rewards[c].tolist() == rew and terminations[c].tolist() == term
                assert truncations[c].tolist() == trunc
                agent_infos = [infos[c][a] for a in batch.possible_agents]
                if terminal is None:
                    assert all("terminal_observation" not in info for info in agent_infos)
                else:
                    resets += 1
                    stacked = np.stack([info["terminal_observation"] for info in agent_infos])
                    assert stacked.tobytes() == terminal.tobytes()
        assert resets >= COPIES, "every copy should have been reset automatically"


def test_bad_batched_actions_raise_and_leave_every_copy_unchanged(env_module):
    name = env_module.__name__.rpartition(".")[2]
    with BatchedParallelEnv(name, COPIES, num_threads=2) as batch:
        batch.reset(seed=0)
        before = [env.state() for env in batch.envs]
        wrong = (COPIES, batch.num_agents, batch.action_shape[-1] + 1)
        with pytest.raises(ActionError, match=rf"shape \({wrong[0]}, {wrong[1]}, {wrong[2]}\), expected"):
            batch.step(np.zeros(wrong))
        bad = np.zeros(batch.action_shape)
        bad[2, 1, 0] = np.nan
        with pytest.raises(ActionError, match="copy 2, agent"):
            batch.step(bad)
        with pytest.raises(ActionError, match="dtype"):
            batch.step(np.zeros(batch.action_shape, dtype=np.complex128))
        for env, state in zip(batch.envs, before):
            assert env.state().tobytes() == state.tobytes()


def test_batched_arguments_are_checked():
    with pytest.raises(ValueError, match="num_copies must be a positive integer"):
        BatchedParallelEnv("two_ant_reach_v0", 0)
    with pytest.raises(ValueError, match="num_threads must be a positive integer"):
        BatchedParallelEnv("two_ant_reach_v0", 2, num_threads=0)
    with pytest.raises(ValueError, match=r"task must be one of \[.*\], got"):
        BatchedParallelEnv("three_ant_dance_v0", 2)
    batch = BatchedParallelEnv("two_ant_reach_v0", 2, autoreset=False, max_cycles=1)
    with pytest.raises(RuntimeError, match="before reset"):
        batch.step(np.zeros(batch.action_shape))
    with pytest.raises(ValueError, match="2 seeds, got 3"):
        batch.reset(seed=[1, 2, 3])
    batch.reset(seed=[1, 2])
    batch.step(np.zeros(batch.action_shape))
    with pytest.raises(RuntimeError, match="autoreset is off"):
        batch.step(np.zeros(batch.action_shape))
    batch.close()


def test_sb3_vec_env_over_copies_and_agents():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv

    from baselines.envs.vector_sb3 import BatchedVecEnv

    venv = BatchedVecEnv("two_ant_reach_v0", 3, num_threads=2, max_cycles=10)
    assert isinstance(venv, VecEnv) and venv.num_envs == 6
    venv.seed(5)
    observations = venv.reset()
    assert observations.shape == (6, 35)
    # Sub-env k is agent k % 2 of copy k // 2, seeded like SB3's first sub-env of that copy.
    expected, _ = two_ant_reach_v0.parallel_env(max_cycles=10).reset(seed=5 + 2)
    assert observations[3].tobytes() == expected["ant_1"].tobytes()
    assert venv.get_attr("max_cycles") == [10] * 6
    assert len(venv.env_method("state")) == 6
    for _ in range(10):
        _, _, dones, infos = venv.step(np.zeros((6, 8), np.float32))
    assert dones.all() and all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["terminal_observation"].shape == (35,) for info in infos)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=48, n_epochs=1, device="cpu", seed=0)
    model.learn(96)
    venv.close()


@pytest.mark.parametrize(("seed", "options", "error"), [
    (0, {"goals": [[np.nan, 0.0], [3.0, 3.0]]}, ResetOptionError),
    (0, "goals", ResetTypeError),
    ([0, 1, -2, 3], None, ResetError),
    (True, None, ResetTypeError),
    ("0123", None, ResetTypeError),
])
def test_refused_batched_reset_leaves_every_copy_unchanged(seed, options, error):
    with BatchedParallelEnv("two_ant_reach_v0", COPIES, num_threads=2) as batch:
        batch.reset(seed=0)
        batch.step(np.zeros(batch.action_shape))
        before = [(env.state().tobytes(), env._cycle, repr(env.np_random.bit_generator.state))
                  for env in batch.envs]
        with pytest.raises(error):
            batch.reset(seed=seed, options=options)
        assert [(env.state().tobytes(), env._cycle, repr(env.np_random.bit_generator.state))
                for env in batch.envs] == before
