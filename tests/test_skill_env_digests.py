"""Every skill env's seeded rollout is pinned bit for bit.

Recorded on 2026-12-15 at f0b1a86, before the skill envs moved onto the `MultiRobotEnv` loop
(issue 16), so that the move is shown to leave their dynamics, observations, skill inputs and
infos exactly as they were.
"""

from __future__ import annotations

import hashlib

import gymnasium
import numpy as np
import pytest
from helpers import info_fingerprint

import coopskill_envs  # noqa: F401  (registers the skill envs)
from coopskill_envs.skill_envs import SKILL_ENVS

#: SHA-256 of `skill_rollout_digest(env_id, kwargs, seed=2026, steps=200)`.
PINNED_DIGESTS = {
    ("coopskill/AntSkill-v0", ()): "1c7aad3fbe280df125dcdeff06f2db675103cc5bef2a87c796b403faa795c92d",
    ("coopskill/AntSkill-v0", (("skill_input", "full"),)):
        "e1ca2ca952ec384ce0c56f0b2735af5d925e87ca984995b49a8da55f6a9b8f8a",
    ("coopskill/ArmSkill-v0", ()): "411c5ef69027636d88b5b04db655978298567e52aff3a8633c3ac4c4139b0b33",
    ("coopskill/ArmSkill-v0", (("skill_input", "objects"),)):
        "27446536b250162ceacf41f84d0a3bbad2c9a135a3ced4d8fda25c3605e942d5",
}


def skill_rollout_digest(env_id: str, kwargs: dict, *, seed: int, steps: int) -> str:
    """SHA-256 of the reset and step results of a seeded uniform-random-action rollout."""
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


@pytest.mark.parametrize(("env_id", "kwargs"), sorted(PINNED_DIGESTS))
def test_seeded_skill_rollout_is_unchanged(env_id, kwargs):
    digest = skill_rollout_digest(env_id, dict(kwargs), seed=2026, steps=200)
    assert digest == PINNED_DIGESTS[(env_id, kwargs)]


def test_every_skill_env_is_pinned():
    assert set(SKILL_ENVS) <= {env_id for env_id, _ in PINNED_DIGESTS}
