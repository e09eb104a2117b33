"""The bar that the bar-push tasks move: its model, goal pose, success rule and contact bookkeeping.

Both bar-push tasks (:mod:`~coopskill_envs.tasks.two_ant_bar_push`,
:mod:`~coopskill_envs.tasks.two_manipulator_bar_push`) subclass :class:`BarPushEnv`; they differ in
the arena, the robots and the numbers, not in the rules.

## The bar's heading and the goal view
A bar is a box whose long axis is its local x axis. Its *heading* is the angle of that axis in the
world x-y plane. A bar turned by pi is the same bar in the same place, so headings are only defined
modulo pi, and the goal view encodes the heading by its **doubled angle**:

    goal = (x, y, cos 2*heading, sin 2*heading)

which is continuous, the same for ``heading`` and ``heading + pi``, and lets HER relabel goals
without a seam at +-pi/2. The heading error between two goals is half the angle between their
doubled-angle vectors, in ``[0, pi/2]``.

## At rest on the goal (v2 tasks)
With a :class:`RestRule` (``BarPushEnv(rest=...)``) success also needs the bar **at rest**: the
speed of its centre in the floor plane at most ``max_speed`` and its yaw rate at most
``max_yaw_rate`` in magnitude, as ManiSkill's ``is_static``. A bar that passes through the goal
pose no longer succeeds; one that stops on it does. The goal view then carries the bar's
velocities, so that ``compute_reward`` stays exactly the env's reward:

    achieved = (x, y, cos 2*heading, sin 2*heading, vx, vy, yaw rate)
    desired  = (x, y, cos 2*heading, sin 2*heading, 0, 0, 0)

The desired view's velocity entries are zero and ``compute_reward`` ignores them (a relabelled
goal that came from a moving bar still asks for rest). Without a rule (the v1 tasks) the goal view
is the pose alone and nothing changes.

## Goals that need two different pushes (v2 tasks)
With :class:`TurnGoals` (``BarPushEnv(goals=...)``) each goal advances each end of the bar along
the push direction by an amount in ``end_advance``, the two amounts differing by
``length * sin(turn)`` for a heading change ``turn`` whose magnitude is in ``heading_change``:
both ends always travel, never by the same amount. Without it (the v1 tasks) the goal centre lies
``goal_distance`` ahead and the heading changes by at most ``goal_heading_range``.

## A free bar or a sled
By default the bar is a free body resting on its support with contact friction. With
``BarConfig.sled`` it is a sled: two slide joints along the world x and y, so that it can neither
turn nor tip, with the support's friction as each joint's dry friction (``frictionloss``,
``friction * mass * g``) and the box floating just above the floor. Nothing pressing on it or
lifting it changes that friction, and its heading, set at reset, is the one its features report.
With ``BarConfig.turn_friction`` the sled also turns: a third joint, a hinge about the vertical
through its centre (``bar_yaw``), with that dry friction torque. Each joint resists on its own, so
a push anywhere but near the centre turns it about its centre rather than sliding it (a push at
distance ``a`` from the centre slides it only while ``a`` is below about ``turn_friction`` over the
slides' friction), and two pushes at its ends slide it by their mean and turn it by their
difference. ``BarConfig.yaw_inertia`` sets its moment of inertia about that hinge (a small one: a
push at one end turns it and moves its centre little), ``BarConfig.turn_limit`` gives the hinge
stops, and ``BarConfig.span_clearance`` makes the bar a gate: a post at each end and a beam
between their tops high enough for an ant to walk under (its ends are then its only pushing
surfaces). The ant task's v2 (``TwoAntBarPushEnv``) uses all but the stops.

## Contact impulse
Each robot's push on the bar is measured by a MuJoCo ``contact`` sensor (robot subtree against the
bar body, ``reduce="netforce"``): the net contact force (normal plus friction) that the robot
exerts on the bar, computed in C at every physics step. The sensor keeps its last ``frame_skip``
values in MuJoCo's sensor history buffer, so after each env step the impulse of that step is
``sum(|force|) * timestep`` over every physics step, exact at the physics rate, without a Python
loop over substeps (brief kicks of a few milliseconds count in full).
``contact_impulse_share`` is each robot's fraction of the team's impulse so far (0 before any
contact): a share near 1 for one robot means that robot moved the bar alone. Every agent's info
also carries the whole team's, ``contact_impulse_shares`` (in agent order), so that a single
info (a goal env's, or the first agent's) holds the cooperation diagnostic.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import mujoco
import numpy as np

from coopskill_envs.core.checks import check_non_negative, check_positive, check_range
from coopskill_envs.core.errors import ResetOptionError
from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.multi_robot_env import MultiRobotEnv
from coopskill_envs.core.reset_checks import real_array
from coopskill_envs.core.robot import OBJECT_CONAFFINITY, WORLD_COLLISION_BIT, Robot, SensingGather

#: Length of the goal view: bar centre x-y, then cos and sin of twice the heading.
BAR_GOAL_SIZE = 4
#: Length of the goal view with a rest rule: the pose view, then the centre's x-y velocity and the
#: yaw rate.
BAR_RESTING_GOAL_SIZE = 7
#: Length of the task part of each agent's observation (see :meth:`BarPushEnv._task_observation`).
BAR_OBSERVATION_SIZE = 17
# Layout of BarPushEnv._bar_features: centre, axis, velocity, yaw rate, doubled-angle heading,
# then the local -x end (A) and +x end (B).
(_F_X, _F_Y, _F_UX, _F_UY, _F_VX, _F_VY, _F_YAW_RATE, _F_COS2, _F_SIN2,
 _F_AX, _F_AY, _F_BX, _F_BY) = range(13)
_NFEATURES = 13
_GOAL_FEATURES = np.array([_F_X, _F_Y, _F_COS2, _F_SIN2])
_RESTING_GOAL_FEATURES = np.array([_F_X, _F_Y, _F_COS2, _F_SIN2, _F_VX, _F_VY, _F_YAW_RATE])
_ZERO_LIST = [0.0]
_BAR_COLOR = [0.85, 0.55, 0.2, 1.0]
_GOAL_COLOR = [0.2, 0.8, 0.3, 0.35]
#: Contact sensor settings: data = force only (bit 1), reduce = netforce (3), one slot.
_CONTACT_DATA_FORCE = 1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE)
_CONTACT_REDUCE_NETFORCE = 3
#: Gap between a sled and the floor, metres: its friction is its joints', not a contact's.
SLED_CLEARANCE = 0.002
#: Rounding allowance of the start-solved check of a given goal (the pose goes through a quaternion).
_SOLVED_SLACK = 1e-9


@dataclass(frozen=True)
class BarConfig:
    """The bar's physical knobs."""

    length: float
    """Length of the bar along its long axis, metres."""
    width: float
    """Extent across the long axis, horizontal, metres."""
    height: float
    """Vertical extent, metres."""
    mass: float
    """Mass, kg (uniform density)."""
    friction: float
    """Sliding friction coefficient of the bar against everything it touches (the bar's geom has
    contact priority, so this value is used rather than the other geom's)."""
    sled: bool = False
    """True: the bar slides on two slide joints along the world x and y axes and cannot tip (nor
    turn, unless ``turn_friction`` is set; its heading is set at reset); False: a free body."""
    turn_friction: float | None = None
    """A sled only: ``None``, it cannot turn; else it also turns about its centre on a vertical
    hinge whose dry friction torque this is, N m."""
    span_clearance: float | None = None
    """``None``: a box. Else the bar is a gate: a post at each end (``post_length`` along the
    long axis, the full width and height) and a beam between their tops whose underside is this
    high above the floor, metres (an ant walks under it, so nothing pushes the bar between its
    posts). ``height`` is then the gate's overall height; the mass is shared by volume."""
    post_length: float = 0.5
    """A gate's post length along the long axis, metres."""
    turn_limit: float | None = None
    """A turning sled only: ``None``, it turns freely; else its heading stays within this many
    radians of 0 either way (the hinge's stops)."""
    yaw_inertia: float | None = None
    """A turning sled only: ``None``, the boxes' own inertia; else its moment of inertia about the
    vertical through its centre, kg m^2 (its mass sits near the centre: a push at one end then
    mostly turns it, and moves its centre little)."""

    def __post_init__(self) -> None:
        for name in ("length", "width", "height", "mass"):
            check_positive(f"bar_{name}", getattr(self, name))
        check_non_negative("bar_friction", self.friction)
        if self.turn_friction is not None:
            if not self.sled:
                raise ValueError(
                    f"bar turn_friction is a sled's (sled=True), got turn_friction="
                    f"{self.turn_friction!r} on a free bar (sled=False)"
                )
            check_non_negative("bar turn_friction (N m)", self.turn_friction)
        if self.yaw_inertia is not None:
            if self.turn_friction is None:
                raise ValueError(
                    f"bar yaw_inertia is a turning sled's (turn_friction set), got "
                    f"yaw_inertia={self.yaw_inertia!r} with turn_friction=None"
                )
            check_positive("bar yaw_inertia (kg m^2)", self.yaw_inertia)
        if self.span_clearance is not None:
            check_positive("bar span_clearance (m)", self.span_clearance)
            check_positive("bar post_length (m)", self.post_length)
            if not self.span_clearance < self.height or not 2 * self.post_length < self.length:
                raise ValueError(
                    f"a gate needs span_clearance < height and 2 post_length < length, got "
                    f"span_clearance={self.span_clearance}, height={self.height}, "
                    f"post_length={self.post_length}, length={self.length} (m)"
                )
        if self.length <= max(self.width, self.height):
            raise ValueError(
                f"bar_length ({self.length} m) must exceed bar_width ({self.width} m) and "
                f"bar_height ({self.height} m), so that the bar has a long axis"
            )

    @property
    def half_size(self) -> list[float]:
        return [self.length / 2.0, self.width / 2.0, self.height / 2.0]

    @property
    def post_spot(self) -> float:
        """A gate's post centre, as a fraction of the half-length out from the bar's centre."""
        return 1.0 - self.post_length / self.length

    def boxes(self) -> list[tuple[list[float], list[float], float]]:
        """The bar's boxes as ``(centre in the bar's frame, half sizes, mass)``: the one box, or a
        gate's two posts and its beam."""
        if self.span_clearance is None:
            return [([0.0, 0.0, 0.0], self.half_size, self.mass)]
        half_length, half_width, half_height = self.half_size
        post = [self.post_length / 2.0, half_width, half_height]
        beam = [half_length - self.post_length, half_width, (self.height - self.span_clearance) / 2.0]
        volumes = [8.0 * math.prod(post), 8.0 * math.prod(post), 8.0 * math.prod(beam)]
        masses = [self.mass * v / sum(volumes) for v in volumes]
        along = half_length - self.post_length / 2.0
        return [
            ([-along, 0.0, 0.0], post, masses[0]), ([along, 0.0, 0.0], post, masses[1]),
            ([0.0, 0.0, half_height - beam[2]], beam, masses[2]),
        ]


