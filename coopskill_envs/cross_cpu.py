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

This module is what the tests and ``scripts/cross_cpu_tolerance.py`` share: the seeded rollout
loops (the pinned digests walk them too), the cases, their perturbations and the deviation. The
recorded arrays stay with the tests (``tests/data``, read by ``tests/cross_cpu_references.py``);
the skill updates' counterpart is `primitives.cross_cpu`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import mujoco
import numpy as np

#: Steps of the rollout that the cross-CPU check compares (the first episode of every task).
HORIZON = 50
#: Largest absolute difference of any observation entry or reward over :data:`HORIZON` steps.
ATOL = 1e-4
#: The seed and length of every recorded rollout (``reset(seed=SEED)``; actions from the same seed).
SEED = 2026
STEPS = 600


def random_actions(env, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Uniform actions in each agent's box, drawn from ``rng`` (not from the spaces' own seeds)."""
    return {
        agent: rng.uniform(env.action_space(agent).low, env.action_space(agent).high).astype(
            env.action_space(agent).dtype
        )
        for agent in env.agents
    }


def seeded_rollout(env, *, seed: int, steps: int):
    """Yield ``step``'s results for a seeded random-action rollout of ``steps`` steps.

    Actions come from ``numpy.random.default_rng(seed)`` through :func:`random_actions`; each
    episode end is followed by ``reset(seed=seed + k)`` for the k-th new episode. The digests, the
    cross-CPU reference arrays and their recording script all walk this one loop.
    """
    rng = np.random.default_rng(seed)
    yield from scripted_rollout(env, lambda e: random_actions(e, rng), seed=seed, steps=steps)


def scripted_rollout(env, actions, *, seed: int, steps: int):
    """Yield ``step``'s results for ``steps`` steps of the scripted policy ``actions(env)`` (a
    `coopskill_envs.scripted` policy: every agent's action from the env's state), each episode end
    followed by ``reset(seed=seed + k)`` as in :func:`seeded_rollout`."""
    env.reset(seed=seed)
    episode = 0
    for _ in range(steps):
        if not env.agents:
            episode += 1
            env.reset(seed=seed + episode)
        yield env.step(actions(env))


#: Steps of a recorded push rollout (the digest's and the reference's).
PUSH_STEPS = 200
#: The word that names a task's push rollout in a case: ``"<task> push"``.
PUSH = "push"


def pair_push(task: str) -> Callable:
    """The scripted pair push of a current bar task, ``actions(env)``, through the robots' own
    actuators: a rollout of it moves the task's own object, which the random rollout of the ant
    gate never touches (its gate stays where it starts for all 600 steps), so that the pins and
    the tolerance check see the object's mass and frictions. The ants both play `ANT_GATE_GAIT` open
    loop at the hierarchy's scale 0.6 from the task's start (they reach the posts at about step
    20 and push and turn the gate); the arms run the closed-loop scripted pushers
    (`arm_pushers`), which carry the bar to its goal; the Jacos their scripted carrier
    (`BarCarrier`: grasp, lift, carry). A new bar task names its own here (the test fails for one
    that has none)."""
    from coopskill_envs.scripted import (
        ANT_GATE_GAIT,
        ANT_GATE_GAIT_TURNS,
        BarCarrier,
        arm_pushers,
        open_loop_gait,
    )

    pushes = {
        "two_ant_bar_push_v2": lambda: open_loop_gait((ANT_GATE_GAIT, ANT_GATE_GAIT_TURNS, False), None,
                                                      scale=0.6),
        "two_manipulator_bar_push_v2": lambda: arm_pushers((True, True)),
        "two_jaco_bar_moving_v0": lambda: _each_episode(BarCarrier()),
    }
    if task not in pushes:
        raise ValueError(f"no pair push for task {task!r}, expected one of {sorted(pushes)}")
    return pushes[task]()


def _each_episode(controller) -> Callable:
    """A stateful scripted controller (``reset()``, then called with the env) restarted at the
    first step of every episode."""
    def actions(env):
        if env._cycle == 0:
            controller.reset()
        return controller(env)
    return actions


def push_tasks() -> list[str]:
    """The current tasks whose robots push an object (`BarPushEnv`): each has a push rollout."""
    import coopskill_envs
    from coopskill_envs.tasks.bar import BarPushEnv

    return sorted(task for task in coopskill_envs.list_envs()
                  if issubclass(coopskill_envs.task_class(task), BarPushEnv))


def case_name(task: str, *, push: bool = False) -> str:
    """A rollout case: ``"<task>"`` (seeded random actions) or ``"<task> push"`` (`pair_push`)."""
    return f"{task} {PUSH}" if push else task


def parse_case(case: str) -> tuple[str, bool]:
    """``(task, push)`` of a case name (:func:`case_name`)."""
    task, _, kind = case.partition(" ")
    if kind not in ("", PUSH):
        raise ValueError(f"rollout case {case!r}: expected '<task>' or '<task> {PUSH}'")
    return task, kind == PUSH


#: A push case's own horizon where the default one ends before its robots reach the object: the
#: Jacos' carrier is at the bar from about step 50 (above it, then down) and lifts it from about
#: step 100; their twins stay 1e-9 apart to step 200 (docs/reliability.md).
PUSH_HORIZONS = {"two_jaco_bar_moving_v0": 100}


def case_horizon(case: str) -> int:
    """How many first steps of a case's rollout the tolerance check compares."""
    task, push = parse_case(case)
    return PUSH_HORIZONS.get(task, HORIZON) if push else HORIZON


