"""Train skill primitives: ``python -m primitives.train --robot ant --algo metra``.

One epoch collects ``num_envs`` episodes of ``max_cycles`` steps (each with its own skill z,
uniform on the unit sphere, or in the unit ball for a ball objective such as
``metra_speed``, sampling the stochastic policy), then takes ``updates_per_epoch``
gradient steps (:meth:`primitives.agent.SkillAgent.update`). At the end of the epoch that reaches
each ``checkpoint_every`` env steps the full training state is written atomically to
``<run_dir>/checkpoint.pt`` (a temporary file, then `os.replace`, see :mod:`primitives.checkpoint`),
with the frozen policy alone in ``<run_dir>/policy.pt``; both carry a checksum checked when they
are read. A run removes the temporary files that a killed run left in its run dir when it starts.

A run's folder is ``out/<algo>/<robot>_s<seed>`` (``--out``, as every command's).

``--init-from RUN_FOLDER`` starts a new run (its own run dir) from the checkpoint's networks,
optimiser, dual variable and replay buffer, with the checkpoint's config updated by the flags
given: fine-tuning, e.g. with ``--skill-switch-every``. Counters (epochs, env steps, updates)
carry on from the checkpoint so that the policy file reports the whole training.

``--resume RUN_FOLDER`` continues exactly where the folder's checkpoint stopped: network and Adam states,
the replay buffer, the numpy and torch generators and every env's generator are restored, and
epochs always end at episode boundaries, so no mid-episode simulator state is needed. (With
``--no-checkpoint-buffer`` the buffer is not saved and a resumed run starts with an empty one.)
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from coopskill_envs.core.cli import check_retired_flags, run_main, usage_errors_on_one_line
from coopskill_envs.core.robot_spec import WORLD_FRAME
from coopskill_envs.robots.object_features import OBJECT_OBSERVATION, PROPRIOCEPTION
from primitives import checkpoint, objectives
from primitives.agent import STAT_NAMES, SkillAgent
from primitives.checkpoint import CHECKPOINT_FORMAT, POLICY_FORMAT, CheckpointError
from primitives.config import TrainConfig
from primitives.replay import ReplayBuffer
from primitives.robots import robot_spec
from primitives.rollout import coverage, make_env, rollout
from primitives.skill_space import SPHERE_SKILLS

#: What this trainer writes in a run dir (and so whose stale temporary files it removes).
RUN_FILES = ("checkpoint.pt", "policy.pt")
#: Coverage evaluation during training: METRA's 48 deterministic rollouts with random z.
EVAL_ROLLOUTS = 48
#: Seed of the evaluation skills and resets, fixed so that logged coverages are comparable.
EVAL_SEED = 12345


class Trainer:
    """Owns the envs, the agent, the replay buffer and every generator of one run."""

    def __init__(self, config: TrainConfig, *, start: bool = True,
                 run_dir: str | os.PathLike | None = None) -> None:
        """``start`` False: the state comes from a checkpoint next, so ``init_policy`` is not read;
        ``run_dir``: the run's folder (None: the config's, ``TrainConfig.resolved_run_dir``)."""
        config.validate()
        self.config = config
        self.spec = robot_spec(config.robot)
        self.coverage_key, self.coverage_cell, self.coverage_from_start = self.spec.coverage_for(
            config.observe_object)
        self.envs = [make_env(self.spec, config.skill_input, config.observe_object,
                              **config.skill_env_options()) for _ in range(config.num_envs)]
        env = self.envs[0]
        self.obs_size = env.observation_space.shape[0]
        self.action_size = env.action_space.shape[0]
        self.skill_input_size = env.skill_input_space.shape[0]
        seeds = np.random.SeedSequence(config.seed)
        env_seed, torch_seed, numpy_seed = seeds.spawn(3)
        self.rng = np.random.default_rng(numpy_seed)
        self.generator = torch.Generator().manual_seed(int(torch_seed.generate_state(1)[0]))
        for env, seed in zip(self.envs, env_seed.generate_state(config.num_envs)):
            env.reset(seed=int(seed))
        self.agent = SkillAgent(
            config, obs_size=self.obs_size, action_size=self.action_size,
            skill_input_size=self.skill_input_size, generator=self.generator,
        )
        if config.init_policy and start:
            start_policy_from(self.agent.policy, config.init_policy, obs_size=self.obs_size,
                              skill_dim=config.skill_dim)
        d = config.skill_dim
        self.replay = ReplayBuffer(config.buffer_size, {
            "obs": self.obs_size, "action": self.action_size, "next_obs": self.obs_size,
            "skill_input": self.skill_input_size, "next_skill_input": self.skill_input_size, "z": d,
            "done": 1,
        })
        self.epoch = 0
        self.env_steps = 0
        self.updates = 0
        self.wall_time = 0.0
        self.run_dir = Path(config.resolved_run_dir() if run_dir is None else run_dir)
        self._eval_envs: list | None = None

    # --- one epoch ---------------------------------------------------------------------------
    def collect(self) -> dict[str, float]:
        """One episode per env with fresh skills (and fresh ones every ``skill_switch_every``
        steps if set); the transitions go to the replay buffer."""
        cfg, n, steps = self.config, self.config.num_envs, self.config.max_cycles
        # Acting is a batch of num_envs rows: one thread avoids OpenMP's fork/join cost, which
        # on a shared 2-core machine costs more than the matmul itself.
        torch.set_num_threads(1)
        z = np.empty((steps, n, cfg.skill_dim), dtype=np.float32)
        switch = cfg.skill_switch_every or steps
        for start in range(0, steps, switch):
            z[start:start + switch] = self.agent.objective.sample_skills(self.rng, n, cfg)
        obs = np.zeros((steps, n, self.obs_size), dtype=np.float32)
        next_obs = np.zeros_like(obs)
        skill_in = np.zeros((steps, n, self.skill_input_size), dtype=np.float32)
        next_skill_in = np.zeros_like(skill_in)
        actions = np.zeros((steps, n, self.action_size), dtype=np.float32)
        done = np.zeros((steps, n, 1), dtype=np.float32)
        xy = np.zeros((n, steps + 1, 2))
        valid = np.ones((steps, n), dtype=bool)
        current_obs = np.zeros((n, self.obs_size), dtype=np.float32)
        current_skill_in = np.zeros((n, self.skill_input_size), dtype=np.float32)
        for i, env in enumerate(self.envs):
            current_obs[i], info = env.reset()
            current_skill_in[i] = info["skill_input"]
            xy[i, 0] = info[self.coverage_key]
        flip_key = self.spec.flip_key if cfg.terminate_on_flip else None
        for t in range(steps):
            obs[t], skill_in[t] = current_obs, current_skill_in
            actions[t] = self.agent.act(torch.from_numpy(obs[t]), torch.from_numpy(z[t])).numpy()
            for i, env in enumerate(self.envs):
                next_obs[t, i], _, _, unstable, info = env.step(actions[t, i])
                next_skill_in[t, i] = info["skill_input"]
                xy[i, t + 1] = info[self.coverage_key]
                fell = flip_key is not None and bool(info[flip_key])
                if unstable:  # drop the broken transition
                    valid[t, i] = False
                done[t, i] = fell and not unstable
                if unstable or fell:  # start this env afresh
                    current_obs[i], info = env.reset()
                    current_skill_in[i] = info["skill_input"]
                else:
                    current_obs[i], current_skill_in[i] = next_obs[t, i], next_skill_in[t, i]
        rows = np.concatenate((obs, actions, next_obs, skill_in, next_skill_in, z, done), axis=2)[valid]
        self.replay.add(torch.from_numpy(rows))
        self.env_steps += steps * n
        train_coverage = coverage(xy, self.coverage_cell, from_start=self.coverage_from_start)
        return {"charts/train_coverage": train_coverage,
                "charts/terminal_flips": float(done.sum()),
                "charts/unstable_steps": float((~valid).sum())}

    def train_epoch(self) -> torch.Tensor | None:
        """``updates_per_epoch`` gradient steps; the mean of each stat, or None if no update ran."""
        cfg = self.config
        if self.replay.size < cfg.batch_size or cfg.updates_per_epoch == 0:
            return None
        torch.set_num_threads(self.config.threads)
        total = torch.zeros(len(STAT_NAMES), device=self.agent.device)
        for i in range(cfg.updates_per_epoch):
            train_actor = self.updates + i >= cfg.actor_warmup_updates
            total += self.agent.update(self.replay.sample(cfg.batch_size, self.generator),
                                       train_actor=train_actor)
        self.updates += cfg.updates_per_epoch
        return total / cfg.updates_per_epoch

    def evaluate_coverage(self) -> int:
        """METRA's policy state coverage with the current deterministic policy."""
        rng = np.random.default_rng(EVAL_SEED)
        # Unit skills for every objective: a ball objective's at full speed, how far it reaches.
        skills = objectives.sample_skills(rng, EVAL_ROLLOUTS, self.config.skill_dim)
        seeds = rng.integers(0, 2**31, EVAL_ROLLOUTS)
        torch.set_num_threads(1)
        if self._eval_envs is None:  # made on first use: most unit-test runs never evaluate
            self._eval_envs = [make_env(self.spec, self.config.skill_input,
                                        self.config.observe_object,
                                        **self.config.skill_env_options()) for _ in range(16)]

        def policy(obs: np.ndarray, z: np.ndarray) -> np.ndarray:
            x = torch.as_tensor(obs, dtype=torch.float32)
            return self.agent.act(x, torch.as_tensor(z), deterministic=True).numpy()

        positions = rollout(self._eval_envs, policy, skills, self.config.max_cycles,
                            self.coverage_key, seeds)
        return coverage(positions, self.coverage_cell, from_start=self.coverage_from_start)

    # --- the loop ----------------------------------------------------------------------------
    def run(self, *, progress: bool = True) -> None:
        from torch.utils.tensorboard import SummaryWriter
        from tqdm import tqdm

        cfg = self.config
        self.run_dir.mkdir(parents=True, exist_ok=True)
        checkpoint.remove_stale_temp_files(self.run_dir, RUN_FILES)
        writer = SummaryWriter(str(self.run_dir), purge_step=self.epoch + 1)
        bar = tqdm(total=cfg.epochs, initial=self.epoch, disable=not progress, unit="epoch",
                   dynamic_ncols=True)
        try:
            while self.epoch < cfg.epochs:
                start = time.perf_counter()
                scalars: dict[str, float] = self.collect()
                stats = self.train_epoch()
                self.epoch += 1
                if stats is not None:
                    scalars.update(zip(STAT_NAMES, stats.tolist()))
                if cfg.eval_freq and self.epoch % cfg.epochs_between("eval_freq") == 0:
                    scalars["charts/coverage"] = self.evaluate_coverage()
                self.wall_time += time.perf_counter() - start
                scalars["charts/env_steps"] = self.env_steps
                scalars["charts/steps_per_second"] = self.env_steps / max(self.wall_time, 1e-9)
                for tag, value in scalars.items():
                    writer.add_scalar(tag, value, self.epoch)
                if self.epoch % cfg.epochs_between("checkpoint_every") == 0 or self.epoch == cfg.epochs:
                    self.save_checkpoint()
                    writer.flush()
                bar.update(1)
                bar.set_postfix(
                    reward=f"{scalars.get('charts/skill_reward', 0.0):.3f}",
                    lam=f"{scalars.get('charts/dual_lambda', 0.0):.1f}",
                    cov=scalars.get("charts/coverage", "-"), refresh=False,
                )
        finally:
            bar.close()
            writer.close()

    # --- checkpoints -------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT,
            "config": self.config.to_dict(),
            "epoch": self.epoch, "env_steps": self.env_steps, "updates": self.updates,
            "wall_time": self.wall_time,
            "agent": self.agent.state_dict(),
            "optimizer": self.agent.optimizer.state_dict(),
            "replay": self.replay.state_dict() if self.config.checkpoint_buffer else None,
            "rng": {
                "numpy": self.rng.bit_generator.state,
                "torch": self.generator.get_state(),
                "envs": [env.np_random.bit_generator.state for env in self.envs],
            },
        }

    def load_state_dict(self, state: dict[str, Any], *, generators: bool = True) -> None:
        """Restore a checkpoint's state; without ``generators`` (fine-tuning) the run keeps the
        generators its own seed made."""
        self.epoch, self.env_steps = int(state["epoch"]), int(state["env_steps"])
        self.updates, self.wall_time = int(state["updates"]), float(state["wall_time"])
        checkpoint.load_module_state(self.agent, state["agent"], path=None, what="agent")
        self.agent.optimizer.load_state_dict(state["optimizer"])
        if state["replay"] is not None:
            self.replay.load_state_dict(state["replay"])
        if not generators:
            return
        self.rng.bit_generator.state = state["rng"]["numpy"]
        self.generator.set_state(state["rng"]["torch"])
        for env, env_state in zip(self.envs, state["rng"]["envs"], strict=True):
            env.np_random.bit_generator.state = env_state

    def save_checkpoint(self) -> Path:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        path = self.run_dir / "checkpoint.pt"
        checkpoint.save(self.state_dict(), path)
        checkpoint.save(policy_state(self), self.run_dir / "policy.pt")
        return path

    @classmethod
    def from_checkpoint(cls, path: str | os.PathLike, **overrides: Any) -> Trainer:
        """Rebuild a run from ``path`` (a ``checkpoint.pt``), in its folder; ``overrides`` may only
        extend ``epochs``."""
        state = load_checkpoint(path)
        values = state["config"]
        bad = sorted(set(overrides) - {"epochs"})
        if bad:
            raise ValueError(f"only 'epochs' can be changed on --resume, got {bad}")
        values.update(overrides)
        trainer = cls(TrainConfig.from_dict(values), start=False, run_dir=Path(path).parent)
        try:
            trainer.load_state_dict(state)
        except (RuntimeError, ValueError, KeyError, TypeError) as err:
            raise CheckpointError(f"{path}: does not fit the config it records: {err}") from err
        return trainer


    @classmethod
    def fine_tune_from(cls, path: str | os.PathLike, **overrides: Any) -> Trainer:
        """A new run that starts from the learnt state in ``path`` (see the module docstring)."""
        state = load_checkpoint(path)
        values = {**state["config"], **overrides}
        config = TrainConfig.from_dict(values)
        source_dir = Path(path).resolve().parent
        if Path(config.resolved_run_dir()).resolve() == source_dir:
            raise ValueError(
                f"--init-from: the new run's dir {config.resolved_run_dir()!r} holds the checkpoint "
                "it starts from; give another --out"
            )
        trainer = cls(config, start=False)
        try:
            trainer.load_state_dict(state, generators=False)
        except (RuntimeError, ValueError, KeyError) as err:
            raise CheckpointError(
                f"--init-from: {path} does not fit this config (network shapes, replay size): {err}"
            ) from err
        return trainer