def heading_features(heading: np.ndarray | float) -> np.ndarray:
    """``(..., 2)`` = cos and sin of twice ``heading`` (radians): the modulo-pi heading code."""
    heading = np.asarray(heading, dtype=np.float64)
    return np.stack((np.cos(2.0 * heading), np.sin(2.0 * heading)), axis=-1)


def heading_offset(start_heading: float, heading: float) -> float:
    """``heading - start_heading`` modulo pi, in ``[-pi/2, pi/2)`` radians: how far a bar turned
    from one pose's heading to another's (a bar's heading is meaningful modulo pi)."""
    return (heading - start_heading + 0.5 * math.pi) % math.pi - 0.5 * math.pi


def doubled_angle_error(ac, as_, dc, ds, *, atan2=np.arctan2):
    """Half the angle between the doubled-angle vectors ``(ac, as_)`` and ``(dc, ds)``: the heading
    error modulo pi, in ``[0, pi/2]`` radians.

    The one formula for goal views in numpy (:func:`heading_error`) and for the infos' Python
    floats (``atan2=math.atan2``, far cheaper on a float; the two may round differently).
    """
    return 0.5 * abs(atan2(as_ * dc - ac * ds, ac * dc + as_ * ds))


def planar_distance(ax, ay, dx, dy, *, hypot=np.hypot):
    """Distance between the x-y points ``(ax, ay)`` and ``(dx, dy)``, metres; as
    :func:`doubled_angle_error`, one formula for arrays and (``hypot=math.hypot``) floats."""
    return hypot(ax - dx, ay - dy)


