"""The checks that ``reset`` runs before it changes anything: the seed, the ``options`` mapping and
the arrays of real numbers that the tasks' known option keys hold.

Each raises one of the reset errors of :mod:`coopskill_envs.core.errors` with a message that names
the argument or key, what was expected and what came, so that a refused ``reset`` can leave the
env exactly as it was.
"""

from __future__ import annotations

import numbers
import reprlib
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from coopskill_envs.core.errors import (
    ResetError,
    ResetOptionError,
    ResetOptionTypeError,
    ResetTypeError,
)

NO_OPTIONS: Mapping[str, Any] = MappingProxyType({})
_REAL_KINDS = frozenset("iuf")
_repr = reprlib.Repr()
_repr.maxstring = _repr.maxother = 60


def describe(value: Any) -> str:
    """A short description of ``value`` for an error message: a bounded repr and its type."""
    if isinstance(value, np.ndarray):
        values = np.array2string(value, threshold=12, edgeitems=2, max_line_width=200)
        return f"an array of shape {value.shape} and dtype {value.dtype}: {values}"
    return f"{_repr.repr(value)} ({type(value).__name__})"


def tensor_to_numpy(value: Any) -> np.ndarray | None:
    """A torch tensor's values as a new numpy array (detached, on the CPU, bfloat16 as float32);
    ``None`` for anything that is not a torch tensor.

    Found by duck typing, so that the env layer does not import torch.
    """
    if not (type(value).__module__.startswith("torch") and hasattr(value, "detach")):
        return None
    tensor = value.detach().cpu()
    if str(tensor.dtype) == "torch.bfloat16":  # numpy has no bfloat16
        tensor = tensor.float()
    return tensor.numpy()


def check_seed(seed: Any) -> int | None:
    """``None`` or an integer >= 0 (``bool`` is refused), as a Python ``int``."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ResetTypeError(f"reset(seed=...): expected None or an int >= 0, got {describe(seed)}")
    if seed < 0:
        raise ResetError(f"reset(seed=...): expected None or an int >= 0, got {int(seed)}")
    return int(seed)


#: The key of PettingZoo's own API tests' probe, ``reset(seed=0, options={"options": 1})``, which
#: checks that ``reset`` takes ``options`` at all: accepted and ignored, so that the ecosystem's test
#: suite runs on every task unchanged. Any other key a task does not know is refused.
PETTINGZOO_PROBE_KEY = "options"


def check_options(options: Any, known: frozenset[str]) -> Mapping[str, Any]:
    """``None`` (no options) or a mapping whose keys are all in ``known`` (or PettingZoo's probe key,
    `PETTINGZOO_PROBE_KEY`): an unknown key (a typo of a known one, most often) is refused rather
    than silently ignored."""
    if options is None:
        return NO_OPTIONS
    if not isinstance(options, Mapping):
        raise ResetTypeError(
            f"reset(options=...): expected None or a mapping (a dict) of option names to values, "
            f"got {describe(options)}"
        )
    unknown = [key for key in options if key not in known and key != PETTINGZOO_PROBE_KEY]
    if unknown:
        expected = f"keys among {sorted(known)}" if known else "no keys (this task takes no options)"
        raise ResetOptionError(
            f"reset(options=...): expected {expected}, got unknown {'key' if len(unknown) == 1 else 'keys'} "
            f"{', '.join(repr(key) for key in unknown)}"
        )
    return options


def real_array(key: str, value: Any, shape: tuple[int, ...], expected: str) -> np.ndarray:
    """``options[key]`` as a new finite float64 array of ``shape``.

    Refuses (`ResetOptionTypeError`) strings, mappings, ``None``, booleans, complex numbers and
    arrays whose dtype is not an integer or float type, and (`ResetOptionError`) a wrong shape, a
    ragged nesting of sequences and a non-finite or too large number. ``expected`` says in words
    what the key takes; the message reads ``options['goals']: expected <expected>, got <value>``.
    """
    def refused(error: type[ResetOptionError]) -> ResetOptionError:
        return error(f"options[{key!r}]: expected {expected}, got {describe(value)}")

    try:
        data = _array_like(value)
    except (RuntimeError, TypeError, ValueError, NotImplementedError):  # e.g. a tensor on no device
        raise refused(ResetOptionTypeError) from None
    problem = _structure_problem(data, shape)
    if problem is not None:
        raise refused(problem)
    try:
        array = np.array(data, dtype=np.float64)
    except (OverflowError, ValueError, TypeError):  # e.g. a Python int beyond float64's range
        raise refused(ResetOptionError) from None
    if not np.isfinite(array).all():
        raise refused(ResetOptionError)
    return array


def _array_like(value: Any) -> Any:
    """Torch tensors and other objects that numpy reads (``__array__``) as numpy arrays; the rest
    (numbers, sequences, numpy's own types) as they are."""
    tensor = tensor_to_numpy(value)
    if tensor is not None:
        return tensor
    if hasattr(value, "__array__") and not isinstance(value, (np.ndarray, np.generic, Mapping)):
        return np.asarray(value)
    return value


def _structure_problem(value: Any, shape: tuple[int, ...]) -> type[ResetOptionError] | None:
    """The error class for what is wrong with ``value`` as an array of real numbers of ``shape``,
    or ``None``; nested sequences are walked so that booleans and strings inside are found."""
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in _REAL_KINDS:
            return ResetOptionTypeError
        return None if value.shape == shape else ResetOptionError
    if isinstance(value, (bool, np.bool_, str, bytes, bytearray, Mapping)) or value is None:
        return ResetOptionTypeError
    if isinstance(value, (numbers.Number, np.generic)):
        if not isinstance(value, numbers.Real):
            return ResetOptionTypeError
        return None if shape == () else ResetOptionError
    if isinstance(value, Sequence):
        if shape == () or len(value) != shape[0]:
            return ResetOptionError
        for item in value:
            problem = _structure_problem(item, shape[1:])
            if problem is not None:
                return problem
        return None
    return ResetOptionTypeError
