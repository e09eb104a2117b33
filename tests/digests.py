"""The digests that ``tests/data/pins.json`` pins, each by a case name.

* ``rollouts``: a task's seeded random-action rollout (:func:`helpers.rollout_digest`), and
  ``"<task> push"`` for a bar task's scripted pair push (`coopskill_envs.cross_cpu.pair_push`),
  which moves its object;
* ``skill_envs``: a skill env's seeded rollout, ``"<env id>"`` or ``"<env id> key=value ..."``;
* ``skill_updates``: six skill updates of each objective on a fixed batch stream (``metra``,
  ``metra_diayn``, ``diayn``), and two epochs of the whole skill trainer (``trainer``).
"""

from __future__ import annotations

import hashlib
import struct
import tempfile
from pathlib import Path

import gymnasium
import numpy as np
from helpers import info_fingerprint, rollout_digest, steps_digest

#: Every recorded rollout runs from this seed, for this many steps.
SEED = 2026
ROLLOUT_STEPS = 600
SKILL_ENV_STEPS = 200
#: The skill-update cases that run the whole trainer rather than a batch stream.
TRAINER_CASE = "trainer"


def task_rollout_digest(case: str) -> str:
    """The pinned rollout digest of a rollout case: a task's seeded random rollout (also of a
    retired version, from its kept class), or ``"<task> push"``, its scripted pair push
    (`coopskill_envs.cross_cpu.pair_push`, ``PUSH_STEPS`` steps)."""
    from coopskill_envs.cross_cpu import case_results, case_steps, make_task, parse_case

    task, push = parse_case(case)
    if not push:
        from types import SimpleNamespace

        return rollout_digest(SimpleNamespace(parallel_env=lambda: make_task(task)), seed=SEED,
                              steps=ROLLOUT_STEPS)
    env = make_task(task)
    try:
        return steps_digest(env, case_results(env, case, steps=case_steps(case), seed=SEED))
    finally:
        env.close()


def skill_env_case(env_id: str, kwargs: dict) -> str:
    """The case name of a skill env with its arguments: ``"id"`` or ``"id key=value ..."``."""
    return " ".join([env_id, *(f"{key}={value}" for key, value in sorted(kwargs.items()))])


def parse_skill_env_case(case: str) -> tuple[str, dict[str, str]]:
    env_id, *pairs = case.split()
    return env_id, dict(pair.split("=", 1) for pair in pairs)


def skill_rollout_digest(env_id: str, kwargs: dict, *, seed: int = SEED, steps: int = SKILL_ENV_STEPS) -> str:
    """SHA-256 of the reset and step results of a seeded uniform-random-action rollout."""
    import coopskill_envs  # noqa: F401  (registers the skill envs)

    env = gymnasium.make(env_id, **kwargs).unwrapped
    rng = np.random.default_rng(seed)
    digest = hashlib.sha256()
    observation, info = env.reset(seed=seed)
    digest.update(observation.tobytes())
    digest.update(repr(info_fingerprint(info)).encode())
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high).astype(env.action_space.dtype)
        observation, reward, terminated, truncated, info = env.step(action)
        digest.update(observation.tobytes())
        digest.update(np.float64(reward).tobytes())
        digest.update(bytes([terminated, truncated]))
        digest.update(repr(info_fingerprint(info)).encode())
    env.close()
    return digest.hexdigest()


def skill_env_case_digest(case: str) -> str:
    env_id, kwargs = parse_skill_env_case(case)
    return skill_rollout_digest(env_id, kwargs)


def update_digest(algo: str, *, updates: int = 6) -> str:
    """SHA-256 of `primitives.cross_cpu.update_stream`: every update's named stats, the weights,
    Adam's moments."""
    from primitives.agent import STAT_NAMES
    from primitives.cross_cpu import update_stream

    agent, stats = update_stream(algo, updates=updates)
    sha = hashlib.sha256()
    for row in stats:
        # By name, so the digest does not depend on the order STAT_NAMES lists them in.
        for name, value in sorted(zip(STAT_NAMES, row.tolist())):
            sha.update(name.encode() + struct.pack("<d", value))
    for key, value in sorted(agent.state_dict().items()):
        sha.update(key.encode())
        sha.update(value.detach().numpy().tobytes())
    for state in agent.optimizer.state_dict()["state"].values():
        for key in sorted(state):
            sha.update(state[key].numpy().tobytes())
    return sha.hexdigest()


def trainer_state(run_dir) -> dict:
    """The agent's state dict after two epochs of the whole skill trainer (ant skill env, replay)."""
    from primitives.config import TrainConfig
    from primitives.train import Trainer

    config = TrainConfig(algo="metra_diayn", num_envs=2, max_cycles=16, epochs=2,
                         updates_per_epoch=4, batch_size=16, hidden_size=16, skill_hidden_size=16,
                         buffer_size=500, checkpoint_every=64, eval_freq=0)
    trainer = Trainer(config, run_dir=run_dir)
    trainer.run(progress=False)
    return trainer.agent.state_dict()


def trainer_digest(run_dir) -> str:
    sha = hashlib.sha256()
    for key, value in sorted(trainer_state(run_dir).items()):
        sha.update(key.encode())
        sha.update(value.detach().numpy().tobytes())
    return sha.hexdigest()


def skill_update_case_digest(case: str) -> str:
    """The digest of a ``skill_updates`` case, computed on one torch thread as the tests do."""
    import torch

    previous = torch.get_num_threads()
    if case != TRAINER_CASE:
        torch.set_num_threads(1)
    try:
        if case == TRAINER_CASE:
            with tempfile.TemporaryDirectory() as folder:
                return trainer_digest(Path(folder) / "run")
        return update_digest(case)
    finally:
        torch.set_num_threads(previous)