def start_policy_from(
    policy: torch.nn.Module, path: str | os.PathLike, *, obs_size: int, skill_dim: int
) -> None:
    """Copy a policy file's weights into a new run's ``policy`` (see ``TrainConfig.init_policy``).

    The file's observation must be the first entries of the new one (the proprioception, then
    perhaps the object's features); the first layer's rows for inputs the file never saw start at
    zero, so that the new policy acts exactly as the file's until learning changes it.

    Raises:
        CheckpointError: a missing or corrupt file, or one whose shapes do not fit.
    """
    from primitives.policy import load

    source = load(path)
    old_in = source.obs_size + source.skill_dim
    state = {k: v.clone() for k, v in source._net.state_dict().items()}
    first = state["net.weights.0"]
    target = policy.state_dict()
    fits = (source.skill_dim == skill_dim and source.obs_size <= obs_size
            and set(state) == set(target)
            and all(state[k].shape == target[k].shape for k in state if k != "net.weights.0")
            and first.shape[1] == target["net.weights.0"].shape[1])
    if not fits:
        raise CheckpointError(
            f"init_policy {os.fspath(path)!r}: a policy of obs {source.obs_size}, skill_dim "
            f"{source.skill_dim}, first layer {tuple(first.shape)} does not fit the new run's "
            f"(obs {obs_size}, skill_dim {skill_dim}, first layer "
            f"{tuple(target['net.weights.0'].shape)}; the same widths are needed)")
    widened = torch.zeros_like(target["net.weights.0"])
    widened[:source.obs_size] = first[:source.obs_size]
    widened[obs_size:] = first[source.obs_size:old_in]
    state["net.weights.0"] = widened
    policy.load_state_dict(state)


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """A training checkpoint; :class:`CheckpointError` if missing, corrupt or of another kind."""
    return checkpoint.load(path, CHECKPOINT_FORMAT)