def heading_error(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """Heading difference modulo pi, in ``[0, pi/2]`` radians, of two ``(..., 4)`` goal views."""
    a = np.asarray(achieved_goal, dtype=np.float64)
    d = np.asarray(desired_goal, dtype=np.float64)
    return doubled_angle_error(a[..., 2], a[..., 3], d[..., 2], d[..., 3])


def centre_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """Distance between the bar centres of two ``(..., 4)`` goal views, metres."""
    a = np.asarray(achieved_goal, dtype=np.float64)
    d = np.asarray(desired_goal, dtype=np.float64)
    return planar_distance(a[..., 0], a[..., 1], d[..., 0], d[..., 1])


def pose_reached(
    ax, ay, ac, as_, dx, dy, dc, ds, *, squared_tolerance: float, cos_double_tolerance: float,
    sqrt=np.sqrt,
):
    """The success test on the components of an achieved and a desired goal view.

    Only ``+ - * sqrt <=`` on float64, each correctly rounded, so Python floats (with
    ``sqrt=math.sqrt``, which costs far less than numpy's on a float) and numpy arrays give the same
    answer bit for bit (the env tests floats, :meth:`BarPushEnv.compute_reward` arrays). The heading
    error is <= ``tol`` exactly when the doubled-angle vectors are at most ``2 tol`` apart, i.e.
    when their cosine is >= ``cos(2 tol)``.
    """
    ex, ey = ax - dx, ay - dy
    close = ex * ex + ey * ey <= squared_tolerance
    dot = ac * dc + as_ * ds
    aligned = dot >= cos_double_tolerance * sqrt((ac * ac + as_ * as_) * (dc * dc + ds * ds))
    return close & aligned


@dataclass(frozen=True)
class RestRule:
    """When the bar counts as at rest, for a success that must be earned (ManiSkill's
    ``is_static``): a bar moving through the goal pose does not succeed."""

    max_speed: float
    """Largest speed of the bar's centre in the floor plane, m/s."""
    max_yaw_rate: float
    """Largest magnitude of the bar's rate of turn about the vertical, rad/s."""

    def __post_init__(self) -> None:
        check_positive("rest max_speed (m/s)", self.max_speed)
        check_positive("rest max_yaw_rate (rad/s)", self.max_yaw_rate)


def at_rest(vx, vy, yaw_rate, *, rule: RestRule):
    """Whether a bar with centre velocity ``(vx, vy)`` (m/s) and ``yaw_rate`` (rad/s) is at rest.

    Only ``* + <=`` on float64, so Python floats and numpy arrays give the same answer bit for bit
    (the env tests floats, :meth:`BarPushEnv.compute_reward` arrays), as :func:`pose_reached`.
    """
    slow = vx * vx + vy * vy <= rule.max_speed * rule.max_speed
    steady = yaw_rate * yaw_rate <= rule.max_yaw_rate * rule.max_yaw_rate
    return slow & steady


@dataclass(frozen=True)
class TurnGoals:
    """Goal poses that need two different pushes: both ends of the bar advance, by amounts that
    differ, so that the bar turns.

    The two ends' advances along the push direction (the start heading's normal toward the goal
    side) are drawn uniformly over the pairs in ``end_advance`` whose difference ``d`` gives a
    heading change ``asin(d / length)`` in ``heading_change``, either way: area-uniform over that
    region, so that no pose (no corner of the region) gathers the goals.
    """

    heading_change: tuple[float, float]
    """``(min, max)`` magnitude of the goal's heading change from the start heading, radians."""
    end_advance: tuple[float, float]
    """``(min, max)`` travel of each end of the bar along the push direction, metres."""

    def __post_init__(self) -> None:
        _, high = check_range("goals heading_change (rad)", self.heading_change, minimum=0.0)
        if high >= math.pi / 2:
            raise ValueError(
                f"goals heading_change must stay below pi/2 rad (headings are modulo pi), got "
                f"{self.heading_change!r}"
            )
        check_range("goals end_advance (m)", self.end_advance, minimum=0.0)

    def check_fits(self, length: float) -> None:
        """ValueError unless the largest heading change leaves room for both ends in
        ``end_advance`` on a bar of ``length`` metres (their advances differ by
        ``length * sin(turn)``)."""
        low, high = self.end_advance
        spread = length * math.sin(self.heading_change[1])
        if high - low < spread:
            raise ValueError(
                f"goals end_advance {self.end_advance!r} m is too narrow for a heading change of "
                f"{self.heading_change[1]} rad on a {length} m bar: expected max - min >= "
                f"length * sin(max heading change) = {spread:.4g} m"
            )

    def sample(
        self, rng: np.random.Generator, start: np.ndarray, *, push_direction: float, length: float
    ) -> np.ndarray:
        """A goal pose ``(x, y, heading)`` for a bar of ``length`` metres at ``start``."""
        low, high = self.end_advance
        width = high - low
        # The pairs whose difference is d fill a band of width - |d|: draw t = width - |d| with a
        # density proportional to t (inverse CDF), the sign evenly, then the lower advance.
        t_low, t_high = (width - length * math.sin(h) for h in self.heading_change[::-1])
        t = math.sqrt(rng.uniform(t_low * t_low, t_high * t_high))
        difference = (width - t) if rng.uniform() < 0.5 else -(width - t)
        lower = rng.uniform(low, high - abs(difference))
        turn = math.asin(difference / length)
        # End k advances by the centre's advance -+ (length / 2) sin(turn): a positive turn
        # (counter-clockwise) moves the local -x end further along the push direction.
        advance = lower + 0.5 * abs(difference)
        direction = start[2] + push_direction + 0.5 * turn
        distance = advance / math.cos(0.5 * turn)
        return start + np.array([
            distance * math.cos(direction), distance * math.sin(direction), turn,
        ])


def add_bar(scene: mujoco.MjSpec, bar: BarConfig, *, rest_height: float) -> None:
    """A ``bar`` body (free, or a sled on slide joints ``bar_x``, ``bar_y``, and with
    ``bar.turn_friction`` a hinge ``bar_yaw``) and a same-sized translucent ``bar_goal`` site
    (render only).

    Args:
        scene: the scene to add to.
        bar: the bar's dimensions and material.
        rest_height: height of the surface the bar rests on, metres.
    """
    body = scene.worldbody.add_body(name="bar", pos=[0.0, 0.0, rest_height + bar.height / 2.0])
    if not bar.sled:
        body.add_freejoint(name="bar_joint")
        body.add_geom(
            name="bar", type=mujoco.mjtGeom.mjGEOM_BOX, size=bar.half_size, mass=bar.mass,
            friction=[bar.friction, 0.005, 0.0001], priority=1, condim=3, rgba=_BAR_COLOR,
            contype=WORLD_COLLISION_BIT, conaffinity=OBJECT_CONAFFINITY,
        )
    else:
        # World-aligned axes: the body keeps the identity orientation, the geom carries the
        # heading. No vertical joint: the floor's friction is each slide's dry friction
        # (frictionloss), bar.friction times the bar's weight, so that nothing pressing on the bar
        # or lifting it changes it; the box floats SLED_CLEARANCE above the floor.
        weight = bar.mass * float(np.linalg.norm(scene.option.gravity))
        for name, axis in zip("xy", np.eye(3)):
            body.add_joint(
                name=f"bar_{name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis,
                frictionloss=bar.friction * weight,
            )
        if bar.turn_friction is not None:
            # After the slides: it turns about the body's origin, the bar's centre, wherever it is.
            body.add_joint(
                name="bar_yaw", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0],
                frictionloss=bar.turn_friction,
                limited=mujoco.mjtLimited.mjLIMITED_FALSE if bar.turn_limit is None
                else mujoco.mjtLimited.mjLIMITED_TRUE,
                range=[0.0, 0.0] if bar.turn_limit is None else [-bar.turn_limit, bar.turn_limit],
            )
        body.pos[2] += SLED_CLEARANCE
        if bar.yaw_inertia is not None:
            # Only the slides and the vertical hinge move it: the other two axes' inertia is unused.
            body.explicitinertial = True
            body.mass = bar.mass
            body.ipos = [0.0, 0.0, 0.0]
            body.inertia = [bar.yaw_inertia] * 3
        for k, (pos, size, mass) in enumerate(bar.boxes()):
            body.add_geom(
                name="bar" if k == 0 else f"bar_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos,
                size=size, mass=mass, friction=[bar.friction, 0.005, 0.0001], priority=1, condim=3,
                rgba=_BAR_COLOR, contype=WORLD_COLLISION_BIT, conaffinity=OBJECT_CONAFFINITY,
            )
    scene.worldbody.add_site(
        name="bar_goal", type=mujoco.mjtGeom.mjGEOM_BOX, size=bar.half_size,
        pos=[0.0, 0.0, rest_height + bar.height / 2.0], rgba=_GOAL_COLOR, group=0,
    )


