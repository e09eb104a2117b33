"""The cross-CPU check of the skill updates: six fixed-seed updates of each objective, compared
within a tolerance (``tests/test_skill_update_tolerance.py``, ``scripts/cross_cpu_tolerance.py
measure-updates``); the rollouts' counterpart is `coopskill_envs.cross_cpu`."""

from __future__ import annotations

import numpy as np

#: Largest ``|a - b| / (1 + |b|)`` of any logged stat or parameter after the skill updates of
#: :func:`update_arrays` (measured: 6.8e-7 on torch's unvectorised kernels, 1.9e-5 and more
#: with a learning rate 1 % higher).
UPDATE_RTOL = 4e-6


def update_stream(algo: str, *, updates: int = 6, **config_overrides):
    """A fixed-seed agent and the stats, state and optimiser state after ``updates`` updates.

    Returns ``(agent, stats)``: ``stats`` is ``(updates, len(STAT_NAMES))``. fp32 throughout
    (``TrainConfig.bf16`` is off by default), one torch thread for the caller to set;
    ``config_overrides`` change the `TrainConfig` (the tolerance test's perturbations).
    """
    import torch

    from primitives import objectives
    from primitives.agent import STAT_NAMES, SkillAgent
    from primitives.config import TrainConfig

    config = TrainConfig(algo=algo, hidden_size=16, skill_hidden_size=16, batch_size=32, **config_overrides)
    agent = SkillAgent(config, obs_size=5, action_size=3, skill_input_size=2,
                       generator=torch.Generator().manual_seed(7))
    data = torch.Generator().manual_seed(11)
    rng = np.random.default_rng(11)
    stats = []
    for _ in range(updates):
        n = config.batch_size
        batch = (torch.randn(n, 5, generator=data), torch.rand(n, 3, generator=data) * 2 - 1,
                 torch.randn(n, 5, generator=data), torch.randn(n, 2, generator=data),
                 torch.randn(n, 2, generator=data),
                 torch.from_numpy(objectives.sample_skills(rng, n, 2)),
                 (torch.rand(n, 1, generator=data) < 0.2).float())
        step = agent.update(batch)
        assert step.shape == (len(STAT_NAMES),)
        stats.append(step.tolist())
    return agent, np.asarray(stats, dtype=np.float64)


def update_arrays(algo: str, *, updates: int = 6, **config_overrides) -> dict[str, np.ndarray]:
    """:func:`update_stream` as arrays: ``stats`` per update, and every parameter after the last."""
    agent, stats = update_stream(algo, updates=updates, **config_overrides)
    arrays = {"stats": stats}
    for key, value in sorted(agent.state_dict().items()):
        arrays[f"param/{key}"] = value.detach().numpy().astype(np.float64)
    return arrays


def update_deviation(actual: dict[str, np.ndarray], reference: dict[str, np.ndarray]) -> float:
    """The largest ``|a - b| / (1 + |b|)`` over the stats and parameters of two update runs."""
    if set(actual) != set(reference):
        raise ValueError(f"arrays {sorted(set(actual) ^ set(reference))} are in one run only")
    gaps = []
    for key, value in reference.items():
        if actual[key].shape != value.shape:
            raise ValueError(f"{key}: shape {actual[key].shape}, the reference has {value.shape}")
        gaps.append(np.max(np.abs(actual[key] - value) / (1.0 + np.abs(value))))
    return float(max(gaps))
