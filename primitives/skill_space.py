"""Where a primitive's skills lie, as its policy file records it (no torch: the hierarchy reads it).

* ``"sphere"``: unit vectors, METRA's and DIAYN's skills; a skill's length carries nothing, so the
  hierarchy projects each robot's part of its action onto the sphere.
* ``"ball"``: vectors of length at most 1 (`primitives.objectives.metra_speed`): the direction says
  where the skill goes, the length how fast, and z = 0 holds still, so the hierarchy keeps the
  length and only scales a part that lies outside the ball back onto it.
"""

from __future__ import annotations

from coopskill_envs.core.checks import check_choice

SPHERE_SKILLS = "sphere"
BALL_SKILLS = "ball"
#: Every skill space; a policy file written before the record existed is :data:`SPHERE_SKILLS`.
SKILL_SPACES = (SPHERE_SKILLS, BALL_SKILLS)


def check_skill_space(name: str, value: object) -> str:
    """``value`` itself if it is one of :data:`SKILL_SPACES`; else a ValueError naming ``name``."""
    return check_choice(name, value, SKILL_SPACES)
