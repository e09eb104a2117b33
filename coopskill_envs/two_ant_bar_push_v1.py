"""Retired: v1 of the two-ant bar push, which gave a learner nothing to learn from (its 30 kg sled
moved only when both ants pushed near their best: every learner and the shipped skills at random
left it where it was, issue 24), and whose goals lay straight ahead. Use
:mod:`coopskill_envs.two_ant_bar_push_v2`; the version history is in its env card. As PettingZoo's
retired versions do, every entry point raises an error naming the successor;
``TwoAntBarPushV1Env`` in :mod:`coopskill_envs.tasks.two_ant_bar_push` keeps v1's dynamics for its
pinned digest and its measurements in docs/history.md."""

from coopskill_envs.core.errors import RetiredEnvError

__all__ = ["env", "parallel_env", "raw_env"]

SUCCESSOR = "two_ant_bar_push_v2"


def parallel_env(**kwargs):
    """Raises :class:`~coopskill_envs.core.errors.RetiredEnvError`: use the successor."""
    raise RetiredEnvError("two_ant_bar_push_v1", SUCCESSOR)


env = raw_env = parallel_env
