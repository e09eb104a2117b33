"""Exceptions raised for bad input; all are `ValueError` subclasses so callers can catch either.
A retired task version raises `RetiredEnvError`, also an `ImportError` as PettingZoo's `DeprecatedEnv` is.

The reset errors that are about a *type* (an ``options`` that is not a mapping, a goal given as a
string) are also `TypeError` subclasses, so ``except TypeError`` catches them too.
"""

from __future__ import annotations

from collections.abc import Sequence


class ActionError(ValueError):
    """An action that is missing, of the wrong type, shape or dtype, or not finite."""


class UnknownEnvError(ValueError):
    """A task name that is not one of `coopskill_envs.list_envs()`."""

    def __init__(self, name: object, names: Sequence[str]) -> None:
        super().__init__(f"task must be one of {list(names)}, got {name!r}")


class PolicyError(ValueError):
    """A policy that cannot be made: an unknown name, or a file no loader reads or that does not fit."""


class UnknownAgentError(ValueError, KeyError):
    """An agent name that the env does not have."""

    def __init__(self, agent: object, possible_agents: Sequence[str]) -> None:
        super().__init__(f"unknown agent {agent!r}, expected one of {list(possible_agents)}")

    def __str__(self) -> str:  # KeyError would otherwise print the message in quotes
        return str(self.args[0])


class ResetError(ValueError):
    """A ``reset`` argument that the env refuses; raised before the env changes in any way, so the
    episode that was running goes on as if ``reset`` had not been called."""


class ResetTypeError(ResetError, TypeError):
    """A ``seed`` or ``options`` of the wrong type (``options`` must be ``None`` or a mapping)."""


class ResetOptionError(ResetError):
    """A known ``options`` key whose value is refused: its shape, a non-finite number, a pose
    outside the arena, or a goal that the start state already reaches."""


class ResetOptionTypeError(ResetOptionError, ResetTypeError):
    """A known ``options`` key whose value is not made of real numbers (a string, a mapping,
    complex numbers, booleans, ``None``, ...)."""


class RetiredEnvError(ImportError, ValueError):
    """A retired task version was used; the message names its successor. An `ImportError`, as
    PettingZoo's ``DeprecatedEnv`` for its retired versions is, and a `ValueError`, as every other
    bad name given to this package is (so the command lines print it as one line)."""

    def __init__(self, name: str, successor: str) -> None:
        super().__init__(f"{name} is retired, use {successor} instead (its version history is in "
                         f"the env card, docs/envs/)")
