"""Planning over pushes on copies of the simulator state: the macros of the Fetch arms, the
hold and scaled macros, and :class:`PushPlanner`, the search behind ``experiments/bar_planner.py``."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from coopskill_envs.scripted.pushers import (
    ARM_CLEARANCE,
    ARM_PUSH_HEIGHT,
    ARM_PUSH_INSET,
    ARM_PUSH_STEP,
    FINGER_HALF_THICKNESS,
    travel_height,
    zero_actions,
)
from coopskill_envs.tasks.bar import BarPushEnv

# ----------------------------------------------------------------------------------------------
# Planning over pushes on copies of the simulator state
# ----------------------------------------------------------------------------------------------
#: Steps one macro may last at most, env steps (1.6 s on the arm task).
MACRO_STEP_LIMIT = 40
#: Steps an arm may take to get to its contact point before its push is given up, env steps: from
#: anywhere in the workspace it gets there in under 10.
ARM_APPROACH_LIMIT = 15


@dataclass(frozen=True)
class ArmPush:
    """One push of one Fetch arm on the bar, the unit that :class:`PushPlanner` searches over."""

    along: float
    """Contact point's distance from the bar centre along the bar, toward the arm's own end (the
    end nearer its base), metres; negative values lie on the other arm's half."""
    side: int
    """+1: from the bar's side away from the goal, pushing toward it; -1: from the goal side,
    pulling the bar back."""
    distance: float | None
    """Travel of the contact point along the push, metres; ``None``: until the arm's end reaches
    the goal end's line (the scripted pusher's rule, :func:`arm_pusher_action`)."""
    axial: bool = False
    """Push the face of the arm's own end along the bar's axis, toward the other end (``along``
    and ``side`` unused), instead of the bar's side along its normal."""
    press: float | None = None
    """Press down on the bar's top this far across its centre line (toward the push), metres, and
    drag it at full speed, instead of pushing its side (``None``)."""


class _ArmPushRunner:
    """Closed-loop execution of one :class:`ArmPush`: over the bar to behind its contact point,
    down, then along the bar's normal; every step reads the bar's pose anew."""

    def __init__(self, env: BarPushEnv, index: int, push: ArmPush) -> None:
        self.index, self.push = index, push
        self.start: float | None = None
        self.done = False
        self.approach_steps = 0

    def _give_up(self) -> bool:
        """Count one approach step; True (and done) once the contact point is out of reach."""
        self.approach_steps += 1
        self.done = self.approach_steps > ARM_APPROACH_LIMIT
        return self.done

    def _frame(self, env: BarPushEnv):
        robot = env.robots[self.index]
        bar = env.bar_ends()
        own = int(np.argmin(np.linalg.norm(bar - robot.base_pos[:2], axis=1)))
        centre = bar.mean(axis=0)
        toward_end = (bar[own] - centre) / np.linalg.norm(bar[own] - centre)
        normal = np.array([-toward_end[1], toward_end[0]])
        if float((env.goal_pose[:2] - centre) @ normal) < 0.0:
            normal = -normal
        return robot, bar, own, centre, toward_end, normal

    def _geometry(self, env: BarPushEnv, centre, toward_end, toward_goal):
        """(push direction, contact point, the direction across the push, the distance from the
        contact point at which the gripper link's centre touches the bar)."""
        push = self.push
        if push.axial:
            contact = centre + 0.5 * env.bar.length * toward_end
            return -toward_end, contact, toward_goal, FINGER_HALF_THICKNESS
        normal = push.side * toward_goal
        contact = centre + push.along * toward_end
        return normal, contact, toward_end, env.bar.width / 2.0 + FINGER_HALF_THICKNESS

    def action(self, env: BarPushEnv) -> np.ndarray:
        from coopskill_envs.robots.fetch import FETCH_ACTION_SCALE

        if self.done:
            return np.zeros(3)
        robot, bar, own, centre, toward_end, toward_goal = self._frame(env)
        push = self.push
        normal, contact, lateral, face_offset = self._geometry(env, centre, toward_end, toward_goal)
        height = ARM_PUSH_HEIGHT
        gripper = env.data.xpos[robot._gripper_body].copy()
        offset = gripper[:2] - contact
        behind = float(offset @ normal) <= -face_offset + 0.005
        aligned = abs(float(offset @ lateral)) <= 0.02
        low = gripper[2] <= height + 0.01
        progress = float(contact @ normal)
        if self.start is not None:
            if push.distance is None:
                remaining = float((env.goal_ends()[own] - bar[own]) @ normal)
                self.done = remaining <= 0.003
            else:
                remaining = push.distance - (progress - self.start)
                self.done = remaining <= 0.0
            if self.done:
                return np.zeros(3)
            step = min(ARM_PUSH_STEP, remaining)
            advance = (step - face_offset) - float(offset @ normal)
            target = np.append(gripper[:2] + advance * normal, height)
        elif behind and aligned and low:
            self.start = progress
            return self.action(env)
        elif self._give_up():
            return np.zeros(3)
        elif behind and aligned:
            target = np.append(contact - normal * (face_offset + ARM_CLEARANCE), height)
        elif gripper[2] < travel_height(robot) - 0.01:
            # Up, and off the bar on the side the fingers are on: never through it.
            side = offset @ normal if push.axial else offset @ toward_goal
            away = math.copysign(1.0, float(side)) * (normal if push.axial else toward_goal)
            target = np.append(gripper[:2] + 0.02 * away, travel_height(robot))
        else:
            target = np.append(contact - normal * (face_offset + ARM_CLEARANCE), travel_height(robot))
        delta = robot.target_in_base_frame(target) - robot.target_in_base_frame(gripper)
        return np.clip(delta / FETCH_ACTION_SCALE, -1.0, 1.0)


