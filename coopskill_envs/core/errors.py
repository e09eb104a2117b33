"""Exceptions raised for bad input (`ValueError` subclasses, so callers can catch either), and for
a retired task version (`RetiredEnvError`)."""

from __future__ import annotations

from collections.abc import Sequence


class ActionError(ValueError):
    """An action that is missing, of the wrong shape or dtype, or not finite."""


class UnknownAgentError(ValueError, KeyError):
    """An agent name that the env does not have."""

    def __init__(self, agent: object, possible_agents: Sequence[str]) -> None:
        super().__init__(f"unknown agent {agent!r}, expected one of {list(possible_agents)}")

    def __str__(self) -> str:  # KeyError would otherwise print the message in quotes
        return str(self.args[0])


class RetiredEnvError(ImportError):
    """A retired task version was used; the message names its successor (PettingZoo's
    ``DeprecatedEnv`` for its retired versions is an `ImportError` too)."""

    def __init__(self, name: str, successor: str) -> None:
        super().__init__(f"{name} is retired, use {successor} instead (its version history is in "
                         f"the env card, docs/envs/)")