def add_contact_sensor(
    scene: mujoco.MjSpec, name: str, robot_root_body: str, *, history: int
) -> None:
    """The net contact force that the subtree of ``robot_root_body`` exerts on the bar (3 numbers).

    ``history`` is the number of physics steps whose values MuJoCo keeps in ``data.history``
    (one env step's worth), so that the impulse is summed over every physics step without a
    Python loop over substeps.
    """
    sensor = scene.add_sensor(
        name=name, type=mujoco.mjtSensor.mjSENS_CONTACT,
        objtype=mujoco.mjtObj.mjOBJ_XBODY, objname=robot_root_body,
        reftype=mujoco.mjtObj.mjOBJ_BODY, refname="bar",
    )
    sensor.intprm[0] = _CONTACT_DATA_FORCE
    sensor.intprm[1] = _CONTACT_REDUCE_NETFORCE
    sensor.intprm[2] = 1
    sensor.nsample = history


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0)]


def _check_pose(name: str, value: Any) -> np.ndarray:
    pose = np.asarray(value, dtype=np.float64)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(
            f"{name} must be a finite (x, y, heading) triple, metres and radians, got {value!r}"
        )
    return pose


@dataclass(frozen=True)
class DiscRegion:
    """A disc of the floor: where the bar of a pose given in ``reset``'s options must lie."""

    radius: float
    """Radius around the origin, metres."""

    def contains(self, points: np.ndarray) -> bool:
        """Whether every ``(..., 2)`` x-y point is in the disc."""
        return bool((np.hypot(points[..., 0], points[..., 1]) <= self.radius).all())

    def __str__(self) -> str:
        return f"within {self.radius:.4g} m of the origin"


@dataclass(frozen=True)
class RectangleRegion:
    """An axis-aligned rectangle (a table top): where the bar of a pose given in ``reset``'s
    options must lie."""

    low: tuple[float, float]
    """Smallest x and y, metres."""
    high: tuple[float, float]
    """Largest x and y, metres."""

    def contains(self, points: np.ndarray) -> bool:
        """Whether every ``(..., 2)`` x-y point is in the rectangle."""
        return bool(((points >= self.low) & (points <= self.high)).all())

    def __str__(self) -> str:
        return (f"on the table (x in [{self.low[0]:.4g}, {self.high[0]:.4g}] m, y in "
                f"[{self.low[1]:.4g}, {self.high[1]:.4g}] m)")


class BarOptions(NamedTuple):
    """The bar tasks' ``reset`` options, checked: each pose ``(x, y, heading)`` or ``None``."""

    bar: np.ndarray | None
    """The bar's start pose (else the nominal one plus noise)."""
    goal: np.ndarray | None
    """The goal pose (else sampled ahead of the start)."""


