"""Ray RLlib PPO with one policy shared by every robot: the trainer for more than one machine.

    python -m baselines.rllib_ppo                                   # local Ray, sampling in-process
    python -m baselines.rllib_ppo --task two_ant_reach_v0 --env-steps 800000 --num-env-runners 2
    python -m baselines.rllib_ppo --address auto --num-env-runners 64     # on a Ray cluster

Needs the ``rllib`` extra and the ``train`` one (tyro, and SB3 for `baselines.run.evaluation`):
``pip install "coopskill-envs[train,rllib]"``; ``rllib`` is ray[rllib] 2.60.0 with the gymnasium
1.2.2 it pins. A task is wrapped with RLlib's ``ParallelPettingZooEnv`` and registered with
``register_env`` under ``coopskill_<task>``; every agent maps to the policy (RL module) ``shared``.

Local by default: without ``--address`` a Ray instance is started on this machine with
``--ray-cpus`` CPUs, and with ``--num-env-runners 0`` (the default) the episodes are sampled in
this process, so a run behaves like any single-process trainer.

On a cluster: start Ray on every machine (``ray start --head`` on one, ``ray start
--address=HEAD_IP:6379`` on the others), install this package in the same environment on each
(``pip install "coopskill-envs[train,rllib]"``, so that env runners can import the tasks), then run this
script on a cluster machine with ``--address auto`` (or from outside with Ray Client,
``--address ray://HEAD_IP:10001``) and as many ``--num-env-runners`` as there are CPUs to sample
with; ``--num-learners`` puts the PPO updates on their own workers. ``--address`` is passed to
``ray.init(address=...)`` as given.

The budget ``--env-steps`` and ``--eval-freq`` count env steps of the team, as in every trainer:
the run makes ``ceil(env_steps / train_batch_size)`` RLlib iterations, and evaluates at the end of
the first iteration at or after every ``eval_freq`` env steps.

A run writes, under ``out/rllib_ppo/<task>_s<seed>``: ``curve.csv`` (success rate vs env steps of
the team, from deterministic evaluations on the fixed seeds of `baselines.run.evaluation`),
``summary.json`` and an RLlib checkpoint in ``checkpoint/``.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import ClassVar

import numpy as np
import tyro

import coopskill_envs
from baselines.run.evaluation import EvalResult, StackedAgentsEnv, eval_task_kwargs, evaluate, write_curve
from baselines.run.files import config_values, write_summary
from baselines.run.options import TrainingOptions
from coopskill_envs.core.checks import check_positive_int
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line

#: The one RL module that every agent uses.
SHARED_POLICY = "shared"


@dataclasses.dataclass
class RllibPpoConfig(TrainingOptions):
    """Settings of one RLlib PPO run with a shared policy."""

    train_batch_size: int = 4_000
    """env steps of the team sampled per iteration (agent transitions: times the robots); the run
    makes ceil(env_steps / train_batch_size) iterations"""
    minibatch_size: int = 500
    """env steps per PPO minibatch"""
    n_epochs: int = 10
    """PPO passes over each iteration's batch"""
    learning_rate: float = 3e-4
    """Adam learning rate"""
    gamma: float = 0.99
    """discount per env step"""
    hidden_size: int = 256
    """hidden units per layer of the policy and value networks (two layers)"""
    num_env_runners: int = 0
    """Ray workers that sample episodes (0: sample in this process)"""
    num_envs_per_env_runner: int = 1
    """copies of the task each env runner steps"""
    num_learners: int = 0
    """Ray workers for the PPO updates (0: update in this process)"""
    address: str | None = None
    """Ray cluster to join: 'auto', 'HOST:6379' or 'ray://HOST:10001' (None: start a local Ray)"""
    ray_cpus: int | None = None
    """CPUs of the local Ray instance (None: all); ignored with --address"""

    method: ClassVar[str] = "rllib_ppo"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("train_batch_size", "minibatch_size", "n_epochs", "hidden_size",
                     "num_envs_per_env_runner"):
            check_positive_int(name, getattr(self, name))
        if self.num_env_runners < 0 or self.num_learners < 0:
            raise ValueError(
                f"num_env_runners and num_learners must be >= 0, got {self.num_env_runners} and "
                f"{self.num_learners}"
            )
        if self.minibatch_size > self.train_batch_size:
            raise ValueError(
                f"minibatch_size ({self.minibatch_size}) must not exceed train_batch_size "
                f"({self.train_batch_size})"
            )
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")

    @property
    def iterations(self) -> int:
        """RLlib's training iterations of the budget: ceil(env_steps / train_batch_size)."""
        return -(-self.env_steps // self.train_batch_size)

    @property
    def env_name(self) -> str:
        return f"coopskill_{self.task}"

    @property
    def env_config(self) -> dict:
        return {"task": self.task, **self.task_kwargs}


def make_rllib_env(env_config: dict):
    """RLlib's env creator: the task as a ``ParallelPettingZooEnv`` (``env_config``: task, kwargs)."""
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    kwargs = dict(env_config)
    task = kwargs.pop("task")
    return ParallelPettingZooEnv(coopskill_envs.load_env_module(task).parallel_env(**kwargs))


def _shared_policy(agent_id, episode, **kwargs) -> str:
    return SHARED_POLICY


def init_ray(config: RllibPpoConfig) -> None:
    """Join ``config.address``, or start a local Ray instance, unless Ray is already running."""
    import ray

    if ray.is_initialized():
        return
    if config.address is not None:
        ray.init(address=config.address)
    else:
        ray.init(num_cpus=config.ray_cpus, include_dashboard=False)


def build_algorithm(config: RllibPpoConfig):
    """The PPO algorithm of a run (Ray must be initialised, see `init_ray`)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec
    from ray.tune.registry import register_env

    register_env(config.env_name, make_rllib_env)
    algo_config = (
        PPOConfig()
        .environment(config.env_name, env_config=config.env_config)
        .multi_agent(policies={SHARED_POLICY}, policy_mapping_fn=_shared_policy)
        .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs={
            SHARED_POLICY: RLModuleSpec(model_config={"fcnet_hiddens": [config.hidden_size] * 2}),
        }))
        .env_runners(num_env_runners=config.num_env_runners,
                     num_envs_per_env_runner=config.num_envs_per_env_runner)
        .learners(num_learners=config.num_learners)
        .training(train_batch_size_per_learner=config.train_batch_size,
                  minibatch_size=config.minibatch_size, num_epochs=config.n_epochs, lr=config.learning_rate,
                  gamma=config.gamma)
        .debugging(seed=config.seed)
    )
    return algo_config.build_algo()


def shared_predict(algorithm):
    """``predict(stacked observations) -> stacked actions``: the shared module's deterministic
    actions, for `baselines.run.evaluation.evaluate` on a `StackedAgentsEnv`."""
    import torch

    module = algorithm.get_module(SHARED_POLICY)
    distribution = module.get_inference_action_dist_cls()

    def predict(observations: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            out = module.forward_inference({"obs": torch.as_tensor(observations, dtype=torch.float32)})
        return distribution.from_logits(out["action_dist_inputs"]).to_deterministic().sample().numpy()

    return predict


def evaluate_algorithm(algorithm, config: RllibPpoConfig, *, episodes: int) -> EvalResult:
    env_config = dict(config.env_config)
    env_config.pop("task")
    task = coopskill_envs.load_env_module(config.task).parallel_env(**eval_task_kwargs(env_config))
    env = StackedAgentsEnv(task)
    try:
        return evaluate(shared_predict(algorithm), env, episodes=episodes)
    finally:
        env.close()


def train(config: RllibPpoConfig) -> dict:
    """Train, evaluate after the first iteration at or after every ``eval_freq`` env steps and at
    the end, checkpoint; returns the run summary."""
    run_dir = config.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    init_ray(config)
    algorithm = build_algorithm(config)
    rows = []

    def record(env_steps: int) -> None:
        result = evaluate_algorithm(algorithm, config, episodes=config.eval_episodes)
        rows.append({"low_level_steps": env_steps, **dataclasses.asdict(result)})
        write_curve(run_dir / "curve.csv", rows)

    start, env_steps, next_eval = time.perf_counter(), 0, config.eval_freq
    record(0)
    for iteration in range(1, config.iterations + 1):
        result = algorithm.train()
        env_steps = int(result["env_runners"]["num_env_steps_sampled_lifetime"])
        if env_steps >= next_eval or iteration == config.iterations:
            record(env_steps)
            next_eval = (env_steps // config.eval_freq + 1) * config.eval_freq
    wall = time.perf_counter() - start
    checkpoint = algorithm.save_to_path(str((run_dir / "checkpoint").resolve()))
    algorithm.stop()
    summary = {
        "method": config.method, "task": config.task, "seed": config.seed,
        "low_level_steps": env_steps, "wall_time_s": round(wall, 1), "final_eval": rows[-1],
        "checkpoint": str(checkpoint),
        "config": config_values(config),
    }
    write_summary(run_dir, summary)
    return summary


#: Flags removed from this command, old -> what to give instead (besides the shared
#: `coopskill_envs.core.cli.RETIRED_FLAGS`).
RETIRED_FLAGS = {"--num-cpus": "--ray-cpus (the local Ray instance's CPUs)"}


def main() -> None:
    with usage_errors_on_one_line():
        config = tyro.cli(RllibPpoConfig, description=__doc__,
                          args=check_retired_flags(sys.argv[1:], RETIRED_FLAGS))
    summary = train(config)
    final = summary["final_eval"]
    print(
        f"{config.task} seed {config.seed}: success rate {final['success_rate']:.2f} (at episode end "
        f"{final['final_success_rate']:.2f}) after {summary['low_level_steps']} env steps in "
        f"{summary['wall_time_s']:.0f} s; outputs in {config.run_dir}"
    )


if __name__ == "__main__":
    run_main(main)
