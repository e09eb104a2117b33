"""Flat multi-agent RL: one parameter-shared SB3 policy for every robot, on the raw task.

    python -m baselines.flat_marl                                  # PPO on two_ant_reach_v0
    python -m baselines.flat_marl --task two_ant_reach_v0 --env-steps 150000 --algo sac
    python -m baselines.flat_marl --vectorization batched --step-threads 2
    python -m baselines.flat_marl --model runs/flat_marl/two_ant_reach_v0_s0/model.zip
    python -m baselines.flat_marl --resume runs/flat_marl/two_ant_reach_v0_s0   # after a kill
    python -m baselines.play --task two_ant_reach_v0 --model MODEL --video out.mp4

The "flat MARL" row of the results table: no skills and no hierarchy, each robot acts on its own
observation every env step with the same network (parameter sharing), learning from the sparse
success reward alone. PettingZoo -> SuperSuit -> SB3: ``pettingzoo_env_to_vec_env_v1`` makes each
agent of a task one sub-env, ``concat_vec_envs_v1`` stacks ``num_copies`` copies (in worker
processes when ``num_workers > 0``), and SB3 sees ``num_copies * n_agents`` sub-envs. With
``--vectorization batched`` the copies are `baselines.envs.vector_sb3.BatchedVecEnv` instead (one
process, physics in threads), the same layout.

``--checkpoint-every`` writes ``checkpoint.zip`` in the run folder and ``--resume RUN_DIR``
continues from it to the uninterrupted run's model, bit for bit (`baselines.run`); with
``--num-workers`` > 0 the copies' episodes in progress, in SuperSuit's worker processes, restart
there instead.

``--env-steps`` is a budget in env steps of the team (each step moves every robot once), the unit
of ``hier_her``'s low-level steps, so the two rows of the table compare equal budgets; SAC's
``--buffer-size`` and ``--learning-starts`` count env steps too (SB3's counts are their agent
transitions, times the robots). A run writes, under ``out/flat_marl/<task>_s<seed>`` (a PPO run
and a SAC run of the same task and seed share it: give one another ``--out``): tensorboard logs,
``curve.csv`` (success rate vs env steps, deterministic
evaluations on the fixed seeds of `baselines.run.evaluation`), ``curve.png``, ``model.zip`` and
``summary.json``.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import supersuit as ss
import torch
import tyro
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecMonitor
from supersuit.vector.sb3_vector_wrapper import SB3VecEnvWrapper

import coopskill_envs
from baselines.play import load_sb3_model
from baselines.run import checkpoints, episodes, files
from baselines.run.evaluation import (
    StackedAgentsEnv,
    SuccessEvalCallback,
    atomic_save,
    best_model_line,
    eval_task_kwargs,
    evaluate,
    final_and_best,
    gradient_steps,
    plot_curve,
    write_video,
)
from baselines.run.method import Budget, Method
from baselines.run.options import RunOptions
from baselines.run.progress import TrainingProgress
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from primitives.precision import resolve_device


@dataclasses.dataclass
class FlatMarlConfig(RunOptions):
    """Settings of one parameter-shared flat MARL run."""

    algo: Literal["ppo", "sac"] = "ppo"
    """SB3 algorithm of the shared policy"""
    num_copies: int = 8
    """copies of the task stepped together (SB3 sees num_copies * n_agents sub-envs)"""
    vectorization: Literal["supersuit", "batched"] = "supersuit"
    """supersuit: concat_vec_envs_v1; batched: baselines.envs.vector_sb3 (threads, one process)"""
    num_workers: int = 0
    """supersuit: worker processes that step the copies (0: all in this process)"""
    step_threads: int = 1
    """batched: threads that step the copies (--threads is torch's)"""
    learning_rate: float = 3e-4
    """Adam learning rate"""
    gamma: float = 0.99
    """discount per env step"""
    batch_size: int = 256
    """minibatch size of each gradient step, agent transitions"""
    hidden_size: int = 256
    """hidden units per layer of the policy and value networks (two layers)"""
    n_steps: int = 256
    """ppo: env steps per copy between updates (the rollout is n_steps * sub-envs transitions)"""
    n_epochs: int = 10
    """ppo: passes over each rollout"""
    buffer_size: int = 500_000
    """sac: replay capacity, env steps (each stores one transition per robot)"""
    learning_starts: int = 5_000
    """sac: env steps of random actions before learning"""
    render_preset: Literal["default", "fast"] = "default"
    """look of the video: MuJoCo's default, or fast (no shadows, reflections, multisampling)"""

    method: ClassVar[str] = "flat_marl"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("num_copies", "step_threads", "batch_size", "hidden_size", "n_steps", "n_epochs",
                     "buffer_size"):
            check_positive_int(name, getattr(self, name))
        if self.num_workers < 0 or self.learning_starts < 0:
            raise ValueError(
                f"num_workers and learning_starts must be >= 0, got {self.num_workers} and "
                f"{self.learning_starts}"
            )
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")


class SeededSuperSuitVecEnv(SB3VecEnvWrapper):
    """SuperSuit's SB3 wrapper with the two things SB3 expects of a `VecEnv` and it lacks.

    * ``seed(s)``: SB3 calls it when the algorithm gets a seed, and SuperSuit's vector envs have
      none (PettingZoo seeds through ``reset``). The seed is kept for the next ``reset``, which
      gives copy ``c`` the seed ``s + c`` (SuperSuit's `ConcatVecEnv`).
    * ``info["TimeLimit.truncated"]``, so that SB3 bootstraps the value of an episode cut off by
      ``max_cycles`` instead of treating it as a terminal state.
    * ``get_attr("render_mode")``, which SB3's wrappers (`VecMonitor`) ask for.
    """

    def __init__(self, venv) -> None:
        super().__init__(venv)
        self._next_seed: int | None = None

    def seed(self, seed: int | None = None) -> list[int | None]:
        self._next_seed = seed
        return [seed for _ in range(self.num_envs)]

    def reset(self, seed: int | None = None, options: dict | None = None) -> np.ndarray:
        seed, self._next_seed = (self._next_seed if seed is None else seed), None
        observations, self.reset_infos = self.venv.reset(seed=seed, options=options)
        return observations

    def get_attr(self, attr_name: str, indices=None) -> list:
        if attr_name == "render_mode":
            return [self.render_mode for _ in self._get_indices(indices)]
        return super().get_attr(attr_name, indices)

    def step_wait(self):
        observations, rewards, terminations, truncations, infos = self.venv.step_wait()
        for info, terminated, truncated in zip(infos, terminations, truncations):
            info["TimeLimit.truncated"] = bool(truncated and not terminated)
        return observations, rewards, np.logical_or(terminations, truncations), infos


def make_vec_env(config: FlatMarlConfig) -> VecEnv:
    """The training `VecEnv`: ``num_copies`` copies x agents, through SuperSuit or batched, under
    SB3's `VecMonitor`; copies in this process are recorded for checkpoints
    (`baselines.run.episodes.VecEpisodeRecorder`)."""
    if config.vectorization == "batched":
        from baselines.envs.vector_sb3 import BatchedVecEnv

        venv = BatchedVecEnv(config.task, config.num_copies, num_threads=config.step_threads,
                             **config.task_kwargs)
        copies = list(venv.batch.envs)
    else:
        env = coopskill_envs.load_env_module(config.task).parallel_env(**config.task_kwargs)
        venv = ss.pettingzoo_env_to_vec_env_v1(env)
        venv = ss.concat_vec_envs_v1(venv, config.num_copies, num_cpus=config.num_workers,
                                     base_class="gymnasium")
        # SuperSuit's ConcatVecEnv keeps its copies here; its worker processes (num_workers > 0) do not
        copies = [vec_env.par_env for vec_env in venv.vec_envs] if config.num_workers == 0 else None
        venv = SeededSuperSuitVecEnv(venv)
    return VecMonitor(venv if copies is None else episodes.VecEpisodeRecorder(venv, copies))


def make_eval_env(config: FlatMarlConfig, *, render_mode: str | None = None) -> StackedAgentsEnv:
    """One copy of the task as the shared policy sees it (stacked agent observations), with
    termination off (`baselines.run.evaluation.eval_task_kwargs`)."""
    env = coopskill_envs.load_env_module(config.task).parallel_env(
        render_mode=render_mode, **eval_task_kwargs(config.task_kwargs)
    )
    return StackedAgentsEnv(env)


def build_model(config: FlatMarlConfig, venv: VecEnv, device: torch.device) -> BaseAlgorithm:
    """The shared policy's SB3 model on ``device``; SAC's buffer and warm-up, given in env steps,
    in SB3's agent transitions (each env step stores one per robot)."""
    n_agents = venv.num_envs // config.num_copies
    common = dict(
        learning_rate=config.learning_rate, gamma=config.gamma, batch_size=config.batch_size,
        policy_kwargs={"net_arch": [config.hidden_size, config.hidden_size]},
        tensorboard_log=str(config.run_dir / "tb"), seed=config.seed,
        device=device, verbose=0,
    )
    if config.algo == "ppo":
        return PPO("MlpPolicy", venv, n_steps=config.n_steps, n_epochs=config.n_epochs, **common)
    return SAC("MlpPolicy", venv, buffer_size=config.buffer_size * n_agents,
               learning_starts=config.learning_starts * n_agents, **common)


def train(config: FlatMarlConfig) -> dict:
    """Train, evaluate along the way, save; returns the run summary (also in summary.json).
    A config with ``resume`` set is the run's saved one (`baselines.run.checkpoints.resumed_config`),
    and the run continues from its checkpoint."""
    torch.set_num_threads(config.threads)
    device = resolve_device(config.device)
    run_dir = config.run_dir
    files.prepare_run_dir(run_dir, resuming=config.resume is not None, method=config.method)
    venv = make_vec_env(config)
    n_agents = venv.num_envs // config.num_copies
    eval_env = make_eval_env(config)
    if config.resume is None:
        checkpoint = None
        model = build_model(config, venv, device)
    else:
        checkpoint = checkpoints.read_checkpoint(run_dir)
        model = checkpoints.load_model({"ppo": PPO, "sac": SAC}[config.algo], checkpoint, venv,
                                       device=device, tensorboard_log=run_dir / "tb")
    # One callback call is one step of every copy: num_copies env steps, num_envs agent transitions.
    callback = SuccessEvalCallback(
        eval_env, eval_freq=max(1, config.eval_freq // config.num_copies), episodes=config.eval_episodes,
        steps_per_env_step=lambda: int(model.num_timesteps // n_agents),
        curve_path=run_dir / "curve.csv", validation_episodes=config.validations,
    )
    every = config.eval_freq if config.checkpoint_every is None else config.checkpoint_every
    recorder = venv.venv if isinstance(venv.venv, episodes.VecEpisodeRecorder) else None
    checkpointer = checkpoints.Checkpointer(run_dir, every=every * n_agents, config=config,
                                            eval_callback=callback, recorder=recorder, monitor=venv)
    if checkpoint is not None:
        checkpoints.restore_state(model, checkpoint, eval_callback=callback, checkpointer=checkpointer,
                                  recorder=recorder, monitor=venv,
                                  fresh_reset_seed=config.seed + model.num_timesteps)
    # Counted in team steps, the unit of --env-steps: SB3's own bar counts agent transitions.
    progress = TrainingProgress(
        f"flat_marl ({config.algo})", total=config.env_steps, units_per_call=config.num_copies,
        rows=callback.rows, row_step="low_level_steps", enabled=config.progress,
        log_every_s=config.log_every_s, done=model.num_timesteps // n_agents,
    )
    start = time.perf_counter()
    model.learn(config.env_steps * n_agents - model.num_timesteps,
                callback=[progress, callback, checkpointer], progress_bar=False,
                tb_log_name=config.algo, reset_num_timesteps=checkpoint is None)
    wall = time.perf_counter() - start
    progress.close()
    atomic_save(model, run_dir / "model.zip")
    plot_curve(run_dir / "curve.csv", run_dir / "curve.png",
               title=f"flat_marl ({config.algo}) on {config.task}")
    summary = {
        "method": config.method, "algo": config.algo, "task": config.task, "seed": config.seed,
        "low_level_steps": int(model.num_timesteps // n_agents), "agent_transitions": model.num_timesteps,
        "gradient_steps": gradient_steps(model),
        "wall_time_s": round(wall, 1), **final_and_best(callback.rows),
        "config": files.config_values(config),
    }
    files.finish_run(run_dir, summary)
    venv.close()
    eval_env.close()
    return summary


def evaluate_saved(config: FlatMarlConfig) -> dict:
    """Evaluate ``config.model`` on the fixed seeds; optionally write ``config.video``."""
    model = load_sb3_model(Path(config.model))
    env = make_eval_env(config, render_mode="rgb_array" if config.video else None)
    task = env.env
    expected = (task.observation_space(task.possible_agents[0]).shape,
                task.action_space(task.possible_agents[0]).shape)
    given = (model.observation_space.shape, model.action_space.shape)
    if given != expected:
        env.close()
        raise ValueError(f"--model: {config.model} has observation and action shapes {given}, expected one "
                         f"agent's {expected} of {config.task} (a model of another task?)")
    env.env.render_preset = config.render_preset
    predict = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    if config.video is not None:
        frames: list[np.ndarray] = []
        evaluate(predict, env, episodes=1, on_step=lambda _seed, _info: frames.append(env.render()))
        write_video(frames, config.video, fps=env.env.metadata["render_fps"])
    result = evaluate(predict, env, episodes=config.eval_episodes)
    env.close()
    return dataclasses.asdict(result)


def compare_config(task: str, seed: int, budget: Budget, out: Path) -> FlatMarlConfig:
    """The comparison's run (PPO): the budget in team steps, under ``out/flat_marl``."""
    steps = budget.env_steps
    return FlatMarlConfig(
        task=task, seed=seed, eval_episodes=budget.eval_episodes, out=out,
        progress=False, env_steps=steps, eval_freq=max(1, steps // budget.evaluations),
    )


METHOD = Method("flat_marl", compare_config, train)

#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--num-cpus": "--num-workers (worker processes)"}



def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(FlatMarlConfig, description=__doc__,
                          args=check_retired_flags(sys.argv[1:], RETIRED_FLAGS))
    config = checkpoints.resumed_config(config)
    if config.model is not None:
        print(json.dumps(evaluate_saved(config), indent=2))
        return
    summary = train(config)
    final = summary["final_eval"]
    print(
        f"{config.task} {config.algo} seed {config.seed}: success rate {final['success_rate']:.2f} "
        f"(at episode end {final['final_success_rate']:.2f}) after {summary['low_level_steps']} "
        f"env steps in {summary['wall_time_s']:.0f} s; "
        f"{best_model_line(summary)}outputs in {config.run_dir}"
    )


if __name__ == "__main__":
    run_main(main)