def case_steps(case: str) -> int:
    """How many steps a case's recorded rollout has."""
    return PUSH_STEPS if parse_case(case)[1] else STEPS


def case_results(env, case: str, *, steps: int, seed: int = SEED):
    """``step``'s results along ``case``'s rollout of ``env`` (the case's task)."""
    task, push = parse_case(case)
    if push:
        return scripted_rollout(env, pair_push(task), seed=seed, steps=steps)
    return seeded_rollout(env, seed=seed, steps=steps)


def rollout_arrays(env, *, steps: int = STEPS, seed: int = SEED,
                   case: str | None = None) -> dict[str, np.ndarray]:
    """Observations ``(step, agent, dim)`` and rewards ``(step, agent)`` of the seeded rollout
    (``case``: the case's rollout, the random one by default)."""
    observations, rewards = [], []
    results = (seeded_rollout(env, seed=seed, steps=steps) if case is None
               else case_results(env, case, steps=steps, seed=seed))
    for step_observations, step_rewards, *_ in results:
        observations.append([step_observations[agent] for agent in env.possible_agents])
        rewards.append([step_rewards[agent] for agent in env.possible_agents])
    return {"observations": np.asarray(observations, dtype=np.float64),
            "rewards": np.asarray(rewards, dtype=np.float64)}


def task_rollout(task: str, *, steps: int = STEPS, seed: int = SEED,
                 perturb: Callable | Change | None = None) -> dict[str, np.ndarray]:
    """:func:`rollout_arrays` of a case by name (a task, retired versions from their kept task
    class, or ``"<task> push"``).

    ``perturb``, where given, is a `Change`, or a function ``perturb(env)`` that changes the env's
    model in place before the first reset.
    """
    change = perturb if isinstance(perturb, Change) else Change(perturb=perturb)
    env = make_task(parse_case(task)[0], **change.task_arguments)
    if change.perturb is not None:
        change.perturb(env)
    try:
        return rollout_arrays(env, steps=steps, seed=seed, case=task)
    finally:
        env.close()


def make_task(task: str, **task_arguments):
    """The task's env at its defaults (but ``task_arguments``), also for a retired version
    (`coopskill_envs.task_class`)."""
    import coopskill_envs

    return coopskill_envs.task_class(task)(**task_arguments)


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


@dataclasses.dataclass(frozen=True)
class Change:
    """A change of a task that a trajectory check must catch: task arguments other than the
    defaults, and/or ``perturb(env)``, a change of the built env's model before the first reset."""

    task_arguments: dict = dataclasses.field(default_factory=dict)
    """keyword arguments of the task's constructor (a 1 % change of a default)"""
    perturb: Callable | None = None
    """``perturb(env)``: changes the env in place before its first reset"""


