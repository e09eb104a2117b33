"""Retired: v0 of the two-manipulator bar push, whose lone arm could press on the bar's top and
drag it to the goal (``experiments/bar_planner.py``). Use :mod:`coopskill_envs.two_manipulator_bar_push_v1`;
the version history is in its env card. As PettingZoo's retired versions do, every entry point
raises an error naming the successor; ``TwoManipulatorBarPushV0Env`` in
:mod:`coopskill_envs.tasks.two_manipulator_bar_push` keeps v0's dynamics for its pinned digest."""

from coopskill_envs.core.errors import RetiredEnvError

__all__ = ["env", "parallel_env", "raw_env"]

SUCCESSOR = "two_manipulator_bar_push_v1"


def parallel_env(**kwargs):
    """Raises :class:`~coopskill_envs.core.errors.RetiredEnvError`: use the successor."""
    raise RetiredEnvError("two_manipulator_bar_push_v0", SUCCESSOR)


env = raw_env = parallel_env
