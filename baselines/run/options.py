"""`RunOptions`: the settings every trainer's run shares, one dataclass that each trainer's config
extends (`baselines.sac.sac_her.SacHerConfig`, `baselines.flat_marl.FlatMarlConfig`,
`baselines.ppo.torchrl_ppo.TorchRLPpoConfig`): the task and seed, evaluation on the fixed seeds,
checkpoints and resuming, progress lines, and where the networks run. A trainer redeclares a field
where its default or its unit's wording differs."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Literal

from baselines.run.files import check_run_options


@dataclasses.dataclass
class RunOptions:
    """Settings shared by the trainers' runs."""

    task: str = "two_ant_reach_v0"
    """task name, one of coopskill_envs.list_envs()"""
    seed: int = 0
    """seed of the networks, the exploration and the training episodes"""
    eval_episodes: int = 20
    """evaluation episodes (fixed seeds, deterministic actions)"""
    validation_episodes: int | None = None
    """validation episodes beside each evaluation (fixed seeds disjoint from the evaluation's):
    they choose best_model.zip, the best policy of the run (None: as many as eval_episodes; 0: no
    validation, no best model)"""
    checkpoint_every: int | None = None
    """env steps between checkpoints (checkpoint.zip in the run folder; None: eval_freq; 0: none)"""
    resume: Path | None = None
    """continue the run in this folder from its checkpoint, with its saved settings"""
    eval: Path | None = None
    """evaluate this saved model instead of training"""
    video: Path | None = None
    """with --eval: write one evaluation episode as a video (.mp4 or .gif)"""
    progress: bool = True
    """show progress: a bar in a terminal, a plain line every log_every_s seconds and after each
    evaluation when stdout is not a terminal (a log file)"""
    log_every_s: float = 60.0
    """seconds between plain progress lines when stdout is not a terminal"""
    threads: int = 1
    """torch intra-op threads (1 is fastest for these small networks)"""
    device: Literal["auto", "cpu", "cuda"] = "auto"
    """where the networks run: auto = cuda if torch sees a GPU, else cpu"""

    @property
    def validations(self) -> int:
        """The validation episodes of each evaluation (`validation_episodes`, None resolved)."""
        return self.eval_episodes if self.validation_episodes is None else self.validation_episodes

    def check_run_options(self) -> None:
        """The checks of these options (`baselines.run.files.check_run_options`): a ValueError naming
        the option and value."""
        check_run_options(self)
