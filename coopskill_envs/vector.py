"""Batched stepping: many copies of one task in one process, stacked arrays in and out.

    from coopskill_envs.vector import BatchedParallelEnv

    with BatchedParallelEnv("two_ant_reach_v0", num_copies=16, num_threads=2) as batch:
        observations, infos = batch.reset(seed=0)             # (16, 2, 35)
        actions = np.zeros((16, 2, 8), np.float32)            # (copies, agents, action size)
        observations, rewards, terminations, truncations, infos = batch.step(actions)

Each copy is an ordinary task instance with its own `MjData`. A step runs the three phases of
`MultiRobotEnv.step` for every copy (its stepping protocol: ``begin_step``, ``step_physics``,
``end_step``); the copies are split into ``num_threads`` contiguous chunks, one per thread (the
calling thread takes the first). MuJoCo releases the GIL in `mj_step`, so while one thread
integrates its copy, another runs the Python part (validation, observations, infos) of the next:
the Python work of one chunk overlaps the physics of the other. The copies share nothing, so the
results are bit for bit those of stepping the copies one after another with ``env.step``
(``tests/test_vector.py`` checks it); ``num_threads=1`` is exactly that sequential loop.

Why not `mujoco.rollout`: it integrates states, but every step of a task also reads the `MjData`
it leaves (contacts, warnings, site positions) in Python, so each step would copy the state back
into the task's own `MjData` and call `mj_forward` again; a thread pool over the tasks' own
`MjData` needs neither.

Episodes end per copy: with ``autoreset=True`` (the default) a copy whose episode ended is reset
in the same step, the returned observation row is the new episode's first, and each agent's info
of that copy holds ``"terminal_observation"`` (the last observation of the finished episode), as
in Stable-Baselines3's vector envs. `baselines.envs.vector_sb3.BatchedVecEnv` is this class as an
SB3 `VecEnv` over copies x agents (parameter sharing).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

import coopskill_envs
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.errors import ActionError, ResetError, ResetTypeError
from coopskill_envs.core.multi_robot_env import MultiRobotEnv
from coopskill_envs.core.reset_checks import check_options, check_seed, describe

StepResult = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[dict[str, dict[str, Any]]]]


class BatchedParallelEnv:
    """``num_copies`` copies of a task, stepped together with ``num_threads`` threads.

    Arrays are indexed ``[copy, agent, ...]``, agents in ``possible_agents`` order.

    Args:
        task: a task name from `coopskill_envs.list_envs`, or a callable returning a fresh
            `MultiRobotEnv` (called ``num_copies`` times).
        num_copies: number of independent copies.
        num_threads: threads that step the copies (1: a plain loop in the calling thread).
        autoreset: reset a copy in the step at which its episode ends (see the module docstring);
            without it, stepping a finished copy raises until :meth:`reset`.
        **env_kwargs: keyword arguments of the task (``max_cycles``, ...), when ``task`` is a name.
    """

    def __init__(
        self,
        task: str | Callable[[], MultiRobotEnv],
        num_copies: int,
        *,
        num_threads: int = 1,
        autoreset: bool = True,
        **env_kwargs: Any,
    ) -> None:
        check_positive_int("num_copies", num_copies)
        check_positive_int("num_threads", num_threads)
        if callable(task):
            if env_kwargs:
                raise ValueError(
                    f"env_kwargs {sorted(env_kwargs)} are only used with a task name, got a callable"
                )
            make = task
        else:
            module = coopskill_envs.load_env_module(task)
            make = lambda: module.parallel_env(**env_kwargs)  # noqa: E731
        self.envs: list[MultiRobotEnv] = [make() for _ in range(num_copies)]
        first = self.envs[0]
        for env in self.envs:
            if not isinstance(env, MultiRobotEnv):
                raise ValueError(f"copies must be MultiRobotEnv instances, got {type(env).__name__}")
            if type(env).step is not MultiRobotEnv.step:
                raise ValueError(
                    f"{type(env).__name__} overrides step(); batched stepping needs the three phases "
                    "of MultiRobotEnv.step"
                )
        self.possible_agents = list(first.possible_agents)
        spaces = [first.observation_space(agent) for agent in self.possible_agents]
        if any(space.shape != spaces[0].shape for space in spaces):
            raise ValueError(
                "batched stepping stacks the agents' observations, so they must share one shape; got "
                + ", ".join(f"{a}: {s.shape}" for a, s in zip(self.possible_agents, spaces))
            )
        self.single_observation_space = spaces[0]
        self.single_action_space = first.action_space(self.possible_agents[0])
        self.num_copies = int(num_copies)
        self.num_agents = len(self.possible_agents)
        self.num_threads = min(int(num_threads), self.num_copies)
        self.autoreset = bool(autoreset)
        self.observation_shape = (self.num_copies, self.num_agents, *self.single_observation_space.shape)
        self.action_shape = (self.num_copies, self.num_agents, *self.single_action_space.shape)
        self._chunks = [
            range(int(chunk[0]), int(chunk[-1]) + 1)
            for chunk in np.array_split(np.arange(self.num_copies), self.num_threads)
        ]
        # The calling thread steps the first chunk itself, so the pool needs one thread fewer.
        self._pool = ThreadPoolExecutor(self.num_threads - 1) if self.num_threads > 1 else None
        self._needs_reset = True

    # ------------------------------------------------------------------------------------------
    def reset(
        self,
        seed: int | Sequence[int | None] | None = None,
        options: Mapping[str, Any] | None = None,
    ) -> tuple[np.ndarray, list[dict[str, dict[str, Any]]]]:
        """Reset every copy; an int ``seed`` gives copy ``c`` the seed ``seed + c``.

        Returns:
            observations ``(num_copies, num_agents, obs_size)`` and one info dict per copy.
        """
        seeds = self._copy_seeds(seed)
        # Every copy checks the options before any copy resets, so a refused batch reset leaves
        # all copies in their episodes (each copy's own reset checks them again; it costs little).
        options = check_options(options, self.envs[0].reset_option_keys)
        for env in self.envs:
            env._parse_options(options)
        observations = np.empty(self.observation_shape)
        infos: list[dict[str, dict[str, Any]]] = [{} for _ in range(self.num_copies)]

        def reset_chunk(copies: range) -> None:
            for c in copies:
                obs, infos[c] = self.envs[c].reset(seed=seeds[c], options=options)
                for i, agent in enumerate(self.possible_agents):
                    observations[c, i] = obs[agent]

        self._run(reset_chunk)
        self._needs_reset = False
        return observations, infos

    def step(self, actions: np.ndarray) -> StepResult:
        """Step every copy once with ``actions[copy, agent]``.

        Every action is checked before any copy is stepped, so a bad batch leaves all copies as
        they were.

        Returns:
            ``observations`` ``(num_copies, num_agents, obs_size)``; ``rewards``, ``terminations``
            and ``truncations`` ``(num_copies, num_agents)``; one info dict per copy, keyed by
            agent.
        """
        if self._needs_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
        actions = self._check_actions(actions)
        if not self.autoreset:
            finished = [c for c, env in enumerate(self.envs) if not env.agents]
            if finished:
                raise RuntimeError(
                    f"copies {finished} have finished their episodes and autoreset is off; "
                    "call reset() first"
                )
        agents = self.possible_agents
        observations = np.empty(self.observation_shape)
        rewards = np.empty((self.num_copies, self.num_agents))
        terminations = np.empty((self.num_copies, self.num_agents), dtype=bool)
        truncations = np.empty((self.num_copies, self.num_agents), dtype=bool)
        infos: list[dict[str, dict[str, Any]]] = [{} for _ in range(self.num_copies)]

        def step_chunk(copies: range) -> None:
            for c in copies:
                env = self.envs[c]
                env.begin_step(dict(zip(agents, actions[c])))
                env.step_physics()  # releases the GIL: another thread runs its Python phase meanwhile
                obs, reward, terminated, truncated, infos[c] = env.end_step()
                for i, agent in enumerate(agents):
                    rewards[c, i] = reward[agent]
                    terminations[c, i] = terminated[agent]
                    truncations[c, i] = truncated[agent]
                if self.autoreset and not env.agents:
                    for agent in agents:
                        infos[c][agent]["terminal_observation"] = obs[agent]
                    obs, _ = env.reset()
                for i, agent in enumerate(agents):
                    observations[c, i] = obs[agent]

        self._run(step_chunk)
        return observations, rewards, terminations, truncations, infos

    def close(self) -> None:
        """Close every copy and stop the threads."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        for env in self.envs:
            env.close()

    def __enter__(self) -> BatchedParallelEnv:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # ------------------------------------------------------------------------------------------
    def _run(self, work: Callable[[range], None]) -> None:
        """``work(chunk)`` for every chunk of copies: the first here, the others in the pool."""
        if self._pool is None:
            for chunk in self._chunks:
                work(chunk)
            return
        futures = [self._pool.submit(work, chunk) for chunk in self._chunks[1:]]
        try:
            work(self._chunks[0])
        finally:
            for future in futures:
                future.result()

    def _copy_seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_copies
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            first = check_seed(seed)
            return [first + c for c in range(self.num_copies)]
        if not isinstance(seed, (Sequence, np.ndarray)) or isinstance(seed, str):
            raise ResetTypeError(
                f"reset(seed=...): expected None, an int >= 0 or {self.num_copies} of them, got "
                f"{describe(seed)}"
            )
        seeds = [check_seed(s) for s in seed]
        if len(seeds) != self.num_copies:
            raise ResetError(f"seed must be an int or {self.num_copies} seeds, got {len(seeds)} seeds")
        return seeds

    def _check_actions(self, actions: Any) -> np.ndarray:
        actions = np.asarray(actions)
        if actions.shape != self.action_shape:
            raise ActionError(
                f"batched actions have shape {actions.shape}, expected {self.action_shape} "
                "(copies, agents, action size)"
            )
        if actions.dtype.kind not in "biuf" or actions.dtype.itemsize > 8:
            raise ActionError(
                f"batched actions have dtype {actions.dtype}, expected a real number type that "
                "casts safely to float64"
            )
        if not math.isfinite(actions.sum()) and not np.isfinite(actions).all():
            c, i = np.argwhere(~np.isfinite(actions).all(axis=-1))[0]
            raise ActionError(
                f"copy {c}, agent {self.possible_agents[i]!r}: action has non-finite values "
                f"{actions[c, i].tolist()}, expected finite numbers"
            )
        return actions