class _ArmPressRunner(_ArmPushRunner):
    """Closed-loop execution of an :class:`ArmPush` with ``press``: over the bar's top at the contact
    point (``press`` metres across the bar's centre line, toward the push), down onto it as far as
    the workspace lets the gripper go, then along the push direction while pressing (dragging,
    tipping or rolling the bar)."""

    def action(self, env: BarPushEnv) -> np.ndarray:
        from coopskill_envs.robots.fetch import FETCH_ACTION_SCALE

        if self.done:
            return np.zeros(3)
        robot, bar, own, centre, toward_end, toward_goal = self._frame(env)
        push = self.push
        normal = push.side * toward_goal
        point = centre + push.along * toward_end + push.press * normal
        gripper = env.data.xpos[robot._gripper_body].copy()
        floor = robot._base[2] + robot.workspace_low[2]
        if self.start is None:
            if self._give_up():
                return np.zeros(3)
            over = np.linalg.norm(gripper[:2] - point) <= 0.01
            if over and gripper[2] <= env.bar_rest_height + env.bar.height + 0.03:
                self.start = 0
            travel = travel_height(robot)
            target = np.append(point, floor if over else travel)
            if not over and gripper[2] < travel - 0.01:
                target = np.append(gripper[:2], travel)
        else:
            self.start += 1
            self.done = self.start * FETCH_ACTION_SCALE > push.distance + 1e-9
            target = np.append(gripper[:2] + FETCH_ACTION_SCALE * normal, floor)
        delta = robot.target_in_base_frame(target) - robot.target_in_base_frame(gripper)
        return np.clip(delta / FETCH_ACTION_SCALE, -1.0, 1.0)


def arm_push_reachable(env: BarPushEnv, index: int, push: ArmPush, *, margin: float = 0.01) -> bool:
    """Whether the gripper target behind ``push``'s contact point (bar as it is now) lies within
    the arm's workspace in x-y, up to ``margin`` (m): pushes the arm cannot get behind are not
    worth simulating."""
    runner = _ArmPushRunner(env, index, push)
    robot, _, _, centre, toward_end, toward_goal = runner._frame(env)
    normal, contact, _, face = runner._geometry(env, centre, toward_end, toward_goal)
    if push.press is not None:
        face, contact = -ARM_CLEARANCE - push.press, contact
    point = np.append(contact - (face + ARM_CLEARANCE) * normal, 0.0)
    local = robot.target_in_base_frame(point)[:2]
    low, high = robot.workspace_low[:2] - margin, robot.workspace_high[:2] + margin
    return bool(np.all((low <= local) & (local <= high)))


class ArmMacro:
    """Every arm's push at once (``None``: that arm holds still, zero action), until all are done."""

    def __init__(self, pushes: Sequence[ArmPush | None]) -> None:
        self.pushes = tuple(pushes)

    def runner(self, env: BarPushEnv):
        runners = [
            None if p is None else (_ArmPushRunner if p.press is None else _ArmPressRunner)(env, i, p)
            for i, p in enumerate(self.pushes)
        ]

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            actions = {
                agent: np.zeros(3) if r is None else r.action(env)
                for agent, r in zip(env.possible_agents, runners)
            }
            return actions, all(r is None or r.done for r in runners)

        return act

    def __repr__(self) -> str:
        return f"ArmMacro({self.pushes})"


