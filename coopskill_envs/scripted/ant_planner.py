"""The ants pushing the bar through their own actuators: their gaits in 8 directions (the ant's
symmetries), the gait macros, their score, :func:`ant_push_planner` and the sled gait search."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from coopskill_envs.robots.ant import ANT_ACTION_DIM
from coopskill_envs.scripted.ant_gaits import (
    ANT_GAIT_SIZE,
    ANT_GATE_GAIT,
    ANT_LONE_SLED_GAIT,
    ANT_PUSH_GAIT,
    ANT_SLED_GAIT,
    ANT_SLED_GAIT_TURNS,
    ant_gait,
)
from coopskill_envs.scripted.planner import MACRO_STEP_LIMIT, PushPlanner, ScaledMacro
from coopskill_envs.tasks.bar import BarPushEnv

# ----------------------------------------------------------------------------------------------
# Ants pushing the bar through their own actuators
# ----------------------------------------------------------------------------------------------
#: Where each actuator's leg sits in the ant's action (Gymnasium's order: hip_4, ankle_4, hip_1,
#: ankle_1, ..., hip_3, ankle_3): the hip's index of legs 1-4, which stand at 45, 135, 225, 315 deg.
_ANT_HIP_INDEX = {1: 2, 2: 4, 3: 6, 4: 0}
#: The sign that an ankle command takes when it moves from leg i to leg i + 1 in a quarter turn:
#: the ankle axes alternate between (-1, 1, 0) and (1, 1, 0), so a quarter turn of leg 1's axis is
#: minus leg 2's, and of leg 2's is leg 3's.
_ANT_ANKLE_TURN_SIGN = {1: -1.0, 2: 1.0, 3: -1.0, 4: 1.0}


def turn_ant_action(action: np.ndarray, quarter_turns: int) -> np.ndarray:
    """The action that makes the ant do what ``action`` does, turned by ``quarter_turns`` x 90 deg
    about its vertical axis (counter-clockwise): each leg's commands go to the next leg round.

    The ant is symmetric under quarter turns (its legs are the same leg turned by 90 deg), so a gait
    that walks or pushes along one direction of the torso walks along any of four with this.
    """
    action = np.asarray(action, dtype=np.float64)
    for _ in range(quarter_turns % 4):
        turned = np.empty_like(action)
        for leg in (1, 2, 3, 4):
            source, target = _ANT_HIP_INDEX[leg], _ANT_HIP_INDEX[leg % 4 + 1]
            turned[target] = action[source]
            turned[target + 1] = _ANT_ANKLE_TURN_SIGN[leg] * action[source + 1]
        action = turned
    return action


def gait_action(gait: tuple[np.ndarray, int, bool], time: float) -> np.ndarray:
    """The action at ``time`` (s) of ``(params, quarter_turns, mirrored)``: :func:`ant_gait`,
    mirrored if ``mirrored``, then turned by ``quarter_turns``."""
    params, turns, mirrored = gait
    action = ant_gait(params, time)
    return turn_ant_action(mirror_ant_action(action) if mirrored else action, turns)


def mirror_ant_action(action: np.ndarray) -> np.ndarray:
    """The action that makes the ant do the mirror image of what ``action`` does, mirrored in the
    vertical plane through legs 1 and 3 (the torso's 45 deg diagonal): every hip turns the other
    way, legs 2 and 4 swap their commands, and an ankle keeps its lift (legs 2 and 4's ankle axes
    are mirror images with opposite signs). A gait that walks turning left then walks turning
    right at the same pace, which is how :class:`AntSteering` steers.
    """
    action = np.asarray(action, dtype=np.float64)
    mirrored = np.empty_like(action)
    for leg, image in ((1, 1), (2, 4), (3, 3), (4, 2)):
        source, target = _ANT_HIP_INDEX[leg], _ANT_HIP_INDEX[image]
        mirrored[target] = -action[source]
        mirrored[target + 1] = action[source + 1] if leg == image else -action[source + 1]
    return mirrored


def open_loop_gait(
    gait: tuple[np.ndarray, int, bool], steps: int | None, *, scale: float = 1.0
):
    """Every ant plays ``gait`` (``(params, quarter_turns, mirrored)``, :func:`gait_action`, on the
    episode's clock), unsteered, times ``scale``, for the first ``steps`` steps (``None``: the whole
    episode), then holds still: the ants' open-loop schedule, a floor that looks at nothing."""
    idle = np.zeros(ANT_ACTION_DIM)

    def actions(env: BarPushEnv) -> dict[str, np.ndarray]:
        on = steps is None or env._cycle < steps
        action = scale * gait_action(gait, env._cycle * env.dt) if on else idle
        return {agent: action for agent in env.possible_agents}

    return actions


class AntGaitMacro:
    """Every ant plays a gait for ``steps`` env steps: ``(params, quarter_turns, mirrored)`` per ant
    (the gait of :func:`ant_gait`, mirrored by :func:`mirror_ant_action` if ``mirrored``, then
    turned by :func:`turn_ant_action`), or ``None`` (inert, zero action).
    The gait's clock is the episode's (``env._cycle`` times the step), so that a macro continues the
    stride of the one before it."""

    def __init__(self, gaits: Sequence[tuple[np.ndarray, int, bool] | None], steps: int) -> None:
        self.gaits, self.steps = tuple(gaits), int(steps)

    def runner(self, env: BarPushEnv):
        count = [0]
        idle = np.zeros(ANT_ACTION_DIM)

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            if count[0] >= self.steps:
                return {}, True
            count[0] += 1
            return {
                agent: idle if gait is None else gait_action(gait, env._cycle * env.dt)
                for agent, gait in zip(env.possible_agents, self.gaits)
            }, False

        return act

    def __repr__(self) -> str:
        return f"AntGaitMacro({[None if g is None else g[1:] for g in self.gaits]}, {self.steps})"


def steered_gait(params: np.ndarray, hip_offset: float) -> np.ndarray:
    """``params`` (an :func:`ant_gait`) with ``hip_offset`` added to every hip's offset: a torque
    bias of all four hips the same way, which turns the walking ant (positive: clockwise)."""
    steered = np.array(params, dtype=np.float64)
    steered[17 + np.array(sorted(_ANT_HIP_INDEX.values()))] += hip_offset
    return steered


def ant_gait_macros(
    env: BarPushEnv, ants: Sequence[int], gaits: Sequence[tuple[np.ndarray, int, bool]], *,
    steps: int = 10, idle: bool = False,
) -> list[AntGaitMacro]:
    """Every combination, over the ants ``ants`` (the others inert), of the ``(params,
    quarter_turns, mirrored)`` gaits in ``gaits``, held ``steps`` env steps:
    ``len(gaits)**len(ants)`` macros. With ``idle`` each of those ants may also stand still
    (``(len(gaits) + 1)**len(ants)`` macros, the last one every ant still): one ant pushing while
    the other holds turns a bar."""
    own = list(gaits) + [None] if idle else list(gaits)
    options = [own if i in ants else [None] for i in range(len(env.robots))]
    return [AntGaitMacro(combo, steps) for combo in itertools.product(*options)]


@dataclass(frozen=True)
class AntPushScore:
    """The score of an ant macro's outcome for :class:`PushPlanner` (lower is better): the bar's
    distance to its goal over ``position_tolerance``, plus ``approach`` times each pushing ant's
    distance from the spot behind the bar (on its side away from the goal) from which it pushes,
    plus ``flip_penalty`` for a flipped ant. The bar's distance alone cannot tell an ant walking to
    the bar from one walking away; the spot can.

    ``spots[i]`` is ant ``i``'s spot along the bar, as a fraction of the half-length from the
    centre (-1: the local -x end, 0: the centre, +1: the +x end), or ``None`` for an inert ant.
    ``walk_period`` (env steps; 0: never) alternates every active spot between ``s`` and ``-s`` in
    periods of that length: a lone ant walking the bar by its two ends in turn.
    With ``ends`` the bar's part of the score is its two ends' distances to the goal's ends (their
    sum over ``position_tolerance``): a goal that turns the bar (v2) needs each end's own push,
    which the centre's distance alone does not tell apart.
    """

    spots: tuple[float | None, ...]
    """Each ant's pushing spot along the bar (fraction of the half-length), ``None``: inert."""
    standoff: float = 0.55
    """Distance of a pushing ant's torso from the bar's centre line, metres (half the bar's depth
    plus the torso's reach to the bar's face)."""
    approach: float = 1.0
    """Weight of the distance to the spot, per metre."""
    flip_penalty: float = 100.0
    """Added for each flipped ant."""
    walk_period: int = 0
    """Env steps after which every spot switches to the other end (0: fixed spots)."""
    ends: bool = False
    """Score the bar's two ends against the goal's ends (True) or its centre against the goal's."""

    def bar_score(self, env: BarPushEnv, info: dict) -> float:
        """The bar's part of the score: its distance to the goal in position tolerances."""
        if self.ends:
            distance = float(np.linalg.norm(env.bar_ends() - env.goal_ends(), axis=1).sum())
            return distance / env.position_tolerance
        return info["bar_distance"] / env.position_tolerance

    def spot_points(self, env: BarPushEnv) -> list[np.ndarray | None]:
        """World x-y of every ant's spot now (``None`` for inert ants)."""
        bar = env.bar_ends()
        centre = bar.mean(axis=0)
        axis = (bar[1] - bar[0]) / np.linalg.norm(bar[1] - bar[0])
        normal = np.array([-axis[1], axis[0]])
        if float((env.goal_pose[:2] - centre) @ normal) < 0.0:
            normal = -normal
        flip = -1.0 if self.walk_period and (env._cycle // self.walk_period) % 2 else 1.0
        half = 0.5 * env.bar.length
        return [
            None if s is None else centre + flip * s * half * axis - self.standoff * normal
            for s in self.spots
        ]

    def __call__(self, env: BarPushEnv, info: dict) -> float:
        score = self.bar_score(env, info)
        for robot, spot in zip(env.robots, self.spot_points(env)):
            if spot is None:
                continue
            score += self.approach * float(np.linalg.norm(robot.position(env.data) - spot))
            if robot.is_flipped(env.data):
                score += self.flip_penalty
        return score


def sled_gaits(
    gaits: Sequence[np.ndarray], *, hip_offsets: Sequence[float] = (0.0,)
) -> list[tuple[np.ndarray, int, bool]]:
    """Every ``(params, quarter_turns, mirrored)`` that :class:`AntGaitMacro` takes from the gaits
    ``gaits``: each steered by each of ``hip_offsets`` (:func:`steered_gait`), as it is and mirrored,
    in each of the 4 quarter turns (``8 len(gaits) len(hip_offsets)``): the ant's 8 ways to walk
    a gait, about 45 deg apart, for a planner to steer by."""
    return [
        (steered_gait(params, offset), turns, mirrored)
        for params in gaits for offset in hip_offsets for mirrored in (False, True) for turns in range(4)
    ]


#: Env steps of an ant macro on a gate (elsewhere ``MACRO_STEP_LIMIT``).
GATE_MACRO_STEPS = 10


def ant_push_planner(
    env: BarPushEnv, ants: Sequence[int], *, gaits: Sequence[np.ndarray] | None = None,
    hip_offsets: Sequence[float] | None = None, beam: int | None = None,
    spots: Sequence[float | None] | None = None, walk_period: int = 0, steps: int | None = None,
    approach: float = 0.3, action_scale: float = 1.0, amplitudes: Sequence[float] = (1.0,),
    fine: bool | None = None,
) -> PushPlanner:
    """The low-level ant planner of ``experiments/bar_planner.py``: :class:`PushPlanner` over
    :class:`AntGaitMacro` of ``steps`` env steps (None: :data:`GATE_MACRO_STEPS` on a gate, else
    ``MACRO_STEP_LIMIT``), every combination of :func:`sled_gaits` over the
    ants ``ants`` (the others inert), scored by :class:`AntPushScore`.

    Defaults: two ants play :data:`ANT_SLED_GAIT` (on a gate, ``BarConfig.span_clearance``:
    :data:`ANT_GATE_GAIT`), each pushing 0.4 of the half-length in from
    the centre on its own half (``spots`` (-0.4, 0.4)), one macro ahead (64 macros per choice);
    a lone ant gets every searched gait (:data:`ANT_LONE_SLED_GAIT` and :data:`ANT_SLED_GAIT`, on a
    gate :data:`ANT_GATE_GAIT` too),
    each also steered by a hip offset of 0.4, pushes at the centre, and ``beam`` 1 (32 macros and
    the best one's 32 continuations per choice, the two ants' 64 or more).

    On a task whose goals turn the bar (``env.goals``, v2) the score is the bar's two ends'
    (``AntPushScore.ends``) and the two ants push 0.6 of the half-length out (``spots`` (-0.6,
    0.6): nearer the ends, whose difference turns the bar; on a gate, ``BarConfig.span_clearance``,
    at its posts' centres); where success needs the bar at rest
    (``env.rest``) every pushing ant may also stand still for ``steps`` while the others push (one
    pushing turns the bar), every choice may hold every ant still, and a macro stops at a success
    step (the planner then holds the bar there). ``fine`` (None: on a gate, for two ants): each
    pushing ant may also play the slow :data:`ANT_SLED_GAIT` straight ahead, as it is or mirrored,
    for the last centimetres: two ants on a gate, ``(8 + 2 + 1)**2`` = 121 macros per choice.
    ``amplitudes``: every macro is played at each of these fractions of its actions (a planner may
    use less than its range: a light bar is kicked about by the full gait); ``action_scale``: every
    action times this on top (the hierarchy drives the ant at 0.6), :class:`ScaledMacro`.
    """
    ants = list(ants)
    turning_goals = getattr(env, "goals", None) is not None
    lone = len(ants) == 1
    gate = getattr(env.bar, "span_clearance", None) is not None
    if steps is None:
        # The gate's gait pushes it about 0.3 m in 10 steps at x 0.6: a 40-step macro overshoots.
        steps = GATE_MACRO_STEPS if gate else MACRO_STEP_LIMIT
    if gaits is None:
        # On the gate the pair plays the gait searched on it; a lone ant gets every searched gait.
        pair_gaits = [ANT_GATE_GAIT] if gate else [ANT_SLED_GAIT]
        lone_gaits = [ANT_LONE_SLED_GAIT, ANT_SLED_GAIT] + ([ANT_GATE_GAIT] if gate else [])
        gaits = lone_gaits if lone else pair_gaits
    if hip_offsets is None:
        hip_offsets = (0.0, 0.4) if lone else (0.0,)
    if beam is None:
        beam = 1 if lone else 0
    if spots is None:
        # A gate's posts are its only pushing surfaces.
        post = env.bar.post_spot
        pair_spots = (-post, post) if gate else (-0.6, 0.6) if turning_goals else (-0.4, 0.4)
        spots = [0.0 if lone else pair_spots[i] for i in range(len(env.robots))]
    spots = tuple(s if i in ants else None for i, s in enumerate(spots))
    options = sled_gaits(gaits, hip_offsets=hip_offsets)
    if fine is None:
        fine = gate and not lone
    if fine:
        # The slow sled gait straight ahead (as it is or mirrored) beside the fast gaits: a push of a
        # few centimetres per macro for the last of the way.
        options += [(ANT_SLED_GAIT, ANT_SLED_GAIT_TURNS, mirrored) for mirrored in (False, True)]
    score = AntPushScore(spots, approach=approach, walk_period=walk_period, ends=turning_goals)
    rest = getattr(env, "rest", None) is not None
    scales = [float(a) * float(action_scale) for a in amplitudes]

    def candidates(e: BarPushEnv) -> list:
        macros = ant_gait_macros(e, ants, options, steps=steps, idle=rest)
        moving = [m for m in macros if any(g is not None for g in m.gaits)]
        played = [m if scale == 1.0 else ScaledMacro(m, scale) for scale in scales for m in moving]
        if rest:  # every ant still, once (its scale does not matter)
            played.append(AntGaitMacro([None] * len(e.robots), steps))
        return played

    return PushPlanner(env, candidates, beam=beam, score=score, stop_on_success=rest)


def search_sled_gait(
    env: BarPushEnv, *, ants: Sequence[int], seed: int, iterations: int, population: int = 16,
    elite: int = 4, steps: int = 160, episodes: Sequence[int] = (100, 101), scale: float = 1.0,
) -> tuple[np.ndarray, int, float]:
    """Cross-entropy search for the open-loop gait that, played by the ants ``ants`` at once (the
    others inert) from the task's start, moves the bar furthest along +y in ``steps`` env steps.

    ``env`` is the task with ``terminate_on_success=False``. The search starts from
    :data:`ANT_PUSH_GAIT` in the best of its 4 quarter turns and keeps that turn. A gait that
    flips a pushing ant scores -1 m. ``scale`` multiplies every action (the hierarchy's 0.6: a
    gait for weaker pushers). Returns the best gait, its quarter turns and its mean push (m, over
    the seeded episodes ``episodes``).
    """
    ants = list(ants)
    idle = np.zeros(ANT_ACTION_DIM)

    def push(params: np.ndarray, turns: int) -> float:
        moved = []
        for episode in episodes:
            env.reset(seed=episode)
            start = env.bar_pose()[1]
            for k in range(steps):
                action = scale * turn_ant_action(ant_gait(params, k * env.dt), turns)
                *_, infos = env.step({
                    agent: action if i in ants else idle for i, agent in enumerate(env.possible_agents)
                })
            flipped = any(infos[env.possible_agents[i]]["flipped"] for i in ants)
            moved.append(-1.0 if flipped else float(env.bar_pose()[1] - start))
        return float(np.mean(moved))

    rng = np.random.default_rng(seed)
    starts = [push(ANT_PUSH_GAIT, k) for k in range(4)]
    turns = int(np.argmax(starts))
    mean, std = ANT_PUSH_GAIT.copy(), np.full(ANT_GAIT_SIZE, 0.3)
    std[0] = 0.5
    best, best_push = ANT_PUSH_GAIT.copy(), starts[turns]
    for _ in range(iterations):
        candidates = mean + std * rng.standard_normal((population, ANT_GAIT_SIZE))
        candidates[:, 0] = np.clip(candidates[:, 0], 0.2, 6.0)
        pushes = np.array([push(c, turns) for c in candidates])
        if pushes.max() > best_push:
            best_push, best = float(pushes.max()), candidates[int(pushes.argmax())].copy()
        top = candidates[np.argsort(pushes)[-elite:]]
        mean, std = top.mean(axis=0), top.std(axis=0) + 0.03
    return best, turns, best_push
