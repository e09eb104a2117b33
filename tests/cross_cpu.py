"""The cross-CPU check of a seeded rollout: recorded arrays, compared within a tolerance.

Exact digests (``tests/pins.py``) hold on one CPU and build only: another CPU takes other code
paths (glibc picks its math functions' variants by the CPU's features, torch its kernels), and
the contacts of the ants and the bar amplify a last-bit difference until, a few hundred steps
later, the trajectories have nothing in common. So this check compares only the first
:data:`HORIZON` steps of the rollout, where a last-bit difference has not grown, within
:data:`ATOL`, and is strict enough there that a 1 % change of a mass, a friction or an actuator
gear fails it (``tests/test_cross_cpu.py``).

Both numbers were chosen by measurement (``python scripts/cross_cpu_tolerance.py measure``, its
table is in docs/reliability.md): over the first 50 steps, a rollout's largest difference from
its twin whose glibc runs the math variants of a CPU without FMA, whose numpy runs on its
baseline instruction set, or whose start is shifted by 1e-14, is at most 6.8e-7 (the arms' weld
constraints settle to the solver's tolerance at once; the ants' twins stay below 2e-9); a 1 %
change of a dynamics parameter moves it by 4e-2 or more.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np
from helpers import seeded_rollout

#: Steps of the rollout that the cross-CPU check compares (the first episode of every task).
HORIZON = 50
#: Largest absolute difference of any observation entry or reward over :data:`HORIZON` steps.
ATOL = 1e-4
#: Largest ``|a - b| / (1 + |b|)`` of any logged stat or parameter after the skill updates of
#: ``digests.update_arrays`` (measured: 6.8e-7 on torch's unvectorised kernels, 1.9e-5 and more
#: with a learning rate 1 % higher).
UPDATE_RTOL = 4e-6
#: The seed and length of every recorded rollout (``reset(seed=SEED)``; actions from the same seed).
SEED = 2026
STEPS = 600

DATA = Path(__file__).resolve().parent / "data"
#: Reference rollouts, one file per machine they were recorded on (provenance in the .txt beside).
REFERENCE_FILES = sorted(DATA.glob("rollouts_*.npz"))
#: Reference skill updates (``digests.update_arrays`` of every objective), one file per machine.
UPDATE_REFERENCE_FILES = sorted(DATA.glob("skill_updates_*.npz"))


def rollout_arrays(env, *, steps: int = STEPS, seed: int = SEED) -> dict[str, np.ndarray]:
    """Observations ``(step, agent, dim)`` and rewards ``(step, agent)`` of the seeded rollout."""
    observations, rewards = [], []
    for step_observations, step_rewards, *_ in seeded_rollout(env, seed=seed, steps=steps):
        observations.append([step_observations[agent] for agent in env.possible_agents])
        rewards.append([step_rewards[agent] for agent in env.possible_agents])
    return {"observations": np.asarray(observations, dtype=np.float64),
            "rewards": np.asarray(rewards, dtype=np.float64)}


def task_rollout(task: str, *, steps: int = STEPS, seed: int = SEED,
                 perturb: Callable | None = None) -> dict[str, np.ndarray]:
    """:func:`rollout_arrays` of a task by name (retired versions from their kept task class).

    ``perturb(env)``, where given, changes the env's model in place before the first reset.
    """
    env = make_task(task)
    if perturb is not None:
        perturb(env)
    try:
        return rollout_arrays(env, steps=steps, seed=seed)
    finally:
        env.close()


def make_task(task: str):
    """The task's env at its defaults, also for a retired version (`coopskill_envs.task_class`)."""
    import coopskill_envs

    return coopskill_envs.task_class(task)()


def deviation(actual: dict[str, np.ndarray], reference: dict[str, np.ndarray],
              horizon: int = HORIZON) -> float:
    """The largest absolute difference of observations and rewards over the first ``horizon`` steps."""
    gaps = []
    for key in ("observations", "rewards"):
        if actual[key].shape[1:] != reference[key].shape[1:]:
            raise ValueError(f"{key}: shape {actual[key].shape[1:]} per step, the reference has "
                             f"{reference[key].shape[1:]}")
        gaps.append(np.max(np.abs(actual[key][:horizon] - reference[key][:horizon])))
    return float(max(gaps))


def load_references(task: str) -> dict[str, dict[str, np.ndarray]]:
    """``{reference file stem: arrays}`` for every recorded machine that has ``task``."""
    references = {}
    for path in REFERENCE_FILES:
        with np.load(path) as data:
            if f"{task}/observations" in data.files:
                references[path.stem] = {key: data[f"{task}/{key}"] for key in ("observations", "rewards")}
    return references


def _scale(field: str, index_of, factor: float = 1.01) -> Callable:
    def perturb(env) -> None:
        getattr(env.model, field)[index_of(env.model)] *= factor
    return perturb


def shift_start(env, shift: float = 1e-14) -> None:
    """Shift every coordinate of each reset's start by ``shift``: a few last bits, as another CPU's."""
    reset = env.reset

    def shifted_reset(*args, **kwargs):
        result = reset(*args, **kwargs)
        env.data.qpos[:] += shift
        mujoco.mj_forward(env.model, env.data)
        return result

    env.reset = shifted_reset


def dynamics_changes(task: str) -> dict[str, Callable]:
    """1 % changes of ``task``'s model that the check must catch, by name.

    For the ants, their own actuator gear and torso mass. For the arms, which follow mocap targets,
    the bar's mass and friction. The ants' sled is left out: in the compared steps of a random
    rollout no ant touches it, so its parameters cannot show there (the measurement in
    docs/reliability.md). For the Jaco arms, which move through their own servos, the upper arm's
    joint armature and link mass: their bar (5 kg, friction 3) is not moved by the random pokes of
    the compared steps (a 1 % change of its mass shows by 5e-6 there, 3e-4 with the hands started
    just over it; measured on issue 42's branch), so its parameters cannot show there. A new task
    names its own here; the test fails for one that names none.
    """
    changes = {}
    if "manipulator" in task:
        changes["bar mass x1.01"] = _scale("body_mass", lambda m: m.body("bar").id)
        changes["bar friction x1.01"] = _scale("geom_friction", lambda m: (m.geom("bar").id, 0))
    if "jaco" in task:
        changes["jaco_0 joint_2 armature x1.01"] = _scale(
            "dof_armature", lambda m: m.joint("jaco_0/joint_2").dofadr[0])
        changes["jaco_0 upper arm mass x1.01"] = _scale("body_mass", lambda m: m.body("jaco_0/b_2").id)
    if "ant" in task:
        changes["ant_0 gear x1.01"] = _scale("actuator_gear", lambda m: (0, 0))
        changes["ant_0 torso mass x1.01"] = _scale("body_mass", lambda m: m.body("ant_0/torso").id)
    return changes


def perturbations(task: str) -> dict[str, Callable]:
    """The start shift (noise the check must accept) and the dynamics changes (it must catch)."""
    return {"qpos + 1e-14": shift_start, **dynamics_changes(task)}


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


def load_update_references(algo: str) -> dict[str, dict[str, np.ndarray]]:
    """``{reference file stem: arrays}`` of ``algo``'s recorded skill updates, per machine."""
    references = {}
    for path in UPDATE_REFERENCE_FILES:
        with np.load(path) as data:
            prefix = f"{algo}/"
            arrays = {key[len(prefix):]: data[key] for key in data.files if key.startswith(prefix)}
            if arrays:
                references[path.stem] = arrays
    return references