def arm_macros(env: BarPushEnv, arms: Sequence[int], *, press: bool = True) -> list[ArmMacro]:
    """The candidate macros of :class:`PushPlanner` for the arms ``arms`` (the others idle).

    One arm: every reachable push among contact points from its end to the other end, from either
    side (pivoting about an end, pulling back from the far side, pushing nearest the centre), of
    several lengths; pushes of its end face along the axis; and, with
    ``press``, presses on the bar's top dragged toward or away from the goal. Both arms: both push
    from the near side at once, each by its own length (0: idle), 0.08 m in from its end (35), or
    one pushes its end face along the axis by 1, 2 or 4 cm while the other holds (6).
    """
    half = env.bar.length / 2.0
    lengths = (0.01, 0.03, 0.06, 0.12, None)
    if len(arms) == 1:
        (arm,) = arms
        alongs = np.round(np.linspace(half - 0.02, -half + 0.02, 9), 4)
        # (Pushes near the bar's top edge, tried on v0, moved it as these do, within 1 %.)
        pushes = [
            ArmPush(float(along), side, distance)
            for along in alongs for side in (1, -1) for distance in lengths
            if not (side < 0 and distance is None)
        ]
        pushes += [ArmPush(half, 1, d, axial=True) for d in lengths[:-1]]
        if press:
            pushes += [
                ArmPush(float(along), side, distance, press=across)
                for along in alongs for side in (1, -1) for distance in (0.05, 0.1, 0.2)
                for across in (0.0, 0.02)
            ]
        macros = []
        for push in pushes:
            if arm_push_reachable(env, arm, push):
                joint = [None] * len(env.robots)
                joint[arm] = push
                macros.append(ArmMacro(joint))
        return macros
    along = half - ARM_PUSH_INSET
    options = [None, *(ArmPush(along, 1, d) for d in lengths)]
    pairs = [ArmMacro(pair) for pair in itertools.product(options, repeat=2) if pair != (None, None)]
    # One arm pushes its end face along the axis, the other holds: the only way to move the bar
    # along its own length, which side pushes do not control.
    axial = [
        ArmMacro([ArmPush(half, 1, d, axial=True) if i == arm else None for i in range(2)])
        for arm in range(2) for d in (0.01, 0.02, 0.04)
    ]
    return pairs + axial


