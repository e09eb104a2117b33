"""IPPO on TorchRL: one policy shared by the robots, a critic of each robot's own observation.

    python -m baselines.ippo                                        # two_ant_reach_v0, 150,000 steps
    python -m baselines.ippo --task two_manipulator_bar_push_v2 --env-steps 300000 --seed 1
    python -m baselines.ippo --resume runs/ippo/two_ant_reach_v0_s0      # after a kill
    python -m baselines.ippo --model runs/ippo/two_ant_reach_v0_s0/model.pt

Independent PPO (de Witt et al., 2020), MAPPO's decentralised twin: everything as
`baselines.mappo` (the shared module `baselines.ppo.torchrl_ppo`) but the critic, a parameter-shared
``MultiAgentMLP`` over each agent's observation instead of the env's global state. Learns from the
sparse success reward alone; needs the ``torchrl`` extra. The files of a run are MAPPO's, under
``--out``/<task>_s<seed>.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import ClassVar

from baselines.ppo import torchrl_ppo
from baselines.run.method import Method
from coopskill_envs.core.cli import run_main


@dataclasses.dataclass
class IppoConfig(torchrl_ppo.TorchRLPpoConfig):
    """Settings of one IPPO run (TorchRL; the critic sees each agent's own observation)."""

    method: ClassVar[str] = "ippo"
    critic: ClassVar[str] = "observation"


METHOD = Method("ippo", functools.partial(torchrl_ppo.compare_config, IppoConfig), torchrl_ppo.train,
                skip_reason=torchrl_ppo.missing_torchrl)


def main() -> None:
    torchrl_ppo.run_cli(IppoConfig, __doc__)


if __name__ == "__main__":
    run_main(main)
