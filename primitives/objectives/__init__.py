"""Skill objectives, one module each, behind one interface (:class:`Objective`).

* :mod:`~primitives.objectives.terms`: the objective terms, one small pure function per equation
  (re-exported here: ``objectives.metra_reward``, ``objectives.sample_skills``, ...).
* :mod:`~primitives.objectives.metra`, :mod:`~primitives.objectives.diayn`,
  :mod:`~primitives.objectives.metra_diayn`, :mod:`~primitives.objectives.metra_speed`: the
  objectives, each an :class:`Objective` that builds its networks, draws its skills (on the unit
  sphere, or in the unit ball for ``metra_speed``) and returns its loss, its SAC reward and its
  stats by name.

A module of this package that sets ``OBJECTIVE = TheClass`` is found by :data:`OBJECTIVES`, and
``TheClass.name`` becomes a value of ``--algo``: a new objective is one module.
"""

from __future__ import annotations

from coopskill_envs.core.discovery import find_exports
from primitives.objectives.base import Objective, ObjectiveConfig, SkillReward
from primitives.objectives.terms import (
    diayn_reward,
    dphi_energy,
    dual_lambda_loss,
    log_sphere_area,
    metra_reward,
    phi_loss,
    sample_ball_skills,
    sample_skills,
    speed_matching_reward,
    temporal_distance_penalty,
    vmf_log_normalizer,
    vmf_log_prob,
)


def _find_objectives() -> dict[str, type[Objective]]:
    return find_exports(__name__, __path__, "OBJECTIVE", accept=lambda objective: True,
                        key=lambda objective: objective.name, what="objective")


#: Every objective, by name (the values of ``--algo``).
OBJECTIVES: dict[str, type[Objective]] = _find_objectives()

__all__ = [
    "OBJECTIVES", "Objective", "ObjectiveConfig", "SkillReward", "diayn_reward", "dphi_energy",
    "dual_lambda_loss", "log_sphere_area", "metra_reward", "phi_loss", "sample_ball_skills",
    "sample_skills", "speed_matching_reward", "temporal_distance_penalty", "vmf_log_normalizer",
    "vmf_log_prob",
]