def policy_state(trainer: Trainer) -> dict[str, Any]:
    """What :func:`primitives.load` needs: the policy weights and how they were trained."""
    cfg = trainer.config
    return {
        "format": POLICY_FORMAT,
        "robot": cfg.robot, "algo": cfg.algo, "skill_dim": cfg.skill_dim,
        "skill_input": cfg.skill_input, "obs_size": trainer.obs_size,
        "observation": OBJECT_OBSERVATION if cfg.observe_object else PROPRIOCEPTION,
        "frame": cfg.frame or WORLD_FRAME,
        "skill_space": trainer.agent.objective.skill_space,
        "action_size": trainer.action_size, "hidden_size": cfg.hidden_size,
        "hidden_layers": cfg.hidden_layers,
        "policy": {k: v.detach().cpu().clone() for k, v in trainer.agent.policy.state_dict().items()},
        **phi_state(trainer),
        "trained": {"epochs": trainer.epoch, "env_steps": trainer.env_steps,
                    "updates": trainer.updates, "wall_time_s": round(trainer.wall_time, 1),
                    "seed": cfg.seed},
    }


def phi_state(trainer: Trainer) -> dict[str, Any]:
    """For an objective of the ball (``metra_speed``), its phi and phi's sizes, so that the policy
    file alone tells how fast its skills go in phi's space (``python -m primitives.evaluate``'s
    speed figures, `primitives.policy.SkillPolicy.phi`); nothing for the others, whose files stay
    as they were."""
    networks = trainer.agent.objective.networks()
    if trainer.agent.objective.skill_space == SPHERE_SKILLS or "phi" not in networks:
        return {}
    return {"phi": {k: v.detach().cpu().clone() for k, v in networks["phi"].state_dict().items()},
            "phi_input_size": trainer.skill_input_size,
            "phi_hidden_size": trainer.config.skill_hidden_size}


