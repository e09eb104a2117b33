"""Retired: v1 of the two-manipulator bar push, won by policies that look at nothing (its goals lay
straight ahead and success counted a bar passing through the goal: both grippers held at one
constant forward action succeeded in 0.65 of the evaluation episodes, issue 24). Use
:mod:`coopskill_envs.two_manipulator_bar_push_v2`; the version history is in its env card. As
PettingZoo's retired versions do, every entry point raises an error naming the successor;
``TwoManipulatorBarPushV1Env`` in :mod:`coopskill_envs.tasks.two_manipulator_bar_push` keeps v1's
dynamics for its pinned digest and its measurements in docs/history.md."""

from coopskill_envs.core.errors import RetiredEnvError

__all__ = ["env", "parallel_env", "raw_env"]

SUCCESSOR = "two_manipulator_bar_push_v2"


def parallel_env(**kwargs):
    """Raises :class:`~coopskill_envs.core.errors.RetiredEnvError`: use the successor."""
    raise RetiredEnvError("two_manipulator_bar_push_v1", SUCCESSOR)


env = raw_env = parallel_env
