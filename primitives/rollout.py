"""Running skill policies in their envs: batched rollouts and the coverage metric."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np

from primitives.robots import RobotSpec

#: ``policy(obs (n, obs_size), z (n, D)) -> actions (n, action_size)``.
PolicyFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def make_env(
    spec: RobotSpec, skill_input: str | None = None, observe_object: bool = False,
    **options: Any,
) -> gymnasium.Env:
    """The robot's skill env without Gymnasium's wrappers (the trainer keeps its own time limit);
    with ``observe_object``, its observation also holds the object's features. ``options`` are
    skill-env arguments of `RobotSpec.skill_env_options` (a None value: the env's default), e.g.
    where the object starts and how it slides."""
    import coopskill_envs  # noqa: F401  (registers the skill envs)

    kwargs = {} if skill_input is None else {"skill_input": skill_input}
    if observe_object:
        kwargs["observe_object"] = True
    options = {name: value for name, value in options.items() if value is not None}
    spec.check_skill_env_options(options, observe_object)
    kwargs.update(options)
    return gymnasium.make(spec.skill_env_id, **kwargs).unwrapped


def rollout(
    envs: Sequence[gymnasium.Env], policy: PolicyFn, skills: np.ndarray, steps: int,
    coverage_key: str, seeds: Sequence[int] | None = None, flipped: np.ndarray | None = None,
    flip_key: str | None = None, skill_inputs: np.ndarray | None = None,
) -> np.ndarray:
    """Run one episode per skill, ``len(envs)`` at a time; returns the binned x-y, ``(n, steps + 1, 2)``.

    Args:
        envs: env copies run side by side.
        policy: maps a batch of observations and skills to actions.
        skills: ``(n, D)``, one skill per episode.
        steps: env steps per episode.
        coverage_key: the ``info`` entry recorded at every step.
        seeds: reset seed per episode (``None``: continue each env's own generator).
        flipped: a boolean ``(n,)`` array to fill, with ``flip_key``: whether that ``info`` entry
            was true at some step of the episode (the robot fell over).
        skill_inputs: a ``(n, steps + 1, skill input size)`` array to fill with every step's
            ``info["skill_input"]`` (what phi sees), or None.
    """
    n = len(skills)
    positions = np.zeros((n, steps + 1, 2))
    for start in range(0, n, len(envs)):
        chunk = range(start, min(n, start + len(envs)))
        active = envs[: len(chunk)]
        obs = np.zeros((len(chunk), active[0].observation_space.shape[0]))
        for j, (env, k) in enumerate(zip(active, chunk)):
            obs[j], info = env.reset(seed=None if seeds is None else int(seeds[k]))
            positions[k, 0] = info[coverage_key]
            if skill_inputs is not None:
                skill_inputs[k, 0] = info["skill_input"]
            if flipped is not None:
                flipped[k] = bool(info[flip_key])
        z = skills[start:start + len(chunk)]
        for t in range(steps):
            actions = policy(obs, z)
            for j, (env, k) in enumerate(zip(active, chunk)):
                obs[j], _, _, _, info = env.step(actions[j])
                positions[k, t + 1] = info[coverage_key]
                if skill_inputs is not None:
                    skill_inputs[k, t + 1] = info["skill_input"]
                if flipped is not None:
                    flipped[k] |= bool(info[flip_key])
    return positions


def binned_positions(positions: np.ndarray, cell: float, *, from_start: bool = False) -> np.ndarray:
    """The x-y ``positions`` ``(rollouts, steps, 2)`` the coverage metric bins: as they are, or
    (``from_start``) each rollout's travel from its first position, shifted so that the start is
    the centre of a cell (a start drawn anywhere is then one cell, not the corner of four)."""
    return positions - positions[:, :1] + cell / 2.0 if from_start else positions


def coverage(positions: np.ndarray, cell: float, *, from_start: bool = False) -> int:
    """Number of unique ``cell`` x ``cell`` squares visited by any of the x-y ``positions``
    ``(rollouts, steps, 2)``; ``from_start``: of each rollout's travel (`binned_positions`)."""
    positions = binned_positions(positions, cell, from_start=from_start)
    cells = np.floor(positions.reshape(-1, 2) / cell).astype(np.int64)
    return len(np.unique(cells, axis=0))


def directions_reached(positions: np.ndarray, min_distance: float, sectors: int = 8) -> int:
    """Of ``sectors`` equal compass sectors around each rollout's start (the first sector centred
    on +x), how many hold the final travel of some rollout that ended at least ``min_distance``
    from its start: "moves its object in every direction" is ``sectors`` of ``sectors``."""
    travel = positions[:, -1] - positions[:, 0]
    far = travel[np.linalg.norm(travel, axis=1) >= min_distance]
    width = 2.0 * np.pi / sectors
    angles = np.arctan2(far[:, 1], far[:, 0]) + width / 2.0
    return len(np.unique(np.floor(np.mod(angles, 2.0 * np.pi) / width).astype(int) % sectors))
