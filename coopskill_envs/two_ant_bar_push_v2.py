"""Public, versioned entry point of the two-ant bar-push task; the env card is in
:mod:`coopskill_envs.tasks.two_ant_bar_push`."""

from pettingzoo.utils import parallel_to_aec

from coopskill_envs.tasks.two_ant_bar_push import TwoAntBarPushEnv

__all__ = ["env", "parallel_env", "raw_env"]


def parallel_env(**kwargs) -> TwoAntBarPushEnv:
    """The task as a PettingZoo `ParallelEnv`."""
    return TwoAntBarPushEnv(**kwargs)


def env(**kwargs):
    """The task as a PettingZoo `AECEnv` (PettingZoo's parallel-to-AEC conversion)."""
    return parallel_to_aec(parallel_env(**kwargs))


raw_env = parallel_env
