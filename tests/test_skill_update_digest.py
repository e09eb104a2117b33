"""A fixed-seed run of skill updates is pinned bit for bit, for every objective.

The first digests were recorded on 2026-12-15 on the code of 644321d, before the objectives were
moved behind one interface (`primitives.objectives.Objective`), so the refactor is shown to leave
every network's parameters, the optimizer's moments and every logged statistic exactly as they
were. torch's CPU kernels are chosen per instruction set, so each pin is keyed to its platform
(``tests/pins.py``); ``tests/test_skill_update_tolerance.py`` compares the same updates within a
tolerance on every machine.
"""

from __future__ import annotations

import pytest
from digests import TRAINER_CASE, skill_update_case_digest
from pins import require_exact_pin

from primitives.config import ALGOS


@pytest.mark.parametrize("case", [*ALGOS, TRAINER_CASE])
def test_fixed_seed_updates_are_unchanged(case):
    assert skill_update_case_digest(case) == require_exact_pin("skill_updates", case)
