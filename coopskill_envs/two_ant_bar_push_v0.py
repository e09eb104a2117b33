"""Retired: v0 of the two-ant bar push, a free bar that one ant could turn by pushing one end
(``experiments/bar_planner.py``), which two ants never pushed to a goal through their own actuators.
Use :mod:`coopskill_envs.two_ant_bar_push_v1`; the version history is in its env card. As
PettingZoo's retired versions do, every entry point raises an error naming the successor;
``TwoAntBarPushV0Env`` in :mod:`coopskill_envs.tasks.two_ant_bar_push` keeps v0's dynamics for its
pinned digest."""

from coopskill_envs.core.errors import RetiredEnvError

__all__ = ["env", "parallel_env", "raw_env"]

SUCCESSOR = "two_ant_bar_push_v1"


def parallel_env(**kwargs):
    """Raises :class:`~coopskill_envs.core.errors.RetiredEnvError`: use the successor."""
    raise RetiredEnvError("two_ant_bar_push_v0", SUCCESSOR)


env = raw_env = parallel_env
