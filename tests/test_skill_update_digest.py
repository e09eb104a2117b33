"""A fixed-seed run of skill updates is pinned bit for bit, for every objective.

The digests were recorded on 2026-12-15 on the code of 644321d, before the objectives were moved behind one
interface (`primitives.objectives.Objective`), so the refactor is shown to leave every network's
parameters, the optimizer's moments and every logged statistic exactly as they were. torch's CPU
kernels are chosen per instruction set: the pins hold for x86-64 with AVX-512, the machine they
were recorded on (``lscpu | grep -o avx512f``), at torch 2.13.
"""

from __future__ import annotations

import hashlib
import struct

import numpy as np
import pytest
import torch

from primitives import objectives
from primitives.agent import STAT_NAMES, SkillAgent
from primitives.config import ALGOS, TrainConfig
from primitives.train import Trainer

#: SHA-256 of `trainer_digest`: the agent's state dict after two epochs of a tiny run.
PINNED_TRAINER_DIGEST = "639f984135b76343ff560490ad34415ddb8d27e541ad71b9479e6b2147c48580"
#: SHA-256 of `update_digest(algo)`: the agent's state dict, Adam's state, every update's named stats.
PINNED_DIGESTS = {
    "metra": "3a890999b2e66ca0bfd2661dc054885cb4ece6a4c83aca71d973577cc188c6a3",
    "metra_diayn": "f0faf8eb9d01c3144eb6d342c0f5d133e9b0a0efdba6d27aff629b3a87a2f18b",
    "diayn": "b24dc9e17f0cd3f3f2e9a0f18070e240ac727274cd1b33be5ba012dc11993899",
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
        # By name, so the digest does not depend on the order STAT_NAMES lists them in.
        for name, value in sorted(zip(STAT_NAMES, stats.tolist())):
            sha.update(name.encode() + struct.pack("<d", value))
    for key, value in sorted(agent.state_dict().items()):
        sha.update(key.encode())
        sha.update(value.detach().numpy().tobytes())
    for state in agent.optimizer.state_dict()["state"].values():
        for key in sorted(state):
            sha.update(state[key].numpy().tobytes())
    return sha.hexdigest()


def trainer_digest(run_dir) -> str:
    """Two epochs of the whole trainer (rollouts in the ant's skill env, replay, updates)."""
    config = TrainConfig(algo="metra_diayn", num_envs=2, episode_length=16, epochs=2,
                         updates_per_epoch=4, batch_size=16, hidden_size=16, skill_hidden_size=16,
                         buffer_size=500, checkpoint_every=2, eval_every=0, run_dir=str(run_dir))
    trainer = Trainer(config)
    trainer.run(progress=False)
    sha = hashlib.sha256()
    for key, value in sorted(trainer.agent.state_dict().items()):
        sha.update(key.encode())
        sha.update(value.detach().numpy().tobytes())
    return sha.hexdigest()


@pytest.mark.parametrize("algo", ALGOS)
def test_fixed_seed_updates_are_unchanged(algo):
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        assert update_digest(algo) == PINNED_DIGESTS[algo]
    finally:
        torch.set_num_threads(previous)


def test_a_fixed_seed_training_run_is_unchanged(tmp_path):
    assert trainer_digest(tmp_path / "run") == PINNED_TRAINER_DIGEST
