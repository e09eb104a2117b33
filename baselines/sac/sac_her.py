"""SB3 SAC (or sb3-contrib's TQC) with `HerReplayBuffer` on a goal-conditioned task env: what
`hier_her` and `flat_her` share.

A trainer module supplies a config (a subclass of :class:`SacHerConfig`) and a function that
builds its env (a `baselines.envs.goal_env.TaskGoalEnv`); this module trains, evaluates on fixed seeds
along the way, and writes the run folder: tensorboard logs, ``curve.csv``, ``curve.png``,
``model.zip`` and ``summary.json``, and a ``checkpoint.zip`` along the way that ``--resume RUN_DIR``
continues from, to the same final model bit for bit (`baselines.run`).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import torch
from sb3_contrib import TQC
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor

from baselines.envs.env_process import EnvProcess, PrefetchedCollection
from baselines.envs.goal_curriculum import GoalCurriculum, check_task_fits
from baselines.envs.goal_env import TaskGoalEnv
from baselines.envs.start_curriculum import StartCurriculum, check_demos_fit, load_demos
from baselines.run import checkpoints, describe_load_error, episodes, files
from baselines.run.eval_worker import ConcurrentSuccessEvalCallback
from baselines.run.evaluation import (
    SuccessEvalCallback,
    atomic_save,
    best_model_line,
    eval_seeds,
    evaluate,
    final_and_best,
    gradient_steps,
    plot_curve,
    write_video,
)
from baselines.run.exploration import ExplorationLog, bar_task_of
from baselines.run.options import RunOptions
from baselines.run.progress import TrainingProgress
from baselines.sac.fused_sac import FusedBF16SAC, FusedSAC
from baselines.sac.her import UnreachedGoalHerReplayBuffer
from baselines.sac.lean_updates import LeanActorStep
from baselines.sac.precision import BF16SAC, BF16TQC, BF16Updates, fused_adam_kwargs
from coopskill_envs.core.checks import check_positive_int
from primitives.precision import BF16_MODES, machine_line, resolve_bf16, resolve_device


@dataclasses.dataclass
class SacHerConfig(RunOptions):
    """Settings shared by the SAC + HER trainers."""

    n_sampled_goal: int = 4
    """HER: relabelled goals per real transition"""
    goal_selection_strategy: Literal["future", "final", "episode"] = "future"
    """HER: where relabelled goals come from"""
    her_redraws: int = 0
    """HER: draw a relabelled goal again, up to this many times, while the transition's start
    already reaches it (baselines.sac.her; 0: SB3's HerReplayBuffer as is)"""
    goal_curriculum: bool = False
    """train on goals pulled towards the bar's start, a fraction of the task goal's offset that
    rises as the training episodes succeed (baselines.envs.goal_curriculum; bar pushes only);
    evaluations use the task's goals, the reward stays the sparse success"""
    curriculum_start: float = 0.2
    """goal curriculum: the first fraction of the task goal's offset (centre and heading), in [0, 1]"""
    curriculum_step: float = 0.2
    """goal curriculum: the fraction's rise at each raise, in (0, 1]"""
    curriculum_promote_at: float = 0.5
    """goal curriculum: share of the last curriculum_window training episodes that must succeed
    for a raise, in (0, 1]"""
    curriculum_window: int = 10
    """goal curriculum: training episodes counted for each raise"""
    curriculum_heading_lead: float = 0.0
    """goal curriculum: how far the heading's fraction runs ahead of the centre's, in [0, 1] (1 with
    curriculum_start 0: the task's turns made in place first)"""
    demos: Path | None = None
    """a demonstrations file (experiments/record_demos.py): a share of the training episodes start
    on a demonstration's way, moved back towards its start as they succeed
    (baselines.envs.start_curriculum); evaluations use the task's resets, the reward stays the
    sparse success"""
    demo_count: int | None = None
    """how many of the file's demonstrations to use, its first ones (None: all)"""
    demo_share: float = 0.5
    """share of the training episodes that start on a demonstration, in (0, 1]"""
    demo_start: float = 0.1
    """start curriculum: the first depth, the share of a demonstration's steps left to the learner,
    in (0, 1]"""
    demo_step: float = 0.1
    """start curriculum: the depth's rise at each raise, in (0, 1]"""
    demo_promote_at: float = 0.5
    """start curriculum: share of the last demo_window demonstration-started episodes that must
    succeed for a raise, in (0, 1]"""
    demo_window: int = 10
    """start curriculum: demonstration-started training episodes counted for each raise"""
    algo: Literal["sac", "tqc"] = "sac"
    """the off-policy learner: SB3's SAC, or sb3-contrib's TQC (SAC with distributional critics whose
    top quantiles are dropped against overestimation; what the RL Zoo pairs with HER on Fetch push)"""
    learning_rate: float = 1e-3
    """Adam learning rate of actor, critics and entropy coefficient"""
    tau: float = 0.005
    """soft update coefficient of the target critics (SB3's default 0.005)"""
    batch_size: int = 256
    """minibatch size of each gradient step"""
    buffer_size: int = 3_000_000
    """replay capacity, env steps (the hierarchy stores one transition per skill choice:
    buffer_size // skill_interval of them)"""
    gamma: float = 0.95
    """discount per env step"""
    learning_starts: int = 10_000
    """env steps with random actions before learning (the hierarchy: rounded down to whole skill
    choices)"""
    train_freq: int = 10
    """env steps between updates, each of gradient_steps gradient steps (the hierarchy: rounded down
    to whole skill choices, at least one; 10 = every skill choice at skill_interval 10)"""
    gradient_steps: int = 1
    """gradient steps per update"""
    hidden_size: int = 256
    """hidden units per layer of actor and critics (two layers)"""
    terminate_on_success: bool = False
    """end episodes at success (biases HER's relabelled targets; see baselines.envs.hierarchy)"""
    strip: Path | None = None
    """with --model: write a PNG strip of frames of the first successful evaluation episode, from
    its start to its first success"""
    strip_frames: int = 5
    """frames in the --strip picture"""
    bf16: Literal["auto", "on", "off"] = "auto"
    """SAC's gradient steps in bf16 autocast (baselines.sac.precision.BF16SAC): auto = on where the CPU
    has bf16 units (AMX or avx512_bf16); weights, optimiser and losses stay fp32"""
    eval_process: bool = True
    """run the evaluations (all but the final one) in a second process on snapshots of the policy,
    concurrently with training (baselines.run.eval_worker); the curve is the same either way"""
    env_process: bool = True
    """step the training env in a second process, each step running while SAC makes the gradient
    step before it (baselines.envs.env_process): each action is chosen one gradient step earlier"""
    fused_updates: bool = True
    """SAC's losses in one graph with one backward pass per gradient step (baselines.sac.fused_sac;
    the actor reads the critics before their step, the hidden layers in bf16 where --bf16 is on);
    TQC keeps its own steps"""
    fused_adam: bool = True
    """Adam's fused kernel (one call for all parameters) for actor and critics, where this torch
    has it for the device (torch >= 2.4 on the CPU)"""

    #: The fields counted in env steps that SAC counts in its own steps (`in_trainer_steps`).
    ENV_STEP_FIELDS: ClassVar[tuple[str, ...]] = (
        "buffer_size", "learning_starts", "train_freq", "eval_freq", "checkpoint_every",
    )

    #: The fields that shape what a model's actions do (the hierarchy's skills): ``--model MODEL``
    #: refuses values other than those its run recorded (`check_eval_settings`). The episode's
    #: length is not one of them: a shorter evaluation (a video) is a choice, not a mistake.
    ENV_FIELDS: ClassVar[tuple[str, ...]] = ()

    #: Name of the method, the run folder's parent.
    method: ClassVar[str] = "sac_her"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("trainer_steps", "strip_frames", "batch_size", "buffer_size", "train_freq",
                     "gradient_steps", "hidden_size"):
            check_positive_int(name, getattr(self, name))
        if self.n_sampled_goal < 0 or self.learning_starts < 0 or self.her_redraws < 0:
            raise ValueError("n_sampled_goal, learning_starts and her_redraws must be >= 0")
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if not 0.0 < self.tau <= 1.0:
            raise ValueError(f"tau must be in (0, 1], got {self.tau}")
        if self.algo not in ALGORITHMS:
            raise ValueError(f"algo must be one of {sorted(ALGORITHMS)}, got {self.algo!r}")
        if self.bf16 not in BF16_MODES:
            raise ValueError(f"bf16 must be one of {list(BF16_MODES)}, got {self.bf16!r}")
        self.curriculum()  # a ValueError naming the field for a bad curriculum value
        if self.demos is not None:
            if self.goal_curriculum:
                raise ValueError("give --goal-curriculum or --demos, not both")
            if self.demo_count is not None and self.demo_count < 1:
                raise ValueError(f"--demo-count must be >= 1 (or None: all), got {self.demo_count}")
            self.start_curriculum()  # a DemoFileError or ValueError for a bad file or value

    def curriculum(self) -> GoalCurriculum | None:
        """A fresh goal curriculum of these settings for a training env (None: no curriculum)."""
        if not self.goal_curriculum:
            return None
        check_task_fits(self.task)
        return GoalCurriculum(start=self.curriculum_start, step=self.curriculum_step,
                              promote_at=self.curriculum_promote_at, window=self.curriculum_window,
                              heading_lead=self.curriculum_heading_lead)

    def start_curriculum(self) -> StartCurriculum | None:
        """A fresh start curriculum on the config's demonstrations for a training env (None: none)."""
        if self.demos is None:
            return None
        demos = load_demos(self.demos, task=self.task, count=self.demo_count)
        check_demos_fit(demos, task=self.task, task_kwargs=self.task_kwargs)
        return StartCurriculum(demos.demos, share=self.demo_share, start=self.demo_start, step=self.demo_step,
                               promote_at=self.demo_promote_at, window=self.demo_window)

    @property
    def steps_per_trainer_step(self) -> int:
        """Low-level task steps per step of SAC (1; the hierarchy's: skill_interval)."""
        return 1

    @property
    def trainer_steps(self) -> int:
        """The budget in SAC's steps: ``env_steps // steps_per_trainer_step``."""
        return self.env_steps // self.steps_per_trainer_step

    def in_trainer_steps(self, name: str) -> int | None:
        """Field ``name`` of `ENV_STEP_FIELDS` in SAC's own steps: rounded down to whole trainer
        steps, at least one where the field must be positive (None and 0 stay what they are)."""
        value = getattr(self, name)
        if value is None or value == 0:
            return value
        steps = value // self.steps_per_trainer_step
        return steps if name == "learning_starts" else max(1, steps)



#: Builds a trainer's env: ``make_env()`` the evaluation env, ``make_env(training=True)`` the
#: training env (with the config's goal curriculum), ``make_env(render_mode=...)`` a rendering one.
EnvFactory = Callable[..., TaskGoalEnv]


class CurriculumLog(BaseCallback):
    """Logs the training env's curricula: the goal curriculum's fraction (its info's
    ``goal_fraction``) as ``train/goal_fraction`` and the start curriculum's depth (``start_depth``)
    as ``train/start_depth``, to tensorboard, and prints a line at each raise."""

    def __init__(self, steps_per_action: int) -> None:
        super().__init__()
        self.steps_per_action = steps_per_action
        self.fraction: float | None = None
        self.depth: float | None = None

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            for key, attribute, what in (("goal_fraction", "fraction", "goal curriculum: fraction"),
                                         ("start_depth", "depth", "start curriculum: depth")):
                value = info.get(key)
                if value is None:
                    continue
                if getattr(self, attribute) is not None and value != getattr(self, attribute):
                    print(f"{what} {value:.2f} from env step {self.num_timesteps * self.steps_per_action}",
                          flush=True)
                setattr(self, attribute, value)
                self.logger.record(f"train/{key}", value)
        return True


#: ``algo`` -> (its fp32 class, its bf16-update class).
ALGORITHMS: dict[str, tuple[type[SAC | TQC], type[BF16Updates]]] = {
    "sac": (SAC, BF16SAC), "tqc": (TQC, BF16TQC),
}


#: The fused SAC classes, fp32 and bf16 (`baselines.sac.fused_sac`).
FUSED_SAC: tuple[type[FusedSAC], type[FusedSAC]] = (FusedSAC, FusedBF16SAC)


@dataclasses.dataclass(frozen=True)
class Placement:
    """Where SAC's networks run and whether its gradient steps are in bf16: ``config.device`` and
    ``config.bf16`` resolved (`placement`), once per run."""

    device: torch.device
    """the device of the networks"""
    bf16: bool
    """bf16 autocast of the gradient steps"""


def placement(config: SacHerConfig) -> Placement:
    """``config.device`` resolved (auto: cuda where torch sees a GPU), then ``config.bf16`` for it
    (auto: on where the CPU has bf16 units): what a run computes once and passes down."""
    device = resolve_device(config.device)
    return Placement(device, resolve_bf16(config.bf16, device))


def algorithm_class(config: SacHerConfig, where: Placement | None = None) -> type[SAC | TQC]:
    """``config.algo``'s class: with ``config.fused_updates`` and SAC, `FusedSAC` (`FusedBF16SAC`
    with bf16 updates, ``where.bf16``; None: `placement` of ``config``); else the bf16 version
    (`BF16SAC`, `BF16TQC`) with bf16 updates, or SB3's `SAC` / sb3-contrib's `TQC`, with
    `LeanActorStep` (the same arithmetic). With ``config.env_process`` `PrefetchedCollection` goes
    on top."""
    bf16_on = (where or placement(config)).bf16
    if config.fused_updates and config.algo == "sac":
        return composed(FUSED_SAC[bf16_on], prefetch=config.env_process, lean=False)
    plain, bf16 = ALGORITHMS[config.algo]
    return composed(bf16 if bf16_on else plain, prefetch=config.env_process)


@functools.cache
def composed(algorithm: type[SAC | TQC], *, prefetch: bool, lean: bool = True) -> type[SAC | TQC]:
    """``algorithm`` with `LeanActorStep` (``lean``) and, with ``prefetch``, `PrefetchedCollection`
    (one class per combination, made once; a saved model is the algorithm's own, see
    `saved_algorithm`)."""
    mixins = ((PrefetchedCollection,) if prefetch else ()) + ((LeanActorStep,) if lean else ())
    name = ("Prefetched" if prefetch else "") + ("Lean" if lean else "") + algorithm.__name__
    doc = (f"{algorithm.__name__} with {', '.join(m.__name__ for m in mixins)}." if mixins
           else algorithm.__doc__)
    return type(name, (*mixins, algorithm), {"__module__": __name__, "__doc__": doc})


def build_model(config: SacHerConfig, env, where: Placement | None = None) -> SAC | TQC:
    """SAC (TQC) + HER as configured, on ``where`` (None: `placement` of ``config``): its device,
    the bf16 class with bf16 updates."""
    where = where or placement(config)
    device = where.device
    return algorithm_class(config, where)(
        "MultiInputPolicy",
        env,
        # SB3's own class where nothing is redrawn: the runs and pins made before baselines.sac.her
        # stay what they were, down to the pickled buffer in a checkpoint.
        replay_buffer_class=UnreachedGoalHerReplayBuffer if config.her_redraws else HerReplayBuffer,
        replay_buffer_kwargs={
            "n_sampled_goal": config.n_sampled_goal,
            "goal_selection_strategy": config.goal_selection_strategy,
            **({"redraws": config.her_redraws} if config.her_redraws else {}),
        },
        learning_rate=config.learning_rate,
        tau=config.tau,
        buffer_size=config.in_trainer_steps("buffer_size"),
        batch_size=config.batch_size,
        gamma=config.gamma,
        learning_starts=config.in_trainer_steps("learning_starts"),
        train_freq=config.in_trainer_steps("train_freq"),
        gradient_steps=config.gradient_steps,
        policy_kwargs={"net_arch": [config.hidden_size, config.hidden_size],
                       **fused_adam_kwargs(config.fused_adam, device)},
        tensorboard_log=str(config.run_dir / "tb"),
        seed=config.seed,
        device=device,
        verbose=0,
    )


def demo_count(config: SacHerConfig) -> int:
    """How many demonstrations the run learns from (0: none), for its summary and the tables."""
    curriculum = config.start_curriculum()
    return 0 if curriculum is None else len(curriculum.demos)


def saved_algorithm(path: Path) -> str:
    """Which of `ALGORITHMS` saved the SB3 model file at ``path`` (its policy class's module), so
    that ``--model`` reads a TQC model without ``--algo``; a ValueError for an unreadable file."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            module = json.loads(archive.read("data"))["policy_class"]["__module__"]
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile) as error:
        raise ValueError(f"--model: {path} is not a readable SB3 model ({error})") from error
    if module.startswith("sb3_contrib.tqc"):
        return "tqc"
    if module.startswith("stable_baselines3.sac"):
        return "sac"
    raise ValueError(f"--model: {path} holds a {module} policy, expected one of {sorted(ALGORITHMS)}")


def train(config: SacHerConfig, make_env: EnvFactory) -> dict[str, Any]:
    """Train, evaluate along the way, save; returns the run summary (also in summary.json).

    With ``config.resume`` (a config from `baselines.run.checkpoints.resumed_config`) the run continues from
    the checkpoint in that folder; ``wall_time_s`` then counts this process's training only.
    """
    torch.set_num_threads(config.threads)
    where = placement(config)
    run_dir = config.run_dir
    files.prepare_run_dir(run_dir, resuming=config.resume is not None, method=config.method)
    eval_env = make_env()
    # One env per process that steps it: the env process's local view (spaces, compute_reward)
    # is the evaluation env.
    make_training_env = functools.partial(make_env, training=True)
    recorder = (EnvProcess(make_training_env, local=eval_env) if config.env_process
                else episodes.EpisodeRecorder(make_training_env()))
    env = Monitor(recorder)
    steps_per_action = eval_env.steps_per_action
    if config.resume is None:
        checkpoint = None
        env.reset(seed=config.seed)
        model = build_model(config, env, where)
    else:
        checkpoint = checkpoints.read_checkpoint(run_dir)
        model = checkpoints.load_model(algorithm_class(config, where), checkpoint, env,
                                       device=where.device, tensorboard_log=run_dir / "tb")
    eval_kwargs = dict(
        eval_freq=config.in_trainer_steps("eval_freq"), episodes=config.eval_episodes,
        steps_per_env_step=lambda: int(model.num_timesteps * steps_per_action),
        curve_path=run_dir / "curve.csv", validation_episodes=config.validations,
    )
    callback = (ConcurrentSuccessEvalCallback(eval_env, make_env=make_env, **eval_kwargs)
                if config.eval_process else SuccessEvalCallback(eval_env, **eval_kwargs))
    every = config.in_trainer_steps("eval_freq" if config.checkpoint_every is None else "checkpoint_every")
    bar_task = bar_task_of(eval_env)
    exploration = ExplorationLog(bar_task) if bar_task is not None else None
    checkpointer = checkpoints.Checkpointer(
        run_dir, every=every,
        config=config, eval_callback=callback, recorder=recorder, monitor=env,
        stateful={} if exploration is None else {"exploration": exploration},
    )
    if checkpoint is not None:
        checkpoints.restore_state(model, checkpoint, eval_callback=callback, checkpointer=checkpointer,
                                  recorder=recorder, monitor=env)
    progress = TrainingProgress(config.method, total=config.trainer_steps, rows=callback.rows,
                                enabled=config.progress, log_every_s=config.log_every_s,
                                done=model.num_timesteps)
    start = time.perf_counter()
    curriculum_log = CurriculumLog(steps_per_action)
    model.learn(config.trainer_steps - model.num_timesteps,
                callback=[progress, callback, checkpointer, curriculum_log,
                          *([] if exploration is None else [exploration])],
                progress_bar=False, tb_log_name="sac_her", reset_num_timesteps=checkpoint is None)
    wall = time.perf_counter() - start
    progress.close()
    atomic_save(model, run_dir / "model.zip")
    plot_curve(run_dir / "curve.csv", run_dir / "curve.png", title=f"{config.method} on {config.task}")
    summary = {
        "method": config.method, "task": config.task, "seed": config.seed,
        "trainer_steps": config.trainer_steps, "low_level_steps": config.trainer_steps * steps_per_action,
        "gradient_steps": gradient_steps(model),
        "wall_time_s": round(wall, 1), **final_and_best(callback.rows),
        # The goal curriculum's last training fraction (None: no curriculum, or no step this process).
        "goal_fraction": curriculum_log.fraction,
        # The start curriculum's last depth (None: no demonstrations, or no step this process).
        "start_depth": curriculum_log.depth,
        "demos": None if config.demos is None else {"file": str(config.demos), "count": demo_count(config)},
        # Training episodes whose bar went half the way its goal asks (`baselines.run.exploration`).
        **({} if exploration is None else exploration.summary()),
        # What "auto" resolved to here: bf16 updates and the device change the run's numbers.
        "algo": config.algo, "bf16": isinstance(model, (BF16Updates, FusedBF16SAC)),
        "fused_updates": isinstance(model, FusedSAC), "device": str(model.device),
        "machine": machine_line(),
        "config": files.config_values(config),
    }
    files.finish_run(run_dir, summary)
    env.close()
    eval_env.close()
    return summary


def evaluate_saved(config: SacHerConfig, make_env: EnvFactory) -> dict[str, Any]:
    """Evaluate ``config.model`` on the fixed seeds; optionally write ``config.video``."""
    path = Path(config.model)
    if not path.is_file():
        raise ValueError(f"--model: no saved model at {path}")
    check_eval_settings(config, path)
    algorithm = ALGORITHMS[saved_algorithm(path)][0]
    env = make_env(render_mode="rgb_array" if config.video or config.strip else None)
    try:
        # HerReplayBuffer needs the env to rebuild itself, even for prediction only.
        model = algorithm.load(path, env=env, device=resolve_device(config.device))
    except Exception as error:  # SB3 raises zipfile/pickle errors of many kinds for a bad file
        env.close()
        if "spaces do not match" in str(error):  # SB3's check_for_correct_spaces
            raise ValueError(f"--model: {path} was trained on another task or setting ({error})") from error
        raise ValueError(
            f"--model: {path} is not a readable SB3 model ({describe_load_error(error)})"
        ) from error
    predict = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    if config.strip is not None:
        seed = write_success_strip(predict, env, config.strip, episodes=config.eval_episodes,
                                   frames=config.strip_frames)
        print(f"strip of evaluation episode seed {seed} (the first successful one) in {config.strip}"
              if seed is not None else
              f"no successful episode in {config.eval_episodes} evaluation episodes: no strip written")
    if config.video is not None:
        frames: list[np.ndarray] = []
        env.low_level_hook = lambda: frames.append(env.render())
        evaluate(predict, env, episodes=1)
        env.low_level_hook = None
        write_video(frames, config.video, fps=env.metadata["render_fps"])
    result = evaluate(predict, env, episodes=config.eval_episodes)
    env.close()
    return dataclasses.asdict(result)


def check_eval_settings(config: SacHerConfig, model: Path) -> None:
    """A ValueError where the settings that shape the env (``ENV_FIELDS``: the hierarchy's
    primitives, skill interval and action scale) differ from those the model's run recorded in its
    ``summary.json`` beside it: the spaces would still fit, and the model would be evaluated
    silently over other skills. Nothing to check without a summary (a model copied alone)."""
    try:
        trained = json.loads((model.parent / "summary.json").read_text()).get("config", {})
    except (OSError, ValueError, AttributeError):
        return
    if trained.get("task", config.task) != config.task:
        return  # SB3's space check names another task; a task with the same spaces is the user's call
    differ = {
        name: (trained[name], getattr(config, name)) for name in type(config).ENV_FIELDS
        if name in trained and not _same_setting(trained[name], getattr(config, name))
    }
    if differ:
        flags = " ".join(f"--{name.replace('_', '-')} {was}" for name, (was, _) in differ.items())
        given = ", ".join(f"{name}={now!r}" for name, (_, now) in differ.items())
        raise ValueError(f"--model: {model} was trained with {flags} (its summary.json), this command has "
                         f"{given}; pass the same flags to evaluate it as it was trained")


def _same_setting(trained: Any, given: Any) -> bool:
    """Equal, a policy file's path compared as an absolute path (the run may have been given a
    relative one)."""
    if isinstance(trained, str) and isinstance(given, str) and trained.endswith(".pt"):
        return Path(trained).resolve() == Path(given).resolve()
    return trained == given


def write_success_strip(predict: Callable[[Any], np.ndarray], env: TaskGoalEnv, path: Path, *, episodes: int,
                        frames: int) -> int | None:
    """A strip (`coopskill_envs.play.write_strip`) of the first of the ``episodes`` fixed-seed
    evaluation episodes that succeeds, from its start to the end of the step where it first
    succeeds, its frames spread over every low-level step (the hierarchy's ``low_level_hook``;
    for another env, every step of its own); returns that episode's seed, or None (no file)."""
    from coopskill_envs.play import write_strip

    per_low_level_step = hasattr(env, "low_level_hook")
    try:
        for seed in eval_seeds(episodes):
            observation, _ = env.reset(seed=seed)
            shots, done = [env.render()], False
            if per_low_level_step:
                env.low_level_hook = lambda: shots.append(env.render())  # noqa: B023 (this episode's)
            while not done:
                observation, _, terminated, truncated, info = env.step(predict(observation))
                if not per_low_level_step:
                    shots.append(env.render())
                if info.get("is_success", False):
                    with files.atomic_path(Path(path)) as temp:
                        write_strip(shots, temp, count=min(frames, len(shots)))
                    return seed
                done = terminated or truncated
    finally:
        if per_low_level_step:
            env.low_level_hook = None
    return None


def run_cli(config: SacHerConfig, make_env: EnvFactory) -> None:
    """What ``main`` of a trainer does with its parsed config."""
    if config.model is not None:
        print(json.dumps(evaluate_saved(config, make_env), indent=2))
        return
    summary = train(config, make_env)
    final = summary["final_eval"]
    print(
        f"{config.method} on {config.task} seed {config.seed}: success rate "
        f"{final['success_rate']:.2f} (at any low-level step {final['any_step_success_rate']:.2f}, "
        f"at episode end {final['final_success_rate']:.2f}) after "
        f"{summary['low_level_steps']} low-level steps in {summary['wall_time_s']:.0f} s; "
        f"{best_model_line(summary)}outputs in {config.run_dir}"
    )