class BarPushEnv(MultiRobotEnv):
    """Shared rules of the bar-push tasks; a subclass builds the arena and places the robots.

    Args:
        robots: the robots, one per agent (two).
        robot_root_bodies: full name of each robot's root body, whose subtree is the robot for
            the contact bookkeeping.
        bar: the bar.
        bar_rest_height: height of the surface the bar lies on, metres.
        bar_start: nominal start pose of the bar ``(x, y, heading)``, metres and radians.
        bar_start_noise: half-widths of the uniform noise on the start pose ``(xy, heading)``.
        push_direction: direction in which goals lie from the start centre, relative to the
            bar's start heading, radians (pi/2: straight ahead of the bar's +y side).
        goal_distance: ``(min, max)`` distance of the goal centre from the start centre, metres
            (the v1 rule; ``None`` with ``goals``).
        goal_heading_range: largest goal heading change from the start heading, radians (the v1
            rule; ``None`` with ``goals``).
        position_tolerance: success radius around the goal centre, metres.
        heading_tolerance: success bound on the heading error (modulo pi), radians.
        terminate_on_success: end the episode at the first success step.
        rest: the rest rule that success also needs (``None``: the goal pose alone, as in v1).
        goals: the v2 goal rule, :class:`TurnGoals`, instead of ``goal_distance`` and
            ``goal_heading_range``.
        **base_kwargs: the :class:`MultiRobotEnv` arguments.
    """

    #: The body an object-aware arm primitive observes (`coopskill_envs.robots.object_features`).
    pushed_object = "bar"

    def __init__(
        self,
        *,
        robots: Sequence[Robot],
        robot_root_bodies: Sequence[str],
        bar: BarConfig,
        bar_rest_height: float,
        bar_start: Sequence[float],
        bar_start_noise: tuple[float, float],
        push_direction: float,
        goal_distance: tuple[float, float] | None,
        goal_heading_range: float | None,
        position_tolerance: float,
        heading_tolerance: float,
        terminate_on_success: bool,
        rest: RestRule | None = None,
        goals: TurnGoals | None = None,
        **base_kwargs: Any,
    ) -> None:
        if rest is not None and not isinstance(rest, RestRule):
            raise ValueError(f"rest must be a RestRule or None, got {rest!r}")
        self.rest = rest
        self.bar = bar
        self.bar_rest_height = float(bar_rest_height)
        self.bar_start = _check_pose("bar_start", bar_start)
        xy_noise, heading_noise = bar_start_noise
        self.bar_start_noise = (
            check_non_negative("bar_start_noise[0] (position, m)", xy_noise),
            check_non_negative("bar_start_noise[1] (heading, rad)", heading_noise),
        )
        self.push_direction = float(push_direction)
        if goals is None:
            self.goal_distance = check_range("goal_distance", goal_distance, minimum=0.0)
            self.goal_heading_range = check_non_negative("goal_heading_range", goal_heading_range)
        elif not isinstance(goals, TurnGoals) or goal_distance is not None or goal_heading_range is not None:
            raise ValueError(
                f"expected goals=TurnGoals(...) with goal_distance and goal_heading_range None, got "
                f"goals={goals!r}, goal_distance={goal_distance!r}, goal_heading_range={goal_heading_range!r}"
            )
        else:
            goals.check_fits(bar.length)
        self.goals = goals
        self.position_tolerance = check_positive("position_tolerance", position_tolerance)
        self.heading_tolerance = check_positive("heading_tolerance", heading_tolerance)
        if self.heading_tolerance >= math.pi / 2:
            raise ValueError(
                f"heading_tolerance must be below pi/2 (headings are modulo pi), got "
                f"{heading_tolerance}"
            )
        self._squared_tolerance = self.position_tolerance**2
        self._cos_tolerance = math.cos(2.0 * self.heading_tolerance)
        self.terminate_on_success = bool(terminate_on_success)
        self._robot_root_bodies = tuple(robot_root_bodies)
        self._half_length = bar.length / 2.0
        self.goal_pose = self.bar_start.copy()
        self._goal_view = np.zeros(BAR_GOAL_SIZE)
        self._achieved_features = _GOAL_FEATURES if rest is None else _RESTING_GOAL_FEATURES
        self._impulse = np.zeros(len(robots))
        super().__init__(robots=robots, **base_kwargs)

    @property
    @abc.abstractmethod
    def pose_region(self) -> DiscRegion | RectangleRegion:
        """Where the whole bar of a pose given in ``reset``'s options must lie: the region that
        the task's own start and goal poses are drawn in."""

    # --- scene ----------------------------------------------------------------------------
    def _add_bar(self, scene: mujoco.MjSpec) -> None:
        """Add the bar, its goal marker and one contact sensor per robot; call in `_build_scene`."""
        add_bar(scene, self.bar, rest_height=self.bar_rest_height)
        for i, root in enumerate(self._robot_root_bodies):
            add_contact_sensor(scene, f"bar_contact_{i}", root, history=self.frame_skip)

    def _bind_task(self) -> None:
        model = self.model
        self._bar_body = model.body("bar").id
        joint = model.joint("bar_x" if self.bar.sled else "bar_joint")
        qpos, qvel = int(joint.qposadr[0]), int(joint.dofadr[0])
        # A sled's qpos and qvel are its x and y displacements from the body's position (world
        # axes); a free body's its position and quaternion, and 6 velocities.
        self._turns = self.bar.turn_friction is not None
        sled_dofs = 3 if self._turns else 2
        self._bar_qpos = slice(qpos, qpos + (sled_dofs if self.bar.sled else 7))
        self._bar_qvel = slice(qvel, qvel + (sled_dofs if self.bar.sled else 6))
        # Every geom of the bar, with its position in the bar's own frame: a sled turns them all
        # about the body's origin to its heading at reset.
        self._bar_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == self._bar_body]
        self._bar_geom_offsets = [model.geom_pos[g].copy() for g in self._bar_geoms]
        self._sled_origin = model.body_pos[self._bar_body, :2].tolist()
        self._sled_axis = [1.0, 0.0]
        self._goal_site = model.site("bar_goal").id
        # The marker turns every episode: MuJoCo must not take its frame for its body's (the
        # compiler marks a site compiled with identity orientation as sharing the world's frame).
        model.site_sameframe[self._goal_site] = mujoco.mjtSameFrame.mjSAMEFRAME_NONE
        # A sensor's history buffer is [time of last sample, cursor, n times, n values of 3]; the
        # values are a ring, and only their sum over the n = frame_skip samples is needed.
        n = self.frame_skip
        starts = [
            int(model.sensor_historyadr[model.sensor(f"bar_contact_{i}").id]) + 2 + n
            for i in range(len(self.robots))
        ]
        self._contact_history = np.concatenate([np.arange(a, a + 3 * n) for a in starts])
        self._timestep = model.opt.timestep
        # Views read every step (an MjData's arrays never move; an attribute read makes a new array).
        data = self.data
        self._bar_qpos_now, self._bar_qvel_now = data.qpos[self._bar_qpos], data.qvel[self._bar_qvel]
        self._qpos_now, self._qvel_now, self._history_now = data.qpos, data.qvel, data.history
        self._sensordata_now = data.sensordata
        self._build_observation_gather(self._sensing_gather)

    @property
    def task_observation_size(self) -> int:
        return BAR_OBSERVATION_SIZE

    @property
    def task_state_size(self) -> int:
        return BAR_GOAL_SIZE

    # --- episode ----------------------------------------------------------------------------
    reset_option_keys = frozenset(BarOptions._fields)

    def _parse_options(self, options: Mapping[str, Any]) -> BarOptions:
        """``options["bar"]`` and ``options["goal"]``, checked; see :class:`BarOptions`."""
        bar = self._parse_pose(options, "bar")
        if bar is not None:
            for xy, clearance in self._start_keep_out():
                distance = self.footprint_distance(bar, xy)
                if distance < clearance:
                    raise ResetOptionError(
                        f"options['bar']: expected a start pose whose bar is at least {clearance:.4g} m "
                        f"from each robot's start, got {bar.tolist()}, {distance:.4g} m from the robot "
                        f"at {np.round(xy, 6).tolist()}"
                    )
        goal = self._parse_pose(options, "goal")
        if goal is not None:
            # The start pose is exact when given, else the nominal one plus noise of at most
            # bar_start_noise (in x and in y, and in heading).
            start, (xy_noise, heading_noise) = (
                (self.bar_start, self.bar_start_noise) if bar is None else (bar, (0.0, 0.0))
            )
            reach = self.position_tolerance + math.sqrt(2.0) * xy_noise + _SOLVED_SLACK
            turn = self.heading_tolerance + heading_noise + _SOLVED_SLACK
            start_view = np.concatenate((start[:2], heading_features(start[2])))
            goal_view = np.concatenate((goal[:2], heading_features(goal[2])))
            close = centre_distance(start_view, goal_view) <= reach
            if close and heading_error(start_view, goal_view) <= turn:
                given = "options['bar']" if bar is not None else "pose"
                raise ResetOptionError(
                    f"options['goal']: expected a goal pose that the bar's start {given} "
                    f"{np.round(start, 6).tolist()} does not already reach (its centre more than "
                    f"{reach:.4g} m away or its heading more than {turn:.4g} rad off, modulo pi: the "
                    f"tolerances plus the start noise), got {goal.tolist()}: the episode would start solved"
                )
        return BarOptions(bar=bar, goal=goal)

    def _parse_pose(self, options: Mapping[str, Any], key: str) -> np.ndarray | None:
        if key not in options:
            return None
        expected = (
            f"an (x, y, heading) triple of finite real numbers (metres, radians, |heading| <= 2 pi) "
            f"with the whole bar {self.pose_region}"
        )
        pose = real_array(key, options[key], (3,), expected)
        if abs(pose[2]) > 2.0 * math.pi:
            raise ResetOptionError(
                f"options[{key!r}]: expected {expected}, got {pose.tolist()}, a heading beyond 2 pi"
            )
        if not self.pose_region.contains(self.footprint(pose)):
            raise ResetOptionError(
                f"options[{key!r}]: expected {expected}, got {pose.tolist()}, a bar with corners at "
                f"{np.round(self.footprint(pose), 3).tolist()}"
            )
        return pose

    def footprint(self, pose: np.ndarray) -> np.ndarray:
        """``(4, 2)``: x-y of the corners of the bar's footprint at ``pose`` ``(x, y, heading)``."""
        x, y, heading = (float(v) for v in pose)
        along = 0.5 * self.bar.length * np.array([math.cos(heading), math.sin(heading)])
        across = 0.5 * self.bar.width * np.array([-math.sin(heading), math.cos(heading)])
        return np.array([x, y]) + np.array([along + across, along - across, -along - across, -along + across])

    def footprint_distance(self, pose: np.ndarray, point: np.ndarray) -> float:
        """Distance from the x-y ``point`` to the bar's footprint at ``pose``, metres (0 inside)."""
        x, y, heading = (float(v) for v in pose)
        dx, dy = float(point[0]) - x, float(point[1]) - y
        c, s = math.cos(heading), math.sin(heading)
        along = max(abs(c * dx + s * dy) - 0.5 * self.bar.length, 0.0)
        across = max(abs(-s * dx + c * dy) - 0.5 * self.bar.width, 0.0)
        return math.hypot(along, across)

    def _start_keep_out(self) -> list[tuple[np.ndarray, float]]:
        """``(x-y, clearance)`` pairs: a start pose given in the options must keep the bar at least
        ``clearance`` metres from each ``x-y`` (where the robots start); none by default."""
        return []

    def _initialize_episode(self, rng: np.random.Generator, options: BarOptions) -> None:
        if options.bar is not None:
            start = options.bar
        else:
            xy_noise, heading_noise = self.bar_start_noise
            start = self.bar_start + np.array([
                rng.uniform(-xy_noise, xy_noise), rng.uniform(-xy_noise, xy_noise),
                rng.uniform(-heading_noise, heading_noise),
            ])
        if options.goal is not None:
            self.goal_pose = options.goal
        elif self.goals is not None:
            self.goal_pose = self.goals.sample(
                rng, start, push_direction=self.push_direction, length=self.bar.length
            )
        else:
            distance = rng.uniform(*self.goal_distance)
            turn = rng.uniform(-self.goal_heading_range, self.goal_heading_range)
            # Straight ahead of the bar's mean heading over the push: the chord of the arc that a
            # bar pushed along its normal while turning by `turn` follows.
            direction = start[2] + self.push_direction + 0.5 * turn
            self.goal_pose = start + np.array([
                distance * math.cos(direction), distance * math.sin(direction), turn,
            ])
        self._set_bar_pose(start)
        x, y, heading = self.goal_pose
        self._goal_view = np.array([x, y, math.cos(2 * heading), math.sin(2 * heading)])
        self._goal_list = self._goal_view.tolist()
        self.model.site_pos[self._goal_site, :2] = (x, y)
        self.model.site_quat[self._goal_site] = _yaw_quat(heading)
        self._impulse[:] = 0.0
        self._place_robots(rng, start)

    def _set_bar_pose(self, pose: np.ndarray) -> None:
        if self._turns:
            # The heading is the hinge's; the geoms stay in the body's frame.
            ox, oy = self._sled_origin
            self.data.qpos[self._bar_qpos] = (pose[0] - ox, pose[1] - oy, pose[2])
            self.data.qvel[self._bar_qvel] = 0.0
            return
        if self.bar.sled:
            # The heading is the geom's: the sled's joints only slide.
            ox, oy = self._sled_origin
            self.data.qpos[self._bar_qpos] = (pose[0] - ox, pose[1] - oy)
            self.data.qvel[self._bar_qvel] = 0.0
            quat = _yaw_quat(float(pose[2]))
            c, s_ = quat[0] ** 2 - quat[3] ** 2, 2.0 * quat[0] * quat[3]
            for geom, (x, y, z) in zip(self._bar_geoms, self._bar_geom_offsets):
                self.model.geom_quat[geom] = quat
                self.model.geom_pos[geom] = (c * x - s_ * y, s_ * x + c * y, z)
            self._sled_axis = [math.cos(float(pose[2])), math.sin(float(pose[2]))]
            return
        qpos = self.data.qpos[self._bar_qpos]
        qpos[:3] = (pose[0], pose[1], self.bar_rest_height + self.bar.height / 2.0)
        qpos[3:] = _yaw_quat(float(pose[2]))
        self.data.qvel[self._bar_qvel] = 0.0

    def _place_robots(self, rng: np.random.Generator, bar_start: np.ndarray) -> None:
        """Move the robots relative to the bar's start pose, after their own reset (optional)."""

    def _after_physics_step(self) -> None:
        forces = self._history_now[self._contact_history].tolist()
        if not any(forces):
            return
        # Each robot's frame_skip contact-force magnitudes, summed, times the timestep: the impulse
        # of this step (Python floats: these few numbers cost less than numpy's per-call overhead).
        sqrt, n, dt = math.sqrt, self.frame_skip, self._timestep
        components = zip(forces[0::3], forces[1::3], forces[2::3])
        magnitudes = [sqrt(x * x + y * y + z * z) for x, y, z in components]
        for i in range(len(self._impulse)):
            self._impulse[i] += dt * sum(magnitudes[i * n:(i + 1) * n])

    # --- the bar's state ----------------------------------------------------------------------
    def _plain_bar_features(self) -> list[float]:
        """The definition of the bar's state now, indexed by the ``_F_*`` constants: the centre, the
        unit direction of the long (local x) axis projected on the floor, the centre's velocity,
        the yaw rate (world z of the angular velocity, which a free joint gives in the body frame),
        the doubled-angle heading, and the two ends.

        Read from ``qpos``/``qvel`` (the integrated state, not the one-substep-old ``xpos``); a
        sled's axis is the heading it was given at reset, and it does not turn, unless it has a
        hinge (``turn_friction``): then the heading is the hinge's angle, the yaw rate its speed.
        """
        qpos, qvel = self.data.qpos[self._bar_qpos], self.data.qvel[self._bar_qvel]
        if self._turns:
            centre = np.asarray(self._sled_origin) + qpos[:2]
            axis = np.array([math.cos(qpos[2]), math.sin(qpos[2])])
            half = self._half_length * axis
            heading = heading_features(qpos[2])
            return np.concatenate((
                centre, axis, qvel[:3], heading, centre - half, centre + half
            )).tolist()
        if self.bar.sled:
            centre = np.asarray(self._sled_origin) + qpos[:2]
            axis = np.asarray(self._sled_axis)
            half = self._half_length * axis
            heading = heading_features(math.atan2(axis[1], axis[0]))
            return np.concatenate((
                centre, axis, qvel[:2], [0.0], heading, centre - half, centre + half
            )).tolist()
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, qpos[3:])
        rotation = rotation.reshape(3, 3)
        axis = rotation[:2, 0] / np.linalg.norm(rotation[:2, 0])
        yaw_rate = rotation[2] @ qvel[3:]
        half = self._half_length * axis
        heading = heading_features(math.atan2(axis[1], axis[0]))
        return np.concatenate((
            qpos[:2], axis, qvel[:2], [yaw_rate], heading, qpos[:2] - half, qpos[:2] + half
        )).tolist()

    # Python floats: numpy's per-call overhead on these 13 numbers was most of the cost.
    @fast_path_of("_plain_bar_features", exact=False)
    def _bar_features(self) -> list[float]:
        """The bar's state now (see `_plain_bar_features`), on Python floats."""
        if self._turns:
            dx, dy, h = self._bar_qpos_now.tolist()
            vx, vy, w = self._bar_qvel_now.tolist()
            px, py = self._sled_origin[0] + dx, self._sled_origin[1] + dy
            ux, uy = math.cos(h), math.sin(h)
            hx, hy = self._half_length * ux, self._half_length * uy
            return [
                px, py, ux, uy, vx, vy, w, ux * ux - uy * uy, 2.0 * ux * uy,
                px - hx, py - hy, px + hx, py + hy,
            ]
        if self.bar.sled:
            dx, dy = self._bar_qpos_now.tolist()
            vx, vy = self._bar_qvel_now.tolist()
            px, py = self._sled_origin[0] + dx, self._sled_origin[1] + dy
            ux, uy = self._sled_axis
            hx, hy = self._half_length * ux, self._half_length * uy
            return [
                px, py, ux, uy, vx, vy, 0.0, ux * ux - uy * uy, 2.0 * ux * uy,
                px - hx, py - hy, px + hx, py + hy,
            ]
        px, py, _, w, x, y, z = self._bar_qpos_now.tolist()
        vx, vy, _, wx, wy, wz = self._bar_qvel_now.tolist()
        ux, uy = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z)
        norm = math.hypot(ux, uy) or 1.0
        ux, uy = ux / norm, uy / norm
        # Yaw rate: world z component of the body-frame angular velocity (third row of R).
        yaw_rate = (2.0 * (x * z - w * y) * wx + 2.0 * (y * z + w * x) * wy
                    + (1.0 - 2.0 * (x * x + y * y)) * wz)
        hx, hy = self._half_length * ux, self._half_length * uy
        return [
            px, py, ux, uy, vx, vy, yaw_rate, ux * ux - uy * uy, 2.0 * ux * uy,
            px - hx, py - hy, px + hx, py + hy,
        ]

    def bar_pose(self) -> np.ndarray:
        """The bar's ``(x, y, heading)`` now, heading in ``(-pi, pi]`` (meaningful modulo pi)."""
        f = self._bar_features()
        return np.array([f[_F_X], f[_F_Y], math.atan2(f[_F_UY], f[_F_UX])])

    def bar_yaw_rate(self) -> float:
        """The bar's rate of turn about the world z axis now, rad/s."""
        return self._bar_features()[_F_YAW_RATE]

    def bar_ends(self) -> np.ndarray:
        """``(2, 2)``: x-y of the bar's two ends (local -x end first), metres."""
        return np.array(self._bar_features()[_F_AX:_F_BY + 1]).reshape(2, 2)

    def goal_ends(self) -> np.ndarray:
        """``(2, 2)``: x-y of the goal pose's two ends, each matched to the nearer bar end."""
        x, y, heading = self.goal_pose
        half = 0.5 * self.bar.length * np.array([math.cos(heading), math.sin(heading)])
        ends = np.array([[x, y] - half, [x, y] + half])
        bar = self.bar_ends()
        straight = np.linalg.norm(bar - ends, axis=1).sum()
        crossed = np.linalg.norm(bar - ends[::-1], axis=1).sum()
        return ends if straight <= crossed else ends[::-1]

    def _measure(self) -> None:
        # The bar's state, read once per step: success, the observations and the infos use it.
        self._features = self._bar_features()

    def _evaluate_success(self) -> bool:
        # compute_reward's own test on the same numbers (as floats), so the same answer bit for bit.
        f = self._features
        x, y, c, s = f[_F_X], f[_F_Y], f[_F_COS2], f[_F_SIN2]
        gx, gy, gc, gs = self._goal_list
        reached = pose_reached(
            x, y, c, s, gx, gy, gc, gs, squared_tolerance=self._squared_tolerance,
            cos_double_tolerance=self._cos_tolerance, sqrt=math.sqrt,
        )
        if self.rest is None or not reached:
            return reached
        return at_rest(f[_F_VX], f[_F_VY], f[_F_YAW_RATE], rule=self.rest)

    # --- observations -----------------------------------------------------------------------
    def _plain_task_observations(self) -> np.ndarray:
        """The definition of each robot's task part (the table of the env card): the bar's centre,
        doubled-angle heading and two ends, the goal's centre and doubled-angle heading, the bar's
        velocity and yaw rate, the next robot's x-y; every position relative to the robot's own x-y.
        """
        f, goal = np.array(self._features), np.array(self._goal_list)
        rows = []
        for i, robot in enumerate(self.robots):
            own = robot.position(self.data)
            mate = self.robots[(i + 1) % len(self.robots)].position(self.data)
            rows.append(np.concatenate((
                f[[_F_X, _F_Y]] - own, f[[_F_COS2, _F_SIN2]], f[[_F_AX, _F_AY]] - own,
                f[[_F_BX, _F_BY]] - own, goal[:2] - own, goal[2:], f[[_F_VX, _F_VY, _F_YAW_RATE]],
                mate - own,
            )))
        return np.stack(rows)

    @fast_path_of("_plain_task_observations")
    def _task_observations(self) -> np.ndarray:
        source = self._task_source()
        return source[self._gather_plus] - source[self._gather_minus]

    def _task_source(self) -> np.ndarray:
        """``[bar features, goal view, robots' x-y, 0]``, of which every task-observation entry is
        a difference of two entries (see `_build_observation_gather`)."""
        return np.array(self._features + self._goal_list + self._read_positions(self.data) + _ZERO_LIST)

    def _observations(self) -> dict[str, np.ndarray]:
        # One source, two gathers, one subtraction: the same numbers as the base class's
        # _plain_observations (a fast path of it), in fewer calls (see _build_observation_gather).
        numbers = self._features + self._goal_list + _ZERO_LIST
        if self._gathered:
            source = np.concatenate((self._qpos_now, self._qvel_now, self._sensordata_now,
                                     self._sensing_constants + numbers))
        else:
            source = np.array(numbers + self._read_sensing(self.data))
        rows = source[self._full_gather_plus]
        rows -= source[self._full_gather_minus]
        return dict(zip(self.possible_agents, rows))

    def _build_observation_gather(self, sensing: SensingGather | None) -> None:
        """Index arrays such that ``source[plus] - source[minus]`` is the task observation
        (`_task_source`), and the same for the whole observation, from one of two sources:

        * with a ``sensing`` gather of the robots (`Robot.sensing_gather`): their sensing source
          ``[qpos, qvel, sensordata, its constants]``, then ``[bar features, goal view, 0]``;
        * without: ``[bar features, goal view, 0]`` then what `Robot.sensing_reader` reads (every
          robot's x-y, then every robot's proprioception).
        """
        n = len(self.robots)
        goal = _NFEATURES + np.arange(BAR_GOAL_SIZE)
        robot_xy = [_NFEATURES + BAR_GOAL_SIZE + 2 * i + np.arange(2) for i in range(n)]
        zero = _NFEATURES + BAR_GOAL_SIZE + 2 * n
        world = np.concatenate((
            [_F_X, _F_Y, _F_COS2, _F_SIN2, _F_AX, _F_AY, _F_BX, _F_BY], goal,
            [_F_VX, _F_VY, _F_YAW_RATE],
        ))
        relative = np.zeros(len(world), dtype=bool)
        relative[[0, 1, 4, 5, 6, 7, 8, 9]] = True
        plus, minus = [], []
        for i in range(n):
            own = robot_xy[i]
            mate = robot_xy[(i + 1) % n]
            own_slots = np.where(relative, np.tile(own, len(world) // 2 + 1)[: len(world)], zero)
            plus.append(np.concatenate((world, mate)))
            minus.append(np.concatenate((own_slots, own)))
        self._gather_plus, self._gather_minus = np.stack(plus), np.stack(minus)
        # Where each entry of the task source sits in the whole observation's source (`moved`),
        # and where each robot's proprioception comes from.
        self._gathered = sensing is not None
        numbers = _NFEATURES + BAR_GOAL_SIZE
        if self._gathered:
            self._sensing_constants = list(sensing.constants)
            tail = self.model.nq + self.model.nv + self.model.nsensordata + len(sensing.constants)
            moved = np.concatenate((tail + np.arange(numbers), sensing.positions.ravel(), [tail + numbers]))
            own_plus, own_minus = sensing.proprioception_plus, sensing.proprioception_minus
        else:
            moved = np.concatenate((np.arange(numbers), numbers + 1 + np.arange(2 * n), [numbers]))
            p = self.robots[0].proprioception_size
            own_plus = numbers + 1 + 2 * n + np.arange(n * p).reshape(n, p)
            own_minus = np.full_like(own_plus, numbers)
        self._full_gather_plus = np.concatenate((own_plus, moved[self._gather_plus]), axis=1)
        self._full_gather_minus = np.concatenate((own_minus, moved[self._gather_minus]), axis=1)

    def _task_state(self) -> np.ndarray:
        return self._goal_view.copy()

    # --- goal view ----------------------------------------------------------------------------
    def achieved_goal(self) -> np.ndarray:
        """The bar's pose view, then (with a rest rule) its velocities; see the module docstring."""
        return np.array(self._bar_features())[self._achieved_features]

    def desired_goal(self) -> np.ndarray:
        """The goal's pose view, then (with a rest rule) zero velocities."""
        if self.rest is None:
            return self._goal_view.copy()
        return np.concatenate((self._goal_view, np.zeros(BAR_RESTING_GOAL_SIZE - BAR_GOAL_SIZE)))

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        a = np.asarray(achieved_goal, dtype=np.float64)
        d = np.asarray(desired_goal, dtype=np.float64)
        reward = np.asarray(pose_reached(
            a[..., 0], a[..., 1], a[..., 2], a[..., 3], d[..., 0], d[..., 1], d[..., 2], d[..., 3],
            squared_tolerance=self._squared_tolerance, cos_double_tolerance=self._cos_tolerance,
        ), dtype=np.float64)
        if self.rest is not None:
            # The desired view's velocities are not read: success asks for rest, whatever goal.
            reward = reward * at_rest(a[..., 4], a[..., 5], a[..., 6], rule=self.rest)
        return reward if reward.ndim else float(reward)

    # --- info -----------------------------------------------------------------------------------
    # Each key is written once: the shared ones in _task_info, each robot's own in _agent_info (the
    # base class adds the outcome and the cycle, and builds one agent's info or every agent's).
    def _task_info(self) -> dict[str, Any]:
        """The shared info: the bar centre's distance to the goal centre (m), the heading error
        modulo pi (rad), and every robot's share of the contact impulse so far (agent order)."""
        distance, turn = self._goal_errors()
        return {"bar_distance": distance, "heading_error": turn,
                "contact_impulse_shares": np.array(self._impulse_shares())}

    def _agent_info(self, index: int, robot_info: dict[str, Any]) -> dict[str, Any]:
        """A robot's own info: its contact impulse on the bar so far (N s), its share of the team's
        (0 before any contact), then its robot's own (`Robot.info`)."""
        return {"contact_impulse": self._impulse.item(index),
                "contact_impulse_share": self._impulse_shares()[index], **robot_info}

    def _impulse_shares(self) -> list[float]:
        """Each robot's fraction of the team's contact impulse so far, every one 0 before any contact."""
        impulse = self._impulse.tolist()
        total = sum(impulse) or 1.0
        return [value / total for value in impulse]

    def _plain_goal_errors(self) -> tuple[float, float]:
        """The definition of the goal errors that the infos report: the centre distance (m) and the
        heading error (rad) of the goal views (:func:`centre_distance`, :func:`heading_error`)."""
        achieved, desired = self.achieved_goal(), self.desired_goal()
        return float(centre_distance(achieved, desired)), float(heading_error(achieved, desired))

    # The same formulas on Python floats, from the features measured for this step.
    @fast_path_of("_plain_goal_errors", exact=False)
    def _goal_errors(self) -> tuple[float, float]:
        f = self._features
        gx, gy, gc, gs = self._goal_list
        return (planar_distance(f[_F_X], f[_F_Y], gx, gy, hypot=math.hypot),
                doubled_angle_error(f[_F_COS2], f[_F_SIN2], gc, gs, atan2=math.atan2))
