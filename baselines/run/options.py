"""The settings every method's run shares, each declared once, in three layers that the methods'
configs extend:

* `MethodOptions`: the task, the seed, where the run's folder goes, the episode's length and the
  evaluation episodes; every method (``random_skills``, which trains nothing, extends it alone);
* `TrainingOptions`: the training budget and the evaluations along it, both in env steps (every
  trainer: ``rllib_ppo``, whose runs Ray places, extends it alone);
* `RunOptions`: what the trainers of this process add: checkpoints and ``--resume``, evaluating
  a saved ``--model``, progress lines, torch's threads and the device
  (`baselines.sac.sac_her.SacHerConfig`, `baselines.flat_marl.FlatMarlConfig`,
  `baselines.ppo.torchrl_ppo.TorchRLPpoConfig`).

The run's folder is `MethodOptions.run_dir` (`coopskill_envs.core.files.run_folder`'s layout,
``out/<method>/<task>_s<seed>``, or the folder given to ``--resume``), the task's keyword arguments
`MethodOptions.task_kwargs`: each computed here and nowhere else. A field's unit is in its
docstring; every count of steps is in env steps (one step of the task, every robot moving once).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar, Literal

from baselines.run.files import check_run_options
from coopskill_envs.core.checks import check_positive_int, check_seed
from coopskill_envs.core.files import run_folder


@dataclasses.dataclass
class MethodOptions:
    """Settings shared by every method's run."""

    task: str = "two_ant_reach_v0"
    """task name, one of coopskill_envs.list_envs()"""
    seed: int = 0
    """seed of the run: networks, exploration and training episodes (random_skills: its skills)"""
    out: Path = Path("runs")
    """the folder the run's folder goes under: out/<method>/<task>_s<seed>"""
    max_cycles: int | None = None
    """override the task's episode length, env steps (None: the task's default)"""
    eval_episodes: int = 20
    """evaluation episodes (the fixed evaluation seeds, deterministic actions)"""

    #: The method's name: the run folder's parent, and ``method`` in its summary.
    method: ClassVar[str] = "method"

    def __post_init__(self) -> None:
        import coopskill_envs

        coopskill_envs.check_env_name(self.task)
        check_seed("--seed", self.seed)
        check_positive_int("eval_episodes", self.eval_episodes)
        if self.max_cycles is not None:
            check_positive_int("max_cycles", self.max_cycles)

    @property
    def run_dir(self) -> Path:
        """The run's folder: out/<method>/<task>_s<seed> (`run_folder`); with ``--resume``, its folder."""
        resume = getattr(self, "resume", None)
        return Path(resume) if resume is not None else run_folder(self.out, self.method, self.task, self.seed)

    @property
    def task_kwargs(self) -> dict[str, Any]:
        """The task's keyword arguments that these options set (``max_cycles``)."""
        return {} if self.max_cycles is None else {"max_cycles": self.max_cycles}


@dataclasses.dataclass
class TrainingOptions(MethodOptions):
    """Settings shared by every trainer's run."""

    env_steps: int = 150_000
    """training budget, env steps (each moves every robot once; the hierarchy makes
    env_steps // skill_interval skill choices)"""
    eval_freq: int = 15_000
    """env steps between evaluations"""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive_int("env_steps", self.env_steps)
        check_positive_int("eval_freq", self.eval_freq)


@dataclasses.dataclass
class RunOptions(TrainingOptions):
    """Settings shared by the trainers that run in this process."""

    checkpoint_every: int | None = None
    """env steps between checkpoints (checkpoint.zip in the run folder; None: eval_freq; 0: none)"""
    resume: Path | None = None
    """continue the run in this folder from its checkpoint, with its saved settings"""
    model: Path | None = None
    """evaluate this saved model on the fixed evaluation seeds instead of training"""
    video: Path | None = None
    """with --model: write one evaluation episode as a video (.mp4 or .gif)"""
    progress: bool = True
    """show progress: a bar in a terminal, a plain line every log_every_s seconds and after each
    evaluation when stdout is not a terminal (a log file)"""
    log_every_s: float = 60.0
    """seconds between plain progress lines when stdout is not a terminal"""
    threads: int = 1
    """torch intra-op threads (1 is fastest for these small networks)"""
    device: Literal["auto", "cpu", "cuda"] = "auto"
    """where the networks run: auto = cuda if torch sees a GPU, else cpu"""
    validation_episodes: int | None = None
    """validation episodes beside each evaluation (fixed seeds disjoint from the evaluation's):
    they choose best_model.zip, the best policy of the run (None: as many as eval_episodes; 0: no
    validation, no best model)"""

    def __post_init__(self) -> None:
        super().__post_init__()
        check_positive_int("threads", self.threads)
        check_run_options(self)

    @property
    def validations(self) -> int:
        """The validation episodes of each evaluation (`validation_episodes`, None resolved)."""
        return self.eval_episodes if self.validation_episodes is None else self.validation_episodes
