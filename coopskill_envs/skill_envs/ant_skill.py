"""One ant alone on an open floor, with no task reward: the env its skill primitives are learnt in.

## Description
A single Gymnasium ant (:class:`~coopskill_envs.robots.ant.Ant`, the model of ``Ant-v5``) on the
floor of :func:`~coopskill_envs.arenas.floor_arena`. There is no goal and the reward is always 0:
the skill trainer (:mod:`primitives`) computes its own intrinsic reward from the *skill input*
(:meth:`AntSkillEnv.skill_input`), the part of the state that skills are meant to change.

## Action space
``Box(-1, 1, (8,), float32)``: the ant's torques, in the order of ``Ant-v5`` (see
:mod:`coopskill_envs.tasks.two_ant_reach`). Finite values outside ``[-1, 1]`` are clipped; a wrong
shape or a non-finite value raises ``ValueError``.

## Observation space
``Box(-inf, inf, (27,), float64)``: exactly ``Ant.proprioception`` (the table in
:mod:`coopskill_envs.robots.ant`), i.e. the first 27 entries of an ant's per-agent observation in
every ``two_ant_*`` task. A policy trained here therefore acts unchanged inside those tasks.

## Skill input
``skill_input="xy"`` (default): the torso's world x-y, metres, ``(2,)``. Skills are then about
*where the ant goes*; the temporal-distance constraint of METRA makes the skill space measure
metres walked, and x-y is also what the downstream tasks (reach, push) need from a primitive.
With the full state METRA's skills would also spend capacity on postures and joint speeds.
``skill_input="full"``: torso x-y followed by the 27 proprioceptive numbers, ``(29,)``.
The skill input is returned by :meth:`AntSkillEnv.skill_input`, carried in ``info["skill_input"]``
after every ``reset`` and ``step``, and described by :attr:`AntSkillEnv.skill_input_space`.

## Rewards
Always 0.0 (skill discovery is reward-free).

## Starting state
The torso at the origin facing +x, with ``Ant-v5``'s reset noise (``reset_noise_scale``).

## Episode end
Never terminated. Registered as ``coopskill/AntSkill-v0`` with a 200-step time limit (10 s, the
rollout length of METRA's coverage metric). Truncated at once if the physics becomes unstable
(``info["physics_unstable"]``).

## Info
``skill_input`` (a new array), ``torso_xy`` (m), ``flipped`` (the ant is on its back),
``physics_unstable``.

## Arguments
===================== ======= ==============================================================
argument              default meaning
===================== ======= ==============================================================
``skill_input``       "xy"    what skill discovery sees: ``"xy"`` or ``"full"``
``reset_noise_scale`` 0.1     ``Ant-v5``'s reset noise on joints and velocities
``frame_skip``        5       physics steps (0.01 s each) per env step
``render_mode``       None    ``"rgb_array"`` or ``"human"``
``width``, ``height`` 480     rendered image size, pixels
===================== ======= ==============================================================

## Version history
* v0: first release.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from coopskill_envs.arenas import floor_arena
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.robots.ant import ANT_PROPRIOCEPTION_SIZE, Ant
from coopskill_envs.skill_envs.base import SingleRobotSkillEnv

#: Radius the overview camera frames, metres (about where 10 s of walking takes an ant).
_VIEW_RADIUS = 8.0

SKILL_INPUTS = ("xy", "full")


class AntSkillEnv(SingleRobotSkillEnv):
    """A lone ant for reward-free skill discovery; see the module docstring for the env card."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        *,
        skill_input: str = "xy",
        reset_noise_scale: float = 0.1,
        frame_skip: int = 5,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        if skill_input not in SKILL_INPUTS:
            raise ValueError(f"skill_input must be one of {SKILL_INPUTS}, got {skill_input!r}")
        check_positive_int("frame_skip", frame_skip)
        self.skill_input_name = skill_input
        robot = Ant("ant", index=0, base_pos=(0.0, 0.0), reset_noise_scale=reset_noise_scale)
        size = 2 if skill_input == "xy" else 2 + ANT_PROPRIOCEPTION_SIZE
        super().__init__(
            robot=robot, scene=floor_arena(view_radius=_VIEW_RADIUS), skill_input_size=size,
            frame_skip=frame_skip, render_mode=render_mode, width=width, height=height,
        )

    def skill_input(self) -> np.ndarray:
        """What phi and the discriminator see (see "Skill input" in the module docstring)."""
        xy = self.robot.position(self.data)
        if self.skill_input_name == "xy":
            return xy.copy()
        return np.concatenate((xy, self.robot.proprioception(self.data)))

    def _extra_info(self) -> dict[str, Any]:
        return {
            "torso_xy": self.robot.position(self.data).copy(),
            "flipped": self.robot.is_flipped(self.data),
        }

    def position(self) -> np.ndarray:
        """Torso x-y, metres (a new array); what the coverage metric bins."""
        return self.robot.position(self.data).copy()