def _scale(field: str, index_of, factor: float = 1.01) -> Callable:
    def perturb(env) -> None:
        getattr(env.model, field)[index_of(env.model)] *= factor
    return perturb


def _argument_change(task: str, name: str, factor: float = 1.01) -> Change:
    """The task argument ``name`` at ``factor`` times its default: what the task builds from it
    changes with it (the gate's mass also sets its slide friction force)."""
    import coopskill_envs

    arguments = coopskill_envs.task_class(task).Arguments
    default = {f.name: f.default for f in dataclasses.fields(arguments)}[name]
    return Change(task_arguments={name: default * factor})


def _robot_gear(index: int, factor: float = 1.01) -> Callable:
    """Robot ``index``'s actuation ``factor`` times stronger: an ant's every actuator gear; for a
    Fetch arm, which has no actuator (it follows a mocap target through a weld), the move of its
    target per unit action, the arm's gear in the same sense (the written action rows scaled)."""
    def perturb(env) -> None:
        agent, model = env.possible_agents[index], env.model
        if model.nu:
            own = [a for a in range(model.nu)
                   if model.joint(model.actuator_trnid[a, 0]).name.startswith(f"{agent}/")]
            if not own:
                raise ValueError(f"{agent}: no actuator of its own to change")
            model.actuator_gear[own, 0] *= factor
            return
        write = env._write_actions
        scale = np.ones((len(env.robots), 1))
        scale[index] = factor
        env._write_actions = lambda data, actions: write(data, actions * scale)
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


def dynamics_changes(task: str) -> dict[str, Callable | Change]:
    """1 % changes of a case's task (a task name, or ``"<task> push"``) that the check must catch,
    by name.

    The random rollouts: for the ants, each ant's actuator gear and ant_0's torso mass; for the
    arms, which follow mocap targets, the bar's mass and friction; for the Jaco arms, which move
    through their own servos, the upper arm's joint armature and link mass. The ants' gate and the
    Jacos' bar (5 kg, friction 3) are left out of the random rollouts: no random poke moves them in
    the compared steps, so their parameters cannot show (the measurement in docs/reliability.md);
    the push rollouts carry them: each object's mass and frictions (its task arguments: the
    gate's slide and hinge friction, the bars' friction) and each robot's gear. A new task names
    its own here; the test fails for one that names none.
    """
    import coopskill_envs

    task, push = parse_case(task)
    changes: dict[str, Callable | Change] = {}
    if "manipulator" in task and not push:
        changes["bar mass x1.01"] = _scale("body_mass", lambda m: m.body("bar").id)
        changes["bar friction x1.01"] = _scale("geom_friction", lambda m: (m.geom("bar").id, 0))
    if "jaco" in task and not push:
        changes["jaco_0 joint_2 armature x1.01"] = _scale(
            "dof_armature", lambda m: m.joint("jaco_0/joint_2").dofadr[0])
        changes["jaco_0 upper arm mass x1.01"] = _scale("body_mass", lambda m: m.body("jaco_0/b_2").id)
    if "ant" in task and not push:
        changes["ant_0 gear x1.01"] = _robot_gear(0)
        changes["ant_1 gear x1.01"] = _robot_gear(1)
        changes["ant_0 torso mass x1.01"] = _scale("body_mass", lambda m: m.body("ant_0/torso").id)
    if push:
        names = {"bar_mass": "mass", "bar_friction": "slide friction", "turn_friction": "hinge friction"}
        arguments = {f.name for f in dataclasses.fields(coopskill_envs.task_class(task).Arguments)}
        obj = "gate" if "ant" in task else "bar"
        for name, quantity in names.items():
            if name in arguments:
                changes[f"{obj} {quantity} x1.01"] = _argument_change(task, name)
        robot = "ant" if "ant" in task else "jaco" if "jaco" in task else "arm"
        changes[f"{robot}_0 gear x1.01"] = Change(perturb=_robot_gear(0))
        changes[f"{robot}_1 gear x1.01"] = Change(perturb=_robot_gear(1))
    return changes


def perturbations(task: str) -> dict[str, Callable]:
    """The start shift (noise the check must accept) and the dynamics changes (it must catch)."""
    return {"qpos + 1e-14": shift_start, **dynamics_changes(task)}
