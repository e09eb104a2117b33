"""Argument checks shared by the tasks: each raises a `ValueError` naming the argument and value."""

from __future__ import annotations

from typing import Any

import numpy as np


def check_positive(name: str, value: Any) -> float:
    """A finite real number > 0."""
    if not _is_real(value) or not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def check_non_negative(name: str, value: Any) -> float:
    """A finite real number >= 0."""
    if not _is_real(value) or not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def check_finite(name: str, value: Any) -> float:
    """A finite real number."""
    if not _is_real(value) or not np.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_range(name: str, value: Any, *, minimum: float | None = None) -> tuple[float, float]:
    """A pair ``(low, high)`` of finite real numbers with ``low <= high`` (and ``minimum <= low``
    where a ``minimum`` is given: a range of distances or of angles' sizes starts at 0)."""
    pair = tuple(value) if isinstance(value, (tuple, list, np.ndarray)) else ()
    bound = "" if minimum is None else f"{minimum} <= "
    if (len(pair) != 2 or not all(_is_real(v) and np.isfinite(v) for v in pair) or pair[0] > pair[1]
            or (minimum is not None and pair[0] < minimum)):
        raise ValueError(f"{name} must be finite (low, high) with {bound}low <= high, got {value!r}")
    return float(pair[0]), float(pair[1])


def check_within(name: str, value: Any, low: float, high: float, *, low_open: bool = False) -> float:
    """A finite real number in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    inside = _is_real(value) and np.isfinite(value) and (low < value if low_open else low <= value) \
        and value <= high
    if not inside:
        raise ValueError(f"{name} must be in {'(' if low_open else '['}{low}, {high}], got {value!r}")
    return float(value)


def check_positive_int(name: str, value: Any) -> int:
    """An integer > 0 (``bool`` is refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


#: The largest seed every consumer takes (numpy's legacy seeding, which SB3 and RLlib call, stops
#: at 2**32 - 1).
MAX_SEED = 2**32 - 1


def check_seed(flag: str, value: Any) -> int:
    """A seed: an integer in ``[0, MAX_SEED]`` (``bool`` is refused). ``flag`` names it in the
    error (``--seed`` on a command line), so that a bad seed is refused in one line before a
    command writes anything."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= MAX_SEED:
        raise ValueError(f"{flag} must be an integer in [0, 2**32 - 1], got {value!r}")
    return int(value)


def check_choice(name: str, value: Any, choices: tuple) -> Any:
    """``value`` itself if it is one of ``choices``; else a ValueError naming ``name``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
