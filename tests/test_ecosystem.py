"""The tasks where the ecosystem looks for them: registries, TorchRL's PettingZoo wrapper, docs."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium
import numpy as np
import pettingzoo
import pytest

import coopskill_envs
from coopskill_envs.skill_envs import SKILL_ENVS


def _namespaced(ids) -> set[str]:
    return {env_id for env_id in ids if env_id.startswith(f"{coopskill_envs.NAMESPACE}/")}


def test_pettingzoo_registry_holds_exactly_the_listed_tasks():
    expected = {coopskill_envs.registry_id(name) for name in coopskill_envs.list_envs()}
    assert _namespaced(pettingzoo.parallel_registry) == expected
    assert _namespaced(pettingzoo.aec_registry) == expected


def test_gymnasium_registry_holds_every_hierarchy_and_skill_env():
    import baselines  # registers the hierarchy envs; coopskill_envs alone registers the skill envs

    expected = {baselines.hierarchy_env_id(name) for name in coopskill_envs.list_envs()}
    expected |= set(SKILL_ENVS)
    assert _namespaced(gymnasium.registry) == expected


def test_made_from_the_registries(env_module):
    name = env_module.__name__.rpartition(".")[2]
    env_id = coopskill_envs.registry_id(name)
    parallel = pettingzoo.make("parallel", env_id, max_cycles=7)
    assert type(parallel) is type(env_module.parallel_env())
    assert parallel.max_cycles == 7
    aec = pettingzoo.make("aec", env_id)
    aec.reset(seed=0)
    assert aec.agent_selection == parallel.possible_agents[0]
    parallel.close()
    aec.close()


@pytest.mark.parametrize("env_id", sorted(SKILL_ENVS))
def test_skill_envs_are_made_from_gymnasium(env_id):
    env = gymnasium.make(env_id)
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    env.close()


def test_torchrl_pettingzoo_wrapper(env_module):
    # The torchrl extra is part of the test profile of scripts/bootstrap.sh: not a skip.
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    task = env_module.parallel_env(max_cycles=10)
    env = PettingZooWrapper(env=task, use_mask=False, categorical_actions=False, seed=0)
    # TorchRL groups agents by name prefix ("ant_0", "ant_1" -> "ant"): one group, one shared batch.
    [(group, agents)] = env.group_map.items()
    assert agents == task.possible_agents
    check_env_specs(env, seed=0)
    rollout = env.rollout(5)
    observation = rollout[group, "observation"]
    assert tuple(observation.shape) == (5, len(agents), *task.observation_space(agents[0]).shape)
    assert np.isfinite(observation.numpy()).all()
    env.close()


def test_docs_index_shows_every_env_with_its_picture():
    docs = Path(__file__).resolve().parent.parent / "docs"
    index = (docs / "index.md").read_text()
    images = re.findall(r"!\[([^\]]*)\]\(([^)]+)\)", index)
    for _, image in images:
        assert (docs / image).is_file(), f"docs/index.md: missing {image}"
    assert {alt for alt, _ in images} >= set(coopskill_envs.list_envs())
