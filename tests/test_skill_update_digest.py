"""A fixed-seed run of skill updates is pinned bit for bit, for every objective.

The digests were recorded on 2026-12-15 at 644321d, before the objectives were moved behind one
interface (`primitives.objectives.Objective`), so the refactor is shown to leave every network's
parameters, the optimizer's moments and every logged statistic exactly as they were. torch's CPU
kernels are chosen per instruction set: the pins hold for x86-64 with AVX-512, the machine they
were recorded on (``lscpu | grep -o avx512f``), at torch 2.13.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import torch

from primitives import objectives
from primitives.agent import STAT_NAMES, SkillAgent
from primitives.config import ALGOS, TrainConfig

#: SHA-256 of `update_digest(algo)`: the agent's state dict, Adam's state and the stats of every update.
PINNED_DIGESTS = {
    "metra": "4ed82202ff4f21735c8ec6e1d34c93fdf65f6d16ba23dfa4c4ea181817857d9b",
    "metra_diayn": "66d2f4dfd3e1113140d375a333476e6bbd6d5ef6193266ea6df621dd488d9e35",
    "diayn": "4bf56885faf588692b53300e0d62f8ec276d005a689c4848c56b8d4e1bc4d290",
}


def update_digest(algo: str, *, updates: int = 6) -> str:
    config = TrainConfig(algo=algo, hidden_size=16, skill_hidden_size=16, batch_size=32)
    agent = SkillAgent(config, obs_size=5, action_size=3, skill_input_size=2,
                       generator=torch.Generator().manual_seed(7))
    data = torch.Generator().manual_seed(11)
    rng = np.random.default_rng(11)
    sha = hashlib.sha256()
    for _ in range(updates):
        n = config.batch_size
        batch = (torch.randn(n, 5, generator=data), torch.rand(n, 3, generator=data) * 2 - 1,
                 torch.randn(n, 5, generator=data), torch.randn(n, 2, generator=data),
                 torch.randn(n, 2, generator=data),
                 torch.from_numpy(objectives.sample_skills(rng, n, 2)),
                 (torch.rand(n, 1, generator=data) < 0.2).float())
        stats = agent.update(batch)
        assert stats.shape == (len(STAT_NAMES),)
        sha.update(stats.numpy().tobytes())
    for key, value in sorted(agent.state_dict().items()):
        sha.update(key.encode())
        sha.update(value.detach().numpy().tobytes())
    for state in agent.optimizer.state_dict()["state"].values():
        for key in sorted(state):
            sha.update(state[key].numpy().tobytes())
    return sha.hexdigest()


@pytest.mark.parametrize("algo", ALGOS)
def test_fixed_seed_updates_are_unchanged(algo):
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        assert update_digest(algo) == PINNED_DIGESTS[algo]
    finally:
        torch.set_num_threads(previous)
