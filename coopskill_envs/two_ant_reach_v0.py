"""Public, versioned entry point of the two-ant reach task; the env card is in
:mod:`coopskill_envs.tasks.two_ant_reach`."""

from pettingzoo.utils import parallel_to_aec

from coopskill_envs.tasks.two_ant_reach import TwoAntReachEnv

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(**kwargs) -> TwoAntReachEnv:
    """The task as a PettingZoo `ParallelEnv`."""
    return TwoAntReachEnv(**kwargs)


def env(**kwargs):
    """The task as a PettingZoo `AECEnv` (PettingZoo's parallel-to-AEC conversion)."""
    return parallel_to_aec(parallel_env(**kwargs))


raw_env = parallel_env
