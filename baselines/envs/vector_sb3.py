"""`BatchedParallelEnv` as a Stable-Baselines3 `VecEnv`: one shared policy over copies x agents.

    from stable_baselines3 import PPO
    from baselines.envs.vector_sb3 import BatchedVecEnv

    venv = BatchedVecEnv("two_ant_reach_v0", num_copies=8, num_threads=2)
    PPO("MlpPolicy", venv).learn(10_000)

Needs the ``train`` extra (Stable-Baselines3). Sub-env ``k`` is agent ``k % num_agents`` of copy
``k // num_agents``: the layout SuperSuit's ``concat_vec_envs_v1(pettingzoo_env_to_vec_env_v1(env),
num_copies)`` gives, so the two are interchangeable under a parameter-shared policy. Rewards,
``dones`` and infos follow SB3's conventions (``terminal_observation``, ``TimeLimit.truncated``);
``seed(s)`` seeds copy ``c`` with ``s + c * num_agents``, the seed SB3 gives its first sub-env;
``set_options`` applies sub-env 0's options to every copy (the batch resets all copies at once).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from coopskill_envs.core.multi_robot_env import MultiRobotEnv
from coopskill_envs.vector import BatchedParallelEnv


class BatchedVecEnv(VecEnv):
    """An SB3 `VecEnv` of ``num_copies * num_agents`` sub-envs over a `BatchedParallelEnv`.

    Args:
        task: a task name from `coopskill_envs.list_envs`, or a callable returning a fresh task.
        num_copies: number of copies of the task.
        num_threads: threads that step the copies.
        **env_kwargs: keyword arguments of the task, when ``task`` is a name.
    """

    def __init__(
        self, task: str | Callable[[], MultiRobotEnv], num_copies: int, *, num_threads: int = 1,
        **env_kwargs: Any,
    ) -> None:
        self.batch = BatchedParallelEnv(task, num_copies, num_threads=num_threads, **env_kwargs)
        self._actions: np.ndarray | None = None
        super().__init__(
            num_copies * self.batch.num_agents,
            self.batch.single_observation_space,
            self.batch.single_action_space,
        )

    def reset(self) -> np.ndarray:
        agents = self.batch.num_agents
        seeds = self._seeds[::agents]
        if all(seed is None for seed in seeds):
            seeds = None
        options = self._options[0] or None
        observations, infos = self.batch.reset(seed=seeds, options=options)
        self.reset_infos = self._flat_infos(infos)
        self._reset_seeds()
        self._reset_options()
        return observations.reshape(self.num_envs, -1)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.batch.action_shape)

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, terminations, truncations, infos = self.batch.step(self._actions)
        self._actions = None
        flat = self._flat_infos(infos)
        dones = (terminations | truncations).ravel()
        for info, terminated, truncated in zip(flat, terminations.ravel(), truncations.ravel()):
            info["TimeLimit.truncated"] = bool(truncated and not terminated)
        return (
            observations.reshape(self.num_envs, -1),
            rewards.ravel().astype(np.float32),
            dones,
            flat,
        )

    def close(self) -> None:
        self.batch.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self._copy(k), attr_name) for k in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for copy in self._copies(indices):
            setattr(copy, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call the method once per copy; every agent index of that copy gets its result."""
        results = {
            id(copy): getattr(copy, method_name)(*method_args, **method_kwargs)
            for copy in self._copies(indices)
        }
        return [results[id(self._copy(k))] for k in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    # ------------------------------------------------------------------------------------------
    def _copy(self, index: int) -> MultiRobotEnv:
        if not 0 <= index < self.num_envs:
            raise ValueError(f"sub-env index must be in [0, {self.num_envs}), got {index}")
        return self.batch.envs[index // self.batch.num_agents]

    def _copies(self, indices: VecEnvIndices) -> list[MultiRobotEnv]:
        """The distinct copies behind ``indices``, in order."""
        seen: dict[int, MultiRobotEnv] = {}
        for k in self._get_indices(indices):
            copy = self._copy(k)
            seen.setdefault(id(copy), copy)
        return list(seen.values())

    def _flat_infos(self, infos: Sequence[dict[str, dict[str, Any]]]) -> list[dict[str, Any]]:
        agents = self.batch.possible_agents
        return [copy_infos[agent] for copy_infos in infos for agent in agents]
