"""One definition per observation and reward: a fast path names the plain definition it stands for.

Where a per-step quantity earns a hand-tuned version (Python floats instead of numpy calls on a
handful of numbers, one gather instead of many concatenations), the readable definition stays
beside it as a method of the same class, and the fast one is marked::

    def _plain_success(self) -> bool:
        return bool(self.compute_reward(self.achieved_goal(), self.desired_goal(), None) > 0.0)

    @fast_path_of("_plain_success")
    def _evaluate_success(self) -> bool:
        ...

The mark is inherited by name: a subclass that overrides ``_evaluate_success`` is checked against
the ``_plain_success`` it inherits (or overrides). :func:`fast_path_mismatches` compares every
marked method of an object with its reference on the object's current state, and one test
(``tests/test_fast_paths.py``) runs it on random states of every task, skill env and robot, so a
fast path cannot drift from its definition unnoticed. The mark costs nothing at run time: it is an
attribute on the function.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple, TypeVar

import numpy as np

_MARK = "__fast_path_of__"
F = TypeVar("F", bound=Callable[..., Any])


class FastPath(NamedTuple):
    """A marked method: its name, its reference's name, and whether they must agree bit for bit."""

    name: str
    reference: str
    exact: bool


def fast_path_of(reference: str, *, exact: bool = True) -> Callable[[F], F]:
    """Mark a method as a fast path of the method named ``reference`` of the same class.

    Both take the same arguments and return equal results: bit for bit if ``exact``, otherwise
    within a relative and absolute 1e-12 (a plain definition in numpy may round differently from
    the same formula on Python floats, e.g. through a matrix product).
    """
    def mark(function: F) -> F:
        setattr(function, _MARK, (reference, exact))
        return function

    return mark


def fast_paths(cls: type) -> tuple[FastPath, ...]:
    """Every method name of ``cls`` marked in it or in a base class, with its reference."""
    found: dict[str, FastPath] = {}
    for klass in reversed(cls.__mro__):
        for name, value in vars(klass).items():
            function = value.__func__ if isinstance(value, (classmethod, staticmethod)) else value
            mark = getattr(function, _MARK, None)
            if mark is not None:
                found[name] = FastPath(name, *mark)
    return tuple(found[name] for name in sorted(found))


def fast_path_mismatches(obj: Any, **values: Any) -> list[str]:
    """Each marked method of ``obj`` whose result differs from its reference's, as a message naming
    the class, both methods and the two results; empty when all agree.

    Each method is called with those of ``values`` that its parameters name (a task's take none,
    a robot's ``data`` and, for its action writer, ``action``). Call it where the object's
    per-step caches are current (right after ``reset`` or ``step``): a fast path may read what the
    step computed.
    """
    problems = []
    for path in fast_paths(type(obj)):
        fast_method = getattr(obj, path.name)
        wanted = inspect.signature(fast_method).parameters
        missing = sorted(set(wanted) - set(values))
        if missing:
            raise TypeError(f"{type(obj).__name__}.{path.name} needs {missing}, got {sorted(values)}")
        arguments = {name: values[name] for name in wanted}
        fast = fast_method(**arguments)
        plain = getattr(obj, path.reference)(**arguments)
        if not _equal(fast, plain, exact=path.exact):
            problems.append(
                f"{type(obj).__name__}.{path.name} differs from {path.reference}: {fast!r} != {plain!r}"
            )
    return problems


def _equal(a: Any, b: Any, *, exact: bool) -> bool:
    if isinstance(a, Mapping) or isinstance(b, Mapping):
        return (isinstance(a, Mapping) and isinstance(b, Mapping) and list(a) == list(b)
                and all(_equal(a[key], b[key], exact=exact) for key in a))
    if isinstance(a, (list, tuple)) and any(isinstance(x, (Mapping, list, tuple, np.ndarray)) for x in a):
        return (isinstance(b, (list, tuple)) and len(a) == len(b)
                and all(_equal(x, y, exact=exact) for x, y in zip(a, b)))
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
        return False
    if exact:
        return bool(np.array_equal(a, b))
    return bool(np.allclose(a, b, rtol=1e-12, atol=1e-12))
