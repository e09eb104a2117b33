"""Every skill env's seeded rollout is pinned bit for bit, on the platforms it was recorded on.

The first digests were recorded on 2026-12-15 at f0b1a86, before the skill envs moved onto the
`MultiRobotEnv` loop (issue 16), so that the move is shown to leave their dynamics, observations,
skill inputs and infos exactly as they were. Each pin is keyed to its platform (``tests/pins.py``);
elsewhere the exact test skips and says so.
"""

from __future__ import annotations

import pytest
from digests import parse_skill_env_case, skill_env_case_digest
from pins import all_cases, require_exact_pin

import coopskill_envs  # noqa: F401  (registers the skill envs)
from coopskill_envs.skill_envs import SKILL_ENVS

PINNED_CASES = sorted(all_cases()["skill_envs"])


@pytest.mark.parametrize("case", PINNED_CASES)
def test_seeded_skill_rollout_is_unchanged(case):
    assert skill_env_case_digest(case) == require_exact_pin("skill_envs", case)


def test_every_skill_env_is_pinned():
    assert set(SKILL_ENVS) <= {parse_skill_env_case(case)[0] for case in PINNED_CASES}
