"""Public, versioned entry point of the two-manipulator bar-push task; the env card is in
:mod:`coopskill_envs.tasks.two_manipulator_bar_push`."""

from pettingzoo.utils import parallel_to_aec

from coopskill_envs.tasks.two_manipulator_bar_push import TwoManipulatorBarPushEnv

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(**kwargs) -> TwoManipulatorBarPushEnv:
    """The task as a PettingZoo `ParallelEnv`."""
    return TwoManipulatorBarPushEnv(**kwargs)


def env(**kwargs):
    """The task as a PettingZoo `AECEnv` (PettingZoo's parallel-to-AEC conversion)."""
    return parallel_to_aec(parallel_env(**kwargs))


raw_env = parallel_env