# --- CLI -------------------------------------------------------------------------------------
@dataclasses.dataclass
class TrainArgs(TrainConfig):
    """The command line: every `TrainConfig` field, and how the run starts."""

    env_steps: int | None = None
    """Training budget in env steps, the baselines' unit, instead of --epochs: epochs =
    env_steps // (num_envs * max_cycles) (an epoch ends at episode boundaries). None: --epochs."""
    resume: Path | None = None
    """Continue the run in this folder from its checkpoint.pt (only --epochs / --env-steps may change)."""
    init_from: Path | None = None
    """Start a new run from the learnt state of the run in this folder (its checkpoint.pt), with its
    config updated by the flags given (fine-tuning)."""
    progress: bool = True
    """Show a progress bar."""


_COMMAND_FIELDS = ("env_steps", "resume", "init_from", "progress")


def _given_fields(argv: list[str]) -> set[str]:
    """The `TrainConfig` fields whose flag is on the command line: a resumed or fine-tuned run
    takes the checkpoint's value of every other field, even where the default differs."""
    flags = {}
    for field in dataclasses.fields(TrainConfig):
        for name in {field.name, field.name.replace("_", "-")}:
            flags[f"--{name}"] = flags[f"--no-{name}"] = field.name
    return {flags[arg.partition("=")[0]] for arg in argv if arg.partition("=")[0] in flags}


