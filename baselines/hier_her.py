"""SAC + Hindsight Experience Replay over skills: the meta policy of the seed paper's Algorithm 2.

    python -m baselines.hier_her                          # two_ant_reach_v0, shipped primitives
    python -m baselines.hier_her --task two_ant_bar_push_v0 --timesteps 40000 --seed 1
    python -m baselines.hier_her --eval runs/hier_her/two_ant_reach_v0_s0/model.zip
    python -m baselines.hier_her --eval MODEL --video rollout.mp4

Every ``skill_interval`` low-level steps the meta policy picks one skill per robot for
`baselines.hierarchy.SkillHierarchyEnv`; Stable-Baselines3's SAC learns from the sparse success
reward alone, with `HerReplayBuffer` relabelling goals (strategy ``future``). A run writes, under
``--out``: tensorboard logs, ``curve.csv`` (success rate vs low-level env steps, from
deterministic evaluations on fixed seeds), ``curve.png`` and ``model.zip``.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Literal

import numpy as np
import torch
import tyro
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.monitor import Monitor

import coopskill_envs
from baselines.evaluation import SuccessEvalCallback, atomic_save, evaluate, plot_curve, write_video
from baselines.hierarchy import SkillHierarchyEnv


@dataclasses.dataclass
class HierHerConfig:
    """Settings of one hierarchical SAC + HER run."""

    task: str = "two_ant_reach_v0"
    """task name, one of coopskill_envs.list_envs()"""
    seed: int = 0
    """seed of the networks, the exploration and the training episodes"""
    timesteps: int = 15_000
    """meta-level steps to train (each is skill_interval low-level env steps)"""
    primitives: str = "shipped"
    """'shipped' for the package's primitives per robot kind, or a policy.pt path for all robots"""
    skill_interval: int = 10
    """low-level env steps per skill choice (the paper's d)"""
    max_cycles: int | None = None
    """override the task's episode length, low-level env steps (None: the task's default)"""
    n_sampled_goal: int = 4
    """HER: relabelled goals per real transition"""
    goal_selection_strategy: Literal["future", "final", "episode"] = "future"
    """HER: where relabelled goals come from"""
    learning_rate: float = 1e-3
    """Adam learning rate of actor, critics and entropy coefficient"""
    batch_size: int = 256
    """minibatch size of each gradient step"""
    buffer_size: int = 300_000
    """replay capacity, meta-level transitions"""
    gamma: float = 0.95
    """discount per meta-level step"""
    learning_starts: int = 1_000
    """meta-level steps of random skills before learning"""
    gradient_steps: int = 1
    """gradient steps per meta-level step"""
    net_width: int = 256
    """hidden units per layer of actor and critics (two layers)"""
    eval_freq: int = 1_500
    """meta-level steps between evaluations"""
    eval_episodes: int = 20
    """evaluation episodes (fixed seeds, deterministic skills)"""
    terminate_on_success: bool = False
    """end episodes at success (biases HER's relabelled targets; see SkillHierarchyEnv)"""
    out: Path = Path("runs/hier_her")
    """output folder; the run goes to out/<task>_s<seed>"""
    eval: Path | None = None
    """evaluate this saved model instead of training"""
    video: Path | None = None
    """with --eval: write one evaluation episode as a video (.mp4 or .gif)"""
    progress_bar: bool = True
    """show SB3's progress bar"""
    torch_threads: int = 1
    """torch intra-op threads (1 is fastest for these small networks)"""

    def __post_init__(self) -> None:
        if self.task not in coopskill_envs.list_envs():
            raise ValueError(f"task must be one of {coopskill_envs.list_envs()}, got {self.task!r}")
        for name in ("timesteps", "skill_interval", "batch_size", "buffer_size", "eval_freq",
                     "eval_episodes", "gradient_steps", "net_width", "torch_threads"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.n_sampled_goal < 0 or self.learning_starts < 0:
            raise ValueError("n_sampled_goal and learning_starts must be >= 0")
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if self.video is not None and self.eval is None:
            raise ValueError("--video needs --eval MODEL")

    @property
    def run_dir(self) -> Path:
        return self.out / f"{self.task}_s{self.seed}"


def make_env(
    config: HierHerConfig, *, render_mode: str | None = None, primitives=None
) -> SkillHierarchyEnv:
    """The hierarchy env of a run; ``primitives`` (policy objects) overrides ``config.primitives``."""
    if primitives is None and config.primitives != "shipped":
        primitives = config.primitives
    task_kwargs = {} if config.max_cycles is None else {"max_cycles": config.max_cycles}
    return SkillHierarchyEnv(
        config.task, primitives=primitives, skill_interval=config.skill_interval,
        terminate_on_success=config.terminate_on_success, render_mode=render_mode,
        task_kwargs=task_kwargs,
    )


def build_model(config: HierHerConfig, env) -> SAC:
    return SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={
            "n_sampled_goal": config.n_sampled_goal,
            "goal_selection_strategy": config.goal_selection_strategy,
        },
        learning_rate=config.learning_rate,
        buffer_size=config.buffer_size,
        batch_size=config.batch_size,
        gamma=config.gamma,
        learning_starts=config.learning_starts,
        gradient_steps=config.gradient_steps,
        policy_kwargs={"net_arch": [config.net_width, config.net_width]},
        tensorboard_log=str(config.run_dir / "tb"),
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def train(config: HierHerConfig, *, primitives=None) -> dict:
    """Train, evaluate along the way, save; returns the run summary (also in summary.json)."""
    torch.set_num_threads(config.torch_threads)
    run_dir = config.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    env = Monitor(make_env(config, primitives=primitives))
    env.reset(seed=config.seed)
    eval_env = make_env(config, primitives=primitives)
    model = build_model(config, env)
    callback = SuccessEvalCallback(
        eval_env, eval_freq=config.eval_freq, episodes=config.eval_episodes,
        steps_per_env_step=lambda: int(model.num_timesteps * config.skill_interval),
        curve_path=run_dir / "curve.csv",
    )
    start = time.perf_counter()
    model.learn(config.timesteps, callback=callback, progress_bar=config.progress_bar, tb_log_name="sac_her")
    wall = time.perf_counter() - start
    atomic_save(model, run_dir / "model.zip")
    plot_curve(run_dir / "curve.csv", run_dir / "curve.png", title=f"hier_her on {config.task}")
    summary = {
        "method": "hier_her", "task": config.task, "seed": config.seed,
        "meta_steps": config.timesteps, "low_level_steps": config.timesteps * config.skill_interval,
        "wall_time_s": round(wall, 1), "final_eval": callback.rows[-1],
        "config": {k: str(v) for k, v in dataclasses.asdict(config).items()},
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    env.close()
    eval_env.close()
    return summary


def evaluate_saved(config: HierHerConfig, *, primitives=None) -> dict:
    """Evaluate ``config.eval`` on the fixed seeds; optionally write ``config.video``."""
    path = Path(config.eval)
    if not path.is_file():
        raise ValueError(f"--eval: no saved model at {path}")
    env = make_env(config, render_mode="rgb_array" if config.video else None, primitives=primitives)
    try:
        # HerReplayBuffer needs the env to rebuild itself, even for prediction only.
        model = SAC.load(path, env=env, device="cpu")
    except Exception as error:  # SB3 raises zipfile/pickle errors of many kinds for a bad file
        env.close()
        raise ValueError(f"--eval: {path} is not a readable SB3 model ({error})") from error
    predict = lambda obs: model.predict(obs, deterministic=True)[0]  # noqa: E731
    if config.video is not None:
        frames: list[np.ndarray] = []
        env.low_level_hook = lambda: frames.append(env.render())
        evaluate(predict, env, episodes=1)
        env.low_level_hook = None
        write_video(frames, config.video, fps=env.metadata["render_fps"])
    result = evaluate(predict, env, episodes=config.eval_episodes)
    env.close()
    return dataclasses.asdict(result)


def main() -> None:
    config = tyro.cli(HierHerConfig, description=__doc__)
    if config.eval is not None:
        print(json.dumps(evaluate_saved(config), indent=2))
        return
    summary = train(config)
    final = summary["final_eval"]
    print(
        f"{config.task} seed {config.seed}: success rate {final['success_rate']:.2f} "
        f"(at episode end {final['final_success_rate']:.2f}) after {summary['low_level_steps']} "
        f"low-level steps in {summary['wall_time_s']:.0f} s; outputs in {config.run_dir}"
    )


if __name__ == "__main__":
    main()
