"""MAPPO on TorchRL: one policy shared by the robots, a critic centralised over the env's state().

    python -m baselines.mappo                                       # two_ant_reach_v0, 150,000 steps
    python -m baselines.mappo --task two_ant_bar_push_v2 --env-steps 300000 --seed 1
    python -m baselines.mappo --resume runs/mappo/two_ant_reach_v0_s0     # after a kill
    python -m baselines.mappo --model runs/mappo/two_ant_reach_v0_s0/model.pt

The field's reference for cooperative continuous control (Yu et al., 2022): PPO whose critic sees
the global state, here the task's ``state()`` (qpos, qvel and the goals), while each robot acts on
its own observation with the shared policy. Learns from the sparse success reward alone. The
pieces are TorchRL's (`baselines.ppo.torchrl_ppo`, which `baselines.ippo` shares); needs the
``torchrl`` extra. A run writes, under ``--out``/<task>_s<seed>: ``curve.csv`` (success rate vs
env steps, deterministic evaluations on the fixed seeds of `baselines.run.evaluation`), ``curve.png``,
``losses.csv``, ``model.pt`` and ``summary.json``; ``checkpoint.zip`` while it runs.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import ClassVar

from baselines.ppo import torchrl_ppo
from baselines.run.method import Method
from coopskill_envs.core.cli import run_main


@dataclasses.dataclass
class MappoConfig(torchrl_ppo.TorchRLPpoConfig):
    """Settings of one MAPPO run (TorchRL; the critic sees the env's state())."""

    method: ClassVar[str] = "mappo"
    critic: ClassVar[str] = "state"


METHOD = Method("mappo", functools.partial(torchrl_ppo.compare_config, MappoConfig), torchrl_ppo.train,
                skip_reason=torchrl_ppo.missing_torchrl)


def main() -> None:
    torchrl_ppo.run_cli(MappoConfig, __doc__)


if __name__ == "__main__":
    run_main(main)
