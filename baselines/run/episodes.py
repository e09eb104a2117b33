"""The training episode in progress, recorded so that a resumed run rebuilds it exactly.

**The episode in progress.** A checkpoint may fall inside a training episode. The single env of
`baselines.sac.sac_her` is wrapped in an `EpisodeRecorder`, which keeps the env's generator states
from just before the episode's reset and every action since; the task copies of
`baselines.flat_marl` are recorded the same way, one record per copy, by a `VecEpisodeRecorder`.
Since an episode is a deterministic function of those (the tasks' seeded rollouts are pinned bit
for bit), replaying them on a fresh env rebuilds the simulator, the goals, the step count and the
hierarchy's state exactly (a goal curriculum's state, `baselines.envs.goal_curriculum`, is kept
with the generators); the replayed observation is checked against the model's saved
``_last_obs``. So a resumed ``hier_her``, ``flat_her`` or ``flat_marl`` run ends with the same
``model.zip`` parameters, bit for bit, as an uninterrupted one with the same seed
(tests/test_resume.py). One exception: ``flat_marl --num-cpus N`` (N > 0) steps its copies in
SuperSuit's worker processes, out of reach; its resumed run restarts the copies' episodes with a
reset seeded ``seed + num_timesteps``, a different, equally valid continuation from the
checkpoint on.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper


@dataclasses.dataclass
class EpisodeRecord:
    """How the training episode in progress began, and what was done since."""

    seed: int | None
    """the seed its reset got (None: the env's generators continued)"""
    options: dict | None
    """the options its reset got"""
    generator_states: dict[str, Any]
    """bit-generator states of the env's generators just before that reset"""
    actions: list[np.ndarray]
    """the actions of its steps so far, in order"""
    curriculum_state: dict[str, Any] | None = None
    """the env's goal curriculum's state just before that reset (None: the env has none)"""
    start_curriculum_state: dict[str, Any] | None = None
    """the env's start curriculum's state just before that reset (None: the env has none)"""


def _generators(env: gymnasium.Env) -> dict[str, np.random.Generator]:
    """The env's NumPy generators: Gymnasium's own, where set, and a wrapped task's ``np_random``."""
    found = {}
    if getattr(env, "_np_random", None) is not None:
        found["env"] = env._np_random
    task = getattr(env, "task", None)
    if task is not None and hasattr(task, "np_random"):
        found["task"] = task.np_random
    return found


def _curriculum(env: gymnasium.Env) -> Any:
    """The env's goal curriculum (`baselines.envs.goal_curriculum.GoalCurriculum`), or None."""
    return getattr(env, "goal_curriculum", None)


def _start_curriculum(env: gymnasium.Env) -> Any:
    """The env's start curriculum (`baselines.envs.start_curriculum.StartCurriculum`), or None."""
    return getattr(env, "start_curriculum", None)


class EpisodeRecorder(gymnasium.Wrapper):
    """Keeps the `EpisodeRecord` of the episode in progress, so that `replay` can rebuild it."""

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.record: EpisodeRecord | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        generators = _generators(self.env.unwrapped)
        states = {name: copy.deepcopy(g.bit_generator.state) for name, g in generators.items()}
        curriculum, starts = _curriculum(self.env.unwrapped), _start_curriculum(self.env.unwrapped)
        self.record = EpisodeRecord(seed, copy.deepcopy(options), states, [],
                                    None if curriculum is None else curriculum.state(),
                                    None if starts is None else starts.state())
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.record.actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def replay(self, record: EpisodeRecord) -> Any:
        """Rebuild the recorded episode on this env; returns its last observation."""
        unwrapped = self.env.unwrapped
        if "env" in record.generator_states and getattr(unwrapped, "_np_random", None) is None:
            # A fresh env has not drawn Gymnasium's generator yet (its first reset would seed it):
            # one is made here for the recorded state (a start curriculum draws from it).
            unwrapped._np_random = np.random.Generator(np.random.PCG64())
        for name, generator in _generators(unwrapped).items():
            if name in record.generator_states:
                generator.bit_generator.state = copy.deepcopy(record.generator_states[name])
        curriculum, state = _curriculum(self.env.unwrapped), getattr(record, "curriculum_state", None)
        if curriculum is not None and state is not None:
            curriculum.restore(state)
        starts, state = _start_curriculum(self.env.unwrapped), getattr(record, "start_curriculum_state", None)
        if starts is not None and state is not None:
            starts.restore(state)
        observation, _ = self.env.reset(seed=record.seed, options=copy.deepcopy(record.options))
        for action in record.actions:
            observation, *_ = self.env.step(action)
        self.record = copy.deepcopy(record)
        return observation


class VecEpisodeRecorder(VecEnvWrapper):
    """`EpisodeRecorder` for a `VecEnv` of task copies in this process: one `EpisodeRecord` per
    copy (its agents are consecutive sub-envs), for `replay` to rebuild every copy's episode.

    Args:
        venv: the vectorised env.
        copies: its task copies (`MultiRobotEnv`), in sub-env order.
    """

    def __init__(self, venv: VecEnv, copies: list) -> None:
        super().__init__(venv)
        self.copies = list(copies)
        self.agents_per_copy = venv.num_envs // len(self.copies)
        self.records: list[EpisodeRecord | None] = [None] * len(self.copies)
        self._seeded = False
        self._states_before_step: list[dict] = []
        self._actions: np.ndarray | None = None

    @property
    def record(self) -> list[EpisodeRecord | None]:
        return self.records

    def seed(self, seed: int | None = None):
        self._seeded = seed is not None
        return self.venv.seed(seed)

    def reset(self):
        states = self._generator_states()
        observations = self.venv.reset()
        # A seeded reset leaves each copy's seed in the copy (how the vec env spreads the seed
        # over copies is its own rule).
        self.records = [
            EpisodeRecord(task.np_random_seed if self._seeded else None, None, state, [])
            for task, state in zip(self.copies, states)
        ]
        self._seeded = False
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.array(actions, copy=True)
        # The tasks draw randomness only when they reset (auto-reset inside this step included),
        # so the states before the step are the states before such a reset.
        self._states_before_step = self._generator_states()
        self.venv.step_async(actions)

    def step_wait(self):
        observations, rewards, dones, infos = self.venv.step_wait()
        n = self.agents_per_copy
        for c, state in enumerate(self._states_before_step):
            if dones[c * n:(c + 1) * n].all():
                self.records[c] = EpisodeRecord(None, None, state, [])
            else:
                self.records[c].actions.append(self._actions[c * n:(c + 1) * n].copy())
        return observations, rewards, dones, infos

    def replay(self, records: list[EpisodeRecord]) -> np.ndarray:
        """Rebuild every copy's recorded episode on its task; returns the stacked observation."""
        # A reset of the whole vec env first, so that its own bookkeeping (a pending seed, a
        # batch's "needs reset") is that of a started episode; each copy is then reset again.
        self.venv.seed(0)
        self.venv.reset()
        rows = []
        for task, record in zip(self.copies, records):
            task.np_random.bit_generator.state = copy.deepcopy(record.generator_states["task"])
            observations, _ = task.reset(seed=record.seed, options=copy.deepcopy(record.options))
            for actions in record.actions:
                observations, *_ = task.step(dict(zip(task.possible_agents, actions)))
            rows.extend(observations[agent] for agent in task.possible_agents)
        self.records = copy.deepcopy(records)
        return np.stack(rows)

    def _generator_states(self) -> list[dict]:
        return [{"task": task.np_random.bit_generator.state} for task in self.copies]  # a new dict each


