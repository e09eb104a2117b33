"""Exceptions raised for bad input; all are `ValueError` subclasses so callers can catch either."""

from __future__ import annotations

from collections.abc import Sequence


class ActionError(ValueError):
    """An action that is missing, of the wrong shape or dtype, or not finite."""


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
