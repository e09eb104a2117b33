"""Seeded random rollouts of a task, printing success and episode statistics.

    python -m coopskill_envs.rollout --task two_ant_reach_v0 --episodes 5 --seed 0

The actions come from a generator seeded with ``--seed`` and the env is reset with ``seed + episode``,
so the printed numbers are the same on every run of the same version.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Sequence

import numpy as np

import coopskill_envs
from coopskill_envs.core.checks import check_seed
from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line


def random_rollouts(name: str, *, episodes: int, seed: int, **env_kwargs) -> list[dict]:
    """Run ``episodes`` uniformly random episodes; one dict of statistics per episode."""
    if episodes <= 0:
        raise ValueError(f"episodes must be a positive integer, got {episodes}")
    env = coopskill_envs.load_env_module(name).parallel_env(**env_kwargs)
    rng = np.random.default_rng(seed)
    stats = []
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        length, total_reward, info, truncated = 0, 0.0, {}, {}
        start = time.perf_counter()
        while env.agents:
            actions = {
                agent: rng.uniform(env.action_space(agent).low, env.action_space(agent).high)
                for agent in env.agents
            }
            _, rewards, _, truncated, infos = env.step(actions)
            length += 1
            total_reward += rewards[env.possible_agents[0]]
            info = infos[env.possible_agents[0]]
        stats.append(
            {
                "episode": episode,
                "steps": length,
                "return": total_reward,
                "success": bool(info.get("is_success", False)),
                "truncated": bool(truncated[env.possible_agents[0]]),
                "physics_unstable": bool(info.get("physics_unstable", False)),
                "steps_per_s": length / (time.perf_counter() - start),
                **{k: v for k, v in info.items() if isinstance(v, (float, np.ndarray)) and k != "torso_xy"},
            }
        )
    env.close()
    return stats


@dataclasses.dataclass
class RolloutConfig:
    """Settings of the seeded random rollouts."""

    task: str = "two_ant_reach_v0"
    """task name, one of coopskill_envs.list_envs()"""
    episodes: int = 3
    """how many episodes (> 0)"""
    seed: int = 0
    """seed of the actions; episode k is reset with seed + k"""
    max_cycles: int | None = None
    """episode length, env steps; None: the task's"""

    def __post_init__(self) -> None:
        coopskill_envs.check_env_name(self.task)
        check_seed("--seed", self.seed)
        if self.episodes <= 0:
            raise ValueError(f"--episodes must be a positive integer (episodes), got {self.episodes}")
        if self.max_cycles is not None and self.max_cycles <= 0:
            raise ValueError(f"--max-cycles must be a positive number of env steps, got {self.max_cycles}")


def main(argv: Sequence[str] | None = None) -> None:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv)
    with usage_errors_on_one_line():
        args = tyro.cli(RolloutConfig, args=argv, description=__doc__,
                        prog="python -m coopskill_envs.rollout")
    kwargs = {} if args.max_cycles is None else {"max_cycles": args.max_cycles}
    stats = random_rollouts(args.task, episodes=args.episodes, seed=args.seed, **kwargs)
    np.set_printoptions(precision=3, suppress=True)
    for row in stats:
        extras = " ".join(f"{k}={v}" for k, v in row.items() if k not in _BASIC)
        print(
            f"episode {row['episode']}: steps={row['steps']} return={row['return']:.1f} "
            f"success={row['success']} truncated={row['truncated']} "
            f"unstable={row['physics_unstable']} ({row['steps_per_s']:.0f} steps/s) {extras}"
        )
    success_rate = np.mean([row["success"] for row in stats])
    print(f"{args.task}: random policy success rate {success_rate:.2f} over {len(stats)} episodes")


_BASIC = {"episode", "steps", "return", "success", "truncated", "physics_unstable", "steps_per_s"}

def cli() -> None:
    """The ``coopskill-rollout`` command: `main` with one-line errors (`coopskill_envs.core.cli`)."""
    run_main(main)


if __name__ == "__main__":
    cli()
