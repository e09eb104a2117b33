"""Finding what a package's modules export, so that adding a module is all it takes to add a thing.

The robot specs (`coopskill_envs.robots`), the skill objectives (`primitives.objectives`) and the
baselines' methods (`baselines.compare.find_methods`) are each found this way, by one function.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Iterable
from typing import Any


def find_exports(
    package: str, path: Iterable[str], attribute: str, *, accept: Callable[[Any], bool],
    key: Callable[[Any], str], what: str, skip: Iterable[str] = (),
) -> dict[str, Any]:
    """``{key(value): value}`` for every module of ``package`` (whose ``__path__`` is ``path``)
    that sets ``attribute`` to a value ``accept`` takes, in the order of the module names.

    Args:
        skip: module names not to import (e.g. the caller's own module).
        what: what the values are, for the error when two modules give one key (a ValueError).
    """
    skipped = set(skip)
    found: dict[str, Any] = {}
    for info in sorted(pkgutil.iter_modules(list(path)), key=lambda module: module.name):
        if info.name in skipped:
            continue
        value = getattr(importlib.import_module(f"{package}.{info.name}"), attribute, None)
        if value is not None and accept(value):
            name = key(value)
            if name in found:
                raise ValueError(f"{what} {name!r} is defined twice (module {info.name!r})")
            found[name] = value
    return found
