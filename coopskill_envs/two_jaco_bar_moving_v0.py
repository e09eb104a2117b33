"""Public, versioned entry point of the two-Jaco bar-moving task; the env card is in
:mod:`coopskill_envs.tasks.two_jaco_bar_moving`."""

from pettingzoo.utils import parallel_to_aec

from coopskill_envs.tasks.two_jaco_bar_moving import TwoJacoBarMovingEnv

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(**kwargs) -> TwoJacoBarMovingEnv:
    """The task as a PettingZoo `ParallelEnv`."""
    return TwoJacoBarMovingEnv(**kwargs)


def env(**kwargs):
    """The task as a PettingZoo `AECEnv` (PettingZoo's parallel-to-AEC conversion)."""
    return parallel_to_aec(parallel_env(**kwargs))


raw_env = parallel_env