class ScaledMacro:
    """A macro whose every action is multiplied by ``scale``: a robot that answers its commands
    at a fraction of their size (the hierarchy's action scale), for the planners' margin."""

    def __init__(self, macro, scale: float) -> None:
        self.macro, self.scale = macro, scale

    def runner(self, env: BarPushEnv):
        act = self.macro.runner(env)

        def scaled(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            actions, done = act(env)
            return {agent: self.scale * np.asarray(a) for agent, a in actions.items()}, done

        return scaled

    def __repr__(self) -> str:
        return f"ScaledMacro({self.macro!r}, {self.scale})"


class HoldMacro:
    """Every robot holds still (zero action) for ``steps`` env steps: lets a bar that must end at
    rest (``BarPushEnv.rest``) settle on the goal, and keeps it there."""

    def __init__(self, steps: int = 5) -> None:
        self.steps = steps

    def runner(self, env: BarPushEnv):
        count = [0]

        def act(env: BarPushEnv) -> tuple[dict[str, np.ndarray], bool]:
            count[0] += 1
            return zero_actions(env), count[0] > self.steps

        return act

    def __repr__(self) -> str:
        return f"HoldMacro({self.steps})"


@dataclass
class PlanResult:
    """One planned episode."""

    success: bool
    """The task's success at the episode's last step (with termination on, the step it ended)."""
    success_once: bool
    """The task's success at some step (the one at which the task ends the episode by default)."""
    info: dict
    """The first agent's final info."""
    steps: int
    """Env steps of the episode."""
    simulated_steps: int
    """Env steps simulated on the scratch copy while planning."""
    macros: list
    """The macros executed, in order."""
    first_success_step: int | None = None
    """The env step (1-based) of the first success, ``None`` if none."""


class PushPlanner:
    """Receding-horizon search over macros on a scratch copy of the env's simulator state.

    At each decision it copies the real env's `MjData` into a scratch env of the same task (no
    termination, no truncation), runs every candidate macro there to its end (at most
    :data:`MACRO_STEP_LIMIT` steps and never past the episode's end), scores the outcome by
    ``bar distance / position tolerance + heading error / heading tolerance`` (a success on any
    step wins outright), and with ``beam > 0`` also runs every candidate after each of the
    ``beam`` best, scoring a first macro by the best of its continuations. The chosen macro then
    runs closed-loop on the real env. The robots act only through ``env.step`` actions.

    Args:
        env: the task env to plan for (the real one).
        candidates: ``candidates(env) -> macros``, each with ``runner(env) -> act``, where
            ``act(env) -> (actions, done)``.
        beam: number of first macros whose continuations are searched (0: one macro ahead).
        score: ``score(env, info) -> float`` of a macro's outcome, lower is better, from the
            scratch env and its first agent's info (``None``: the distance and heading score
            above; :class:`AntPushScore` for the ants, whose pushes must first walk to the bar).
        stop_on_success: end the running macro at a success step on the real env and choose
            again (the hold, tried first, then keeps a bar at rest on the goal); False: every
            chosen macro runs to its end.
    """

    def __init__(
        self, env: BarPushEnv, candidates, *, beam: int = 0,
        score: Callable[[BarPushEnv, dict], float] | None = None, stop_on_success: bool = False,
    ) -> None:
        self.env = env
        self.stop_on_success = bool(stop_on_success)
        self.candidates = candidates
        self.beam = int(beam)
        self.score = score
        kwargs = dict(env._ezpickle_kwargs)
        kwargs.update(terminate_on_success=False, max_cycles=10**9, render_mode=None)
        self.scratch = type(env)(**kwargs)
        self.simulated_steps = 0

    def _copy_into_scratch(self, data: mujoco.MjData, cycle: int, impulse: np.ndarray) -> None:
        s = self.scratch
        mujoco.mj_copyData(s.data, s.model, data)
        s._cycle, s._impulse[:] = cycle, impulse
        s._warning_counts = s._instability_warning_count()
        s.agents = list(s.possible_agents)

    def _simulate(self, macro, steps_left: int) -> tuple[float, int]:
        """Run ``macro`` on the scratch env from its state; (score, steps), -inf on a success."""
        s = self.scratch
        act = macro.runner(s)
        info, steps = None, 0
        while steps < min(MACRO_STEP_LIMIT, steps_left):
            actions, done = act(s)
            if done:
                break
            *_, infos = s.step(actions)
            info = infos[s.possible_agents[0]]
            steps += 1
            self.simulated_steps += 1
            if info["is_success"]:
                return -math.inf, steps
            if info["physics_unstable"]:
                return math.inf, steps
        if info is None:
            return math.inf, steps
        return self._score(info), steps

    def _score(self, info: dict) -> float:
        if self.score is not None:
            return self.score(self.scratch, info)
        return (info["bar_distance"] / self.env.position_tolerance
                + info["heading_error"] / self.env.heading_tolerance)

    def choose(self):
        """The macro to run next from the real env's state (``None``: no candidate)."""
        env = self.env
        steps_left = env.max_cycles - env._cycle
        macros = list(self.candidates(env))
        if getattr(env, "rest", None) is not None:
            # First: a bar at rest on the goal is then kept there at the cost of one step.
            macros.insert(0, HoldMacro())
        state = (mujoco.MjData(env.model), env._cycle, env._impulse.copy())
        mujoco.mj_copyData(state[0], env.model, env.data)
        first = []
        for macro in macros:
            self._copy_into_scratch(*state)
            score, steps = self._simulate(macro, steps_left)
            if score == -math.inf:
                return macro
            after = None
            if self.beam and steps:
                after = (mujoco.MjData(env.model), self.scratch._cycle, self.scratch._impulse.copy())
                mujoco.mj_copyData(after[0], env.model, self.scratch.data)
            first.append((score, steps, macro, after))
        if not first:
            return None
        first.sort(key=lambda item: item[0])
        best_score, best = first[0][0], first[0][2]
        for _, steps, macro, after in first[: self.beam]:
            if after is None or steps_left - steps <= 0:
                continue
            self._copy_into_scratch(*after)
            for follow in self.candidates(self.scratch):
                self._copy_into_scratch(*after)
                value, _ = self._simulate(follow, steps_left - steps)
                if value < best_score:
                    best_score, best = value, macro
        return best

    def run_episode(self, *, seed: int) -> PlanResult:
        env = self.env
        env.reset(seed=seed)
        self.scratch.reset(options={"bar": env.bar_pose(), "goal": env.goal_pose})
        self.simulated_steps = 0
        info, steps, executed, once, first = {}, 0, [], False, None
        while env.agents:
            macro = self.choose()
            if macro is None:
                break
            executed.append(macro)
            act = macro.runner(env)
            moved = 0
            while env.agents and moved < MACRO_STEP_LIMIT:
                actions, done = act(env)
                if done:
                    break
                *_, infos = env.step(actions)
                info = infos[env.possible_agents[0]]
                once |= bool(info["is_success"])
                steps += 1
                moved += 1
                if once and first is None:
                    first = steps
                if self.stop_on_success and info["is_success"]:
                    break
            if not moved:  # the chosen macro does nothing from here: hold still to the end
                while env.agents:
                    *_, infos = env.step(zero_actions(env))
                    info = infos[env.possible_agents[0]]
                    steps += 1
        return PlanResult(
            success=bool(info.get("is_success", False)), success_once=once, info=info, steps=steps,
            simulated_steps=self.simulated_steps, macros=executed, first_success_step=first,
        )