def checkpoint_in(folder: Path, flag: str) -> Path:
    """The ``checkpoint.pt`` of the run folder given to ``flag``; a ValueError for a file."""
    if Path(folder).is_file():
        raise ValueError(f"{flag} takes the run's folder, got the file {folder} (give {Path(folder).parent})")
    return Path(folder) / "checkpoint.pt"


def _epochs_of(env_steps: int, num_envs: int, max_cycles: int) -> int:
    if env_steps <= 0:
        raise ValueError(f"env_steps must be positive, got {env_steps}")
    return env_steps // (num_envs * max_cycles)


def main(argv: list[str] | None = None) -> int:
    import tyro

    argv = check_retired_flags(sys.argv[1:] if argv is None else argv)
    with usage_errors_on_one_line():
        args = tyro.cli(TrainArgs, args=argv, description=__doc__, prog="python -m primitives.train")
    given = {name: getattr(args, name) for name in _given_fields(argv)}
    if args.resume and args.init_from:
        raise SystemExit("give --resume or --init-from, not both")
    folder = args.resume or args.init_from
    source = None if folder is None else checkpoint_in(folder, "--resume" if args.resume else "--init-from")
    if args.env_steps is not None:
        if "epochs" in given:
            raise ValueError("give --epochs or --env-steps, not both")
        saved = load_checkpoint(source)["config"] if source else {}
        given["epochs"] = _epochs_of(
            args.env_steps, given.get("num_envs", saved.get("num_envs", args.num_envs)),
            given.get("max_cycles", saved.get("max_cycles", saved.get("episode_length", args.max_cycles))),
        )
    if args.init_from:
        trainer = Trainer.fine_tune_from(source, **given)
        print(f"fine-tuning from {args.init_from} at epoch {trainer.epoch}", file=sys.stderr)
    elif args.resume:
        trainer = Trainer.from_checkpoint(source, **given)
        print(f"resuming {args.resume} at epoch {trainer.epoch}", file=sys.stderr)
    else:
        trainer = Trainer(TrainConfig(**given))
    trainer.run(progress=args.progress)
    print(f"done: {trainer.epoch} epochs, {trainer.env_steps} env steps, {trainer.updates} "
          f"updates, {trainer.wall_time:.0f} s; checkpoint {trainer.run_dir / 'checkpoint.pt'}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    run_main(main)
