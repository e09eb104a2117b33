"""Small helpers used by several test modules."""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import re
import sys
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from coopskill_envs.cross_cpu import seeded_rollout


def move_robots_to(env, positions) -> None:
    """Put each robot's base x-y at ``positions`` (agent order), as if it had walked there.

    A reset cannot start an episode solved (goals on the start are refused), so the tests of what
    success does put the team on the goals this way.
    """
    for robot, xy in zip(env.robots, positions):
        env.data.qpos[robot.qpos_index[:2]] = xy
    mujoco.mj_forward(env.model, env.data)
    env._measure()  # what success and the infos read


def info_fingerprint(info: dict[str, Any]) -> list:
    """A comparable, bitwise-faithful form of one agent's info dict."""
    items = []
    for key in sorted(info):
        value = info[key]
        if isinstance(value, np.ndarray):
            items.append((key, value.dtype.str, value.shape, value.tobytes()))
        else:
            items.append((key, repr(value)))
    return items


def steps_digest(env, results) -> str:
    """SHA-256 of the observations, rewards, flags and infos of ``results`` (``step``'s returns)."""
    digest = hashlib.sha256()
    for observations, rewards, terminations, truncations, infos in results:
        for agent in env.possible_agents:
            digest.update(observations[agent].tobytes())
            digest.update(np.float64(rewards[agent]).tobytes())
            digest.update(bytes([terminations[agent], truncations[agent]]))
            digest.update(repr(info_fingerprint(infos[agent])).encode())
    return digest.hexdigest()


def rollout_digest(env_module, *, seed: int, steps: int, env_kwargs: dict | None = None) -> str:
    """SHA-256 of the observations, rewards, flags and infos of a seeded random rollout."""
    env = env_module.parallel_env(**(env_kwargs or {}))
    digest = steps_digest(env, seeded_rollout(env, seed=seed, steps=steps))
    env.close()
    return digest


class LinearPrimitive:
    """A stand-in skill primitive: ``tanh(W [obs, z])`` with fixed seeded weights.

    It has the attributes of `primitives.SkillPolicy` so the hierarchy can be tested without
    trained weights; ``gain`` on the skill part makes different skills act differently.
    """

    def __init__(self, *, robot: str = "ant", obs_size: int = 27, action_size: int = 8,
                 skill_dim: int = 2, seed: int = 0) -> None:
        self.robot, self.obs_size, self.action_size, self.skill_dim = robot, obs_size, action_size, skill_dim
        rng = np.random.default_rng(seed)
        self.weights = rng.normal(0, 0.3, (obs_size + skill_dim, action_size))
        self.weights[obs_size:] *= 5.0

    def __call__(self, observation, z):
        obs = np.atleast_2d(observation)
        skill = np.broadcast_to(np.atleast_2d(z), (obs.shape[0], self.skill_dim))
        action = np.tanh(np.concatenate((obs, skill), axis=1) @ self.weights).astype(np.float32)
        return action[0] if np.ndim(observation) == 1 else action


def command_module(command: str, monkeypatch):
    """The module of ``command``: imported by name, or loaded from its script's path."""
    if not command.endswith(".py"):
        return importlib.import_module(command)
    path = Path(__file__).resolve().parent.parent / command
    name = "command_" + re.sub(r"\W", "_", command[:-3])
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)  # tyro reads the config's hints from its module
    monkeypatch.syspath_prepend(str(path.parent))
    spec.loader.exec_module(module)
    return module


class Interrupted(Exception):
    """Stands for a kill right after a training's first checkpoint was written."""


@contextlib.contextmanager
def killed_after_first_checkpoint():
    """The block's training stops right after its first checkpoint is written, as if killed."""
    import pytest

    from baselines.run import checkpoints

    original = checkpoints.Checkpointer.save

    def save_then_stop(self):
        original(self)
        raise Interrupted

    checkpoints.Checkpointer.save = save_then_stop
    try:
        with pytest.raises(Interrupted):
            yield
    finally:
        checkpoints.Checkpointer.save = original
