"""Multi-agent PPO on TorchRL: what `baselines.mappo` and `baselines.ippo` share.

The two methods are TorchRL's multi-agent PPO recipe (its ``multiagent_ppo`` tutorial) on the
coopskill tasks and differ only by the critic:

* the task goes through TorchRL's ``PettingZooWrapper`` (``return_state=True``, so the env's
  ``state()`` rides along as the root key ``"state"``), ``DoubleToFloat`` for the float32
  networks, and ``num_copies`` copies in a ``SerialEnv`` stepped by one ``Collector``;
* the policy is a ``MultiAgentMLP`` with one set of parameters shared by the robots
  (``share_params=True``), each acting on its own observation, a ``TanhNormal`` over the action
  box;
* the critic of **MAPPO** (`StateCritic`) sees the env's global ``state()`` and gives one value,
  the team's, to every agent (the reward is shared); the critic of **IPPO** is a second
  parameter-shared ``MultiAgentMLP``, each agent's value of its own observation;
* ``ClipPPOLoss`` with GAE (``ValueEstimators.GAE``), minibatches from a TorchRL
  ``ReplayBuffer`` (``SamplerWithoutReplacement``), Adam.

The reward is the task's own: the sparse shared success, 1 at a step where the goal holds (the
task ends the episode there by default), else 0. Evaluation is the project's
(`baselines.run.evaluation.evaluate`: the fixed seeds, success at any step and at the end,
cooperative success), with the policy's deterministic action (the ``TanhNormal``'s mode).

Each batch starts new episodes (``reset_at_each_iter``) from a seeded reset
(`training_seed`); by default a batch is one whole episode per copy (``rollout_steps`` None), so
that reset cuts no episode short. A checkpoint between two batches holds all there is of the
run: the networks, Adam's moments, torch's generator and the curve. ``--resume RUN_DIR``
continues from it to the uninterrupted run's ``model.pt``, bit for bit. The files of a run are those of
`baselines.run` (atomic writes, ``checkpoint.zip``, ``summary.json``), plus ``losses.csv``, one
row of PPO statistics per batch.

torchrl and tensordict are imported inside the functions that use them, so that
`baselines.compare` (which imports every method module) still runs where the ``torchrl`` extra
is not installed; the methods then say why they are skipped (`missing_torchrl`).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import json
import pickle
import sys
import time
import warnings
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
import torch
import tyro

import coopskill_envs
from baselines.run import checkpoints, files
from baselines.run.evaluation import (
    VALIDATION_COLUMNS,
    EvalResult,
    StackedAgentsEnv,
    best_model_line,
    episode_outcomes,
    evaluate,
    final_and_best,
    is_new_best,
    plot_curve,
    summarize,
    validation_seeds,
    write_curve,
    write_video,
)
from baselines.run.method import Budget
from baselines.run.options import RunOptions
from baselines.run.progress import TrainingProgress
from coopskill_envs.core.checks import check_non_negative, check_positive, check_positive_int, check_within
from coopskill_envs.core.cli import check_retired_flags, usage_errors_on_one_line
from primitives.checkpoint import load_module_state
from primitives.precision import resolve_device

if TYPE_CHECKING:
    from tensordict import TensorDictBase
    from torchrl.envs import EnvBase

#: Format of a run's ``model.pt`` (the policy and the critic, for ``--model``).
MODEL_FORMAT = "coopskill-torchrl-ppo-model-1"
#: The critics, by the methods' ``critic``: the env's global state, or each agent's observation.
CRITICS = ("state", "observation")


@dataclasses.dataclass
class TorchRLPpoConfig(RunOptions):
    """Settings of one multi-agent PPO run on TorchRL (MAPPO and IPPO alike)."""

    num_copies: int = 4
    """copies of the task stepped together (a TorchRL SerialEnv, in this process)"""
    rollout_steps: int | None = None
    """env steps per copy in each batch (None: one whole episode, the task's max_cycles); a batch is
    num_copies * rollout_steps team steps and starts new episodes, so fewer steps cut every episode"""
    learning_rate: float = 3e-4
    """Adam learning rate of the policy and the critic"""
    gamma: float = 0.99
    """discount per env step, in (0, 1]"""
    gae_lambda: float = 0.95
    """GAE's lambda, in [0, 1]"""
    clip_epsilon: float = 0.2
    """PPO's clip range of the probability ratio, > 0"""
    entropy_coef: float = 1e-3
    """weight of the entropy bonus, >= 0"""
    critic_coef: float = 1.0
    """weight of the critic's loss, > 0"""
    normalize_advantage: bool = True
    """normalise the advantages of each minibatch (MAPPO's choice)"""
    max_grad_norm: float = 1.0
    """clip of the gradients' global norm, > 0"""
    n_epochs: int = 10
    """passes over each batch"""
    minibatches: int = 4
    """gradient steps per pass over a batch, each on an equal share of it (at most a batch's size)"""
    hidden_size: int = 256
    """hidden units per layer of the policy and the critic"""
    hidden_layers: int = 2
    """hidden layers of the policy and the critic"""
    render_preset: Literal["default", "fast"] = "default"
    """look of the video: MuJoCo's default, or fast (no shadows, reflections, multisampling)"""

    #: The method's name (the subclass's): in the summary, the progress lines and compare.
    method: ClassVar[str] = "torchrl_ppo"
    #: What the critic sees, one of `CRITICS` (the subclass's).
    critic: ClassVar[str] = "state"

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("num_copies", "n_epochs", "minibatches", "hidden_size", "hidden_layers"):
            check_positive_int(name, getattr(self, name))
        if self.rollout_steps is not None:
            check_positive_int("rollout_steps", self.rollout_steps)
        if self.minibatches > self.frames_per_batch:
            raise ValueError(
                f"minibatches must be at most a batch's team transitions, num_copies * rollout_steps = "
                f"{self.frames_per_batch}, got {self.minibatches}"
            )
        check_within("gamma", self.gamma, 0.0, 1.0, low_open=True)
        check_within("gae_lambda", self.gae_lambda, 0.0, 1.0)
        for name in ("learning_rate", "clip_epsilon", "critic_coef", "max_grad_norm"):
            check_positive(name, getattr(self, name))
        check_non_negative("entropy_coef", self.entropy_coef)
        if self.critic not in CRITICS:
            raise ValueError(f"{type(self).__name__}.critic must be one of {CRITICS}, got {self.critic!r}")

    @property
    def episode_steps(self) -> int:
        """Env steps of one episode: ``max_cycles``, or the task's default."""
        return self.max_cycles if self.max_cycles is not None else _default_episode_steps(self.task)

    @property
    def frames_per_batch(self) -> int:
        """Team transitions per batch, all copies together."""
        return self.num_copies * (self.episode_steps if self.rollout_steps is None else self.rollout_steps)

    @property
    def minibatch_size(self) -> int:
        """Team transitions per gradient step (a remainder of the batch is left out of that pass)."""
        return self.frames_per_batch // self.minibatches

    @property
    def batches(self) -> int:
        """Batches of the run: the budget rounded up to whole batches."""
        return -(-self.env_steps // self.frames_per_batch)



@functools.cache
def _default_episode_steps(task: str) -> int:
    return coopskill_envs.load_env_module(task).raw_env().max_cycles


def missing_torchrl(task: str) -> str | None:
    """Why the methods cannot run here (the ``torchrl`` extra is missing), or None."""
    if importlib.util.find_spec("torchrl") is None:
        return "needs torchrl (pip install 'coopskill-envs[torchrl]')"
    return None


# --- the env ---------------------------------------------------------------------------------------
def make_task_env(config: TorchRLPpoConfig) -> EnvBase:
    """One copy of the task as TorchRL sees it: ``PettingZooWrapper`` with the global state."""
    from torchrl.envs import PettingZooWrapper

    task = coopskill_envs.load_env_module(config.task).parallel_env(**config.task_kwargs)
    with warnings.catch_warnings():
        # TorchRL names the PettingZoo it was tested with; tests/test_ecosystem.py checks this one.
        warnings.filterwarnings("ignore", "PettingZoo in TorchRL is tested", UserWarning)
        # use_mask=False: every robot acts until the episode ends, for all of them at once.
        return PettingZooWrapper(env=task, return_state=True, use_mask=False, categorical_actions=False)


def make_env(config: TorchRLPpoConfig) -> EnvBase:
    """The training env: ``num_copies`` copies in a ``SerialEnv``, observations and state as float32."""
    from torchrl.envs import DoubleToFloat, SerialEnv, TransformedEnv

    env = SerialEnv(config.num_copies, lambda: make_task_env(config))
    return TransformedEnv(env, DoubleToFloat())


def check_group(env: EnvBase, shapes: Shapes) -> None:
    """The env's specs hold the robots as the one agent group of ``shapes`` (TorchRL groups them by
    name prefix: ``ant_0``, ``ant_1`` -> ``ant``); a ValueError naming both otherwise."""
    observation = env.observation_spec.get((shapes.group, "observation"), None)
    expected = (*env.batch_size, shapes.n_agents, shapes.observation_size)
    if observation is None or tuple(observation.shape) != expected:
        raise ValueError(f"TorchRL's observation spec has {list(env.observation_spec.keys(True, True))}, "
                         f"expected ({shapes.group!r}, 'observation') of shape {expected}")


def training_seed(config: TorchRLPpoConfig, batch: int) -> int:
    """The seed of batch ``batch``'s first reset (its other copies take the next seeds of TorchRL's
    ``set_seed`` chain): NumPy's `SeedSequence` of (run seed, batch), so that no two batches or
    runs share a start, as one stream would for a run seed one apart."""
    return int(np.random.SeedSequence((config.seed, batch)).generate_state(1)[0])


# --- the networks ----------------------------------------------------------------------------------
class StateCritic(torch.nn.Module):
    """MAPPO's centralised critic: one value of the env's global ``state()``, given to every agent.

    The reward is the team's, so one value per state is what every agent's advantage needs.

    Args:
        state_size: the length of the env's ``state_space``.
        n_agents: the agents the value is given to.
        width: hidden units per layer.
        depth: hidden layers.
    """

    def __init__(self, state_size: int, n_agents: int, *, width: int, depth: int) -> None:
        from torchrl.modules import MLP

        super().__init__()
        self.state_size, self.n_agents = int(state_size), int(n_agents)
        self.net = MLP(in_features=self.state_size, out_features=1, depth=depth, num_cells=width,
                       activation_class=torch.nn.Tanh)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        """``(..., state_size)`` -> ``(..., n_agents, 1)``; a ValueError for another shape."""
        if state.ndim < 1 or state.shape[-1] != self.state_size:
            raise ValueError(
                f"StateCritic: state has shape {tuple(state.shape)}, expected (..., {self.state_size}): "
                f"the env's state() (state_space {(self.state_size,)})"
            )
        value = self.net(state)
        return value.unsqueeze(-2).expand(*value.shape[:-1], self.n_agents, 1)


@dataclasses.dataclass(frozen=True)
class Shapes:
    """What the networks are built for: one agent's spaces, the agents, the global state."""

    group: str
    """TorchRL's agent group (the robots' name prefix)"""
    n_agents: int
    observation_size: int
    action_size: int
    state_size: int

    @classmethod
    def of_task(cls, task: str, task_kwargs: dict | None = None) -> Shapes:
        env = coopskill_envs.load_env_module(task).parallel_env(**(task_kwargs or {}))
        agents = env.possible_agents
        group = agents[0].rpartition("_")[0] or agents[0]
        shapes = cls(group, len(agents), env.observation_space(agents[0]).shape[0],
                     env.action_space(agents[0]).shape[0], env.state_space.shape[0])
        env.close()
        return shapes


def build_policy(shapes: Shapes, config: TorchRLPpoConfig, device: torch.device):
    """The shared stochastic policy: observation -> ``TanhNormal`` over the action box [-1, 1]."""
    from tensordict.nn import NormalParamExtractor, TensorDictModule
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal

    g = shapes.group
    net = torch.nn.Sequential(
        MultiAgentMLP(n_agent_inputs=shapes.observation_size, n_agent_outputs=2 * shapes.action_size,
                      n_agents=shapes.n_agents, centralized=False, share_params=True, device=device,
                      depth=config.hidden_layers, num_cells=config.hidden_size,
                      activation_class=torch.nn.Tanh),
        NormalParamExtractor(),
    )
    module = TensorDictModule(net, in_keys=[(g, "observation")], out_keys=[(g, "loc"), (g, "scale")])
    # The coopskill robots' action boxes are [-1, 1] (the env clips to them anyway).
    return ProbabilisticActor(module, in_keys=[(g, "loc"), (g, "scale")], out_keys=[(g, "action")],
                              distribution_class=TanhNormal,
                              distribution_kwargs={"low": -1.0, "high": 1.0}, return_log_prob=True)


def build_critic(shapes: Shapes, config: TorchRLPpoConfig, device: torch.device):
    """The critic: `StateCritic` over ``"state"`` (MAPPO) or a per-agent ``MultiAgentMLP`` (IPPO)."""
    from tensordict.nn import TensorDictModule
    from torchrl.modules import MultiAgentMLP

    g = shapes.group
    if config.critic == "state":
        net = StateCritic(shapes.state_size, shapes.n_agents, width=config.hidden_size,
                          depth=config.hidden_layers).to(device)
        return TensorDictModule(net, in_keys=["state"], out_keys=[(g, "state_value")])
    net = MultiAgentMLP(n_agent_inputs=shapes.observation_size, n_agent_outputs=1, n_agents=shapes.n_agents,
                        centralized=False, share_params=True, device=device, depth=config.hidden_layers,
                        num_cells=config.hidden_size, activation_class=torch.nn.Tanh)
    return TensorDictModule(net, in_keys=[(g, "observation")], out_keys=[(g, "state_value")])


def build_loss(policy, critic, shapes: Shapes, config: TorchRLPpoConfig):
    """``ClipPPOLoss`` on the group's keys, with GAE as its value estimator."""
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    g = shapes.group
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, clip_epsilon=config.clip_epsilon,
                       entropy_coeff=config.entropy_coef, critic_coeff=config.critic_coef,
                       normalize_advantage=config.normalize_advantage,
                       # statistics per agent (dim -2), over the minibatch's transitions
                       normalize_advantage_exclude_dims=(-2,))
    # The group's own done flags: the task ends an episode for every robot at once.
    loss.set_keys(reward=(g, "reward"), action=(g, "action"), value=(g, "state_value"),
                  done=(g, "done"), terminated=(g, "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=config.gamma, lmbda=config.gae_lambda)
    return loss


def deterministic_predict(policy, group: str, device: torch.device):
    """``predict(stacked observations) -> stacked actions``: the policy's mode, for
    `baselines.run.evaluation.evaluate` on a `StackedAgentsEnv`."""
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    def predict(observations: np.ndarray) -> np.ndarray:
        observation = torch.as_tensor(np.asarray(observations), dtype=torch.float32, device=device)
        agents = TensorDict({"observation": observation}, batch_size=observation.shape[:1])
        inputs = TensorDict({group: agents}, batch_size=[], device=device)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            return policy(inputs).get((group, "action")).cpu().numpy()

    return predict


def make_eval_env(config: TorchRLPpoConfig, *, render_mode: str | None = None) -> StackedAgentsEnv:
    """One copy of the task as the shared policy sees it (stacked agent observations)."""
    env = coopskill_envs.load_env_module(config.task).parallel_env(render_mode=render_mode,
                                                                    **config.task_kwargs)
    return StackedAgentsEnv(env)


# --- one update ------------------------------------------------------------------------------------
def ppo_update(batch: TensorDictBase, learner: Learner, config: TorchRLPpoConfig) -> dict[str, float]:
    """GAE over the batch, then ``n_epochs`` passes of minibatches; the mean of each loss term."""
    loss, optimizer, buffer = learner.loss, learner.optimizer, learner.buffer
    with torch.no_grad():
        loss.value_estimator(batch, params=loss.critic_network_params,
                             target_params=loss.target_critic_network_params)
    buffer.empty()
    buffer.extend(batch.reshape(-1))
    terms: dict[str, list[float]] = {}
    for _ in range(config.n_epochs):
        for _ in range(config.minibatches):
            values = loss(buffer.sample())
            total = values["loss_objective"] + values["loss_critic"] + values["loss_entropy"]
            total.backward()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), config.max_grad_norm)
            optimizer.step()
            optimizer.zero_grad()
            for key in ("loss_objective", "loss_critic", "loss_entropy", "entropy"):
                terms.setdefault(key, []).append(float(values[key].detach()))
    return {key: float(np.mean(value)) for key, value in terms.items()}


# --- files -----------------------------------------------------------------------------------------
#: The best model on validation, beside ``model.pt`` (the last), in the format of `save_model`.
BEST_TORCH_MODEL_FILE = "best_model.pt"


def save_model(path: Path, policy, critic, shapes: Shapes, config: TorchRLPpoConfig) -> None:
    """``model.pt``: the networks and what they were built for, written atomically."""
    state = {
        "format": MODEL_FORMAT, "method": config.method, "task": config.task,
        "shapes": dataclasses.asdict(shapes), "hidden_size": config.hidden_size,
        "hidden_layers": config.hidden_layers,
        "policy": policy.state_dict(), "critic": critic.state_dict(), "config": files.config_values(config),
    }
    with files.atomic_path(path) as temp:
        torch.save(state, temp)


def load_model(path: Path, config: TorchRLPpoConfig) -> tuple[Any, Shapes, dict[str, Any]]:
    """The policy saved in ``path`` (a run's ``model.pt``), checked against ``config``'s task; with
    what it was built for and the run's config values."""
    path = Path(path)
    if not path.is_file():
        raise files.RunError(f"--model: no saved model at {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for a damaged or foreign file
        raise files.RunError(f"--model: {path} is not a readable torch file ({error})") from error
    if not isinstance(state, dict) or state.get("format") != MODEL_FORMAT:
        raise files.RunError(f"--model: {path} is not a {MODEL_FORMAT} file (a model.pt of mappo or ippo)")
    if state["task"] != config.task:
        raise files.RunError(f"--model: {path} was trained on {state['task']}, not {config.task}; "
                             f"pass --task {state['task']}")
    expected = Shapes.of_task(config.task, config.task_kwargs)
    saved = Shapes(**state["shapes"])
    if saved != expected:
        raise files.RunError(f"--model: {path} was built for {saved}, expected {config.task}'s {expected} "
                             f"(was the task changed since?)")
    # A model.pt saved before the networks' sizes took the vocabulary's names holds the old keys.
    built = dataclasses.replace(config, hidden_size=state.get("hidden_size", state.get("net_width")),
                                hidden_layers=state.get("hidden_layers", state.get("net_depth")))
    policy = build_policy(saved, built, torch.device("cpu"))
    load_module_state(policy, state["policy"], path=path, what="the policy")
    return policy, saved, state["config"]


@dataclasses.dataclass
class Learner:
    """The networks and what updates them."""

    policy: Any
    """the shared `ProbabilisticActor`"""
    critic: Any
    """the critic's `TensorDictModule`"""
    loss: Any
    """``ClipPPOLoss`` with its GAE estimator"""
    optimizer: torch.optim.Optimizer
    """Adam over the policy's and the critic's parameters"""
    buffer: Any
    """the TorchRL ``ReplayBuffer`` one batch is drawn from in minibatches"""


def build_learner(shapes: Shapes, config: TorchRLPpoConfig, device: torch.device) -> Learner:
    """The policy, the critic (MAPPO's or IPPO's, by ``config.critic``), their loss and Adam."""
    from torchrl.data import LazyTensorStorage, ReplayBuffer
    from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement

    policy = build_policy(shapes, config, device)
    critic = build_critic(shapes, config, device)
    loss = build_loss(policy, critic, shapes, config)
    buffer = ReplayBuffer(storage=LazyTensorStorage(config.frames_per_batch, device=device),
                          sampler=SamplerWithoutReplacement(), batch_size=config.minibatch_size)
    return Learner(policy, critic, loss, torch.optim.Adam(loss.parameters(), lr=config.learning_rate), buffer)


@dataclasses.dataclass
class Progress:
    """Where a run is; saved in its checkpoint beside the networks."""

    frames: int = 0
    """team steps trained"""
    batch: int = 0
    """batches trained"""
    gradient_steps: int = 0
    """optimizer steps made"""
    curve_rows: list = dataclasses.field(default_factory=list)
    """the evaluations so far (curve.csv)"""
    loss_rows: list = dataclasses.field(default_factory=list)
    """the PPO statistics of each batch (losses.csv)"""
    next_eval: int = 0
    """team steps at which the next evaluation is due"""
    next_checkpoint: int = 0
    """team steps at which the next checkpoint is due (never with checkpoint_every 0)"""
    wall_time_s: float = 0.0
    """training time before this process, for a resumed run's summary"""


def _save_checkpoint(run_dir: Path, config: TorchRLPpoConfig, progress: Progress, learner: Learner) -> None:
    """``checkpoint.zip`` in `baselines.run`'s layout (``state.pkl``, ``meta.json``), atomically."""
    state = {
        "format": checkpoints.CHECKPOINT_FORMAT, "config": config, "progress": dataclasses.asdict(progress),
        "policy": learner.policy.state_dict(), "critic": learner.critic.state_dict(),
        "optimizer": learner.optimizer.state_dict(), "torch_rng": torch.get_rng_state(),
    }
    with files.atomic_path(run_dir / files.CHECKPOINT) as temp, zipfile.ZipFile(temp, "w") as archive:
        archive.writestr("state.pkl", pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
        archive.writestr("meta.json", json.dumps({
            "format": checkpoints.CHECKPOINT_FORMAT, "env_steps": progress.frames,
            "config": files.config_values(config),
        }, indent=2))


def _restore(run_dir: Path, learner: Learner) -> Progress:
    """The networks, Adam's moments and torch's generator as the checkpoint has them; its progress."""
    saved = checkpoints.read_checkpoint(run_dir).state
    learner.policy.load_state_dict(saved["policy"])
    learner.critic.load_state_dict(saved["critic"])
    learner.optimizer.load_state_dict(saved["optimizer"])
    torch.set_rng_state(saved["torch_rng"])
    return Progress(**saved["progress"])


def _row(frames: int, result: EvalResult) -> dict[str, Any]:
    return {"timesteps": frames, "low_level_steps": frames, **dataclasses.asdict(result)}


class _Counter:
    """What `TrainingProgress` (an SB3 callback) reads of the model: its step count."""

    num_timesteps = 0


def _training_progress(config: TorchRLPpoConfig, progress: Progress) -> tuple[TrainingProgress, _Counter]:
    """The project's progress lines, driven through the callback hooks SB3 would call."""
    counter = _Counter()
    counter.num_timesteps = progress.frames
    lines = TrainingProgress(config.method, total=config.batches * config.frames_per_batch,
                             units_per_call=config.frames_per_batch, rows=progress.curve_rows,
                             row_step="low_level_steps", enabled=config.progress,
                             log_every_s=config.log_every_s, done=progress.frames)
    lines.model = counter
    return lines, counter


# --- training --------------------------------------------------------------------------------------
def train(config: TorchRLPpoConfig) -> dict[str, Any]:
    """Train, evaluate along the way, save; returns the run summary (also in summary.json).
    A config with ``resume`` set is the run's saved one (`baselines.run.checkpoints.resumed_config`),
    and the run continues from its checkpoint."""
    from torchrl.collectors import Collector

    torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    run_dir = config.run_dir
    files.prepare_run_dir(run_dir, resuming=config.resume is not None, method=config.method)
    device = resolve_device(config.device)

    env = make_env(config)
    shapes = Shapes.of_task(config.task, config.task_kwargs)
    check_group(env, shapes)
    learner = build_learner(shapes, config, device)
    every = config.eval_freq if config.checkpoint_every is None else config.checkpoint_every
    if config.resume is None:
        progress = Progress(next_eval=config.eval_freq, next_checkpoint=every)
    else:
        progress = _restore(run_dir, learner)
    eval_env = make_eval_env(config)
    predict = deterministic_predict(learner.policy, shapes.group, device)

    def evaluate_now() -> None:
        result = evaluate(predict, eval_env, episodes=config.eval_episodes)
        row = _row(progress.frames, result)
        if config.validations:
            validation = summarize(episode_outcomes(predict, eval_env, validation_seeds(config.validations)))
            row.update({column: getattr(validation, field) for column, field in VALIDATION_COLUMNS.items()})
        progress.curve_rows.append(row)
        if config.validations and is_new_best(progress.curve_rows):
            save_model(run_dir / BEST_TORCH_MODEL_FILE, learner.policy, learner.critic, shapes, config)
        write_curve(run_dir / "curve.csv", progress.curve_rows)

    collector = Collector(
        env, learner.policy, frames_per_batch=config.frames_per_batch, total_frames=-1, device=device,
        storing_device=device, env_device="cpu", reset_at_each_iter=True,
        auto_register_policy_transforms=False,  # the policy keeps no state between steps
        pre_collect_hook=lambda: env.set_seed(training_seed(config, progress.batch)),
    )
    lines, counter = _training_progress(config, progress)
    lines.on_training_start({}, {})
    if not progress.curve_rows:
        evaluate_now()
    start = time.perf_counter() - progress.wall_time_s
    batches = iter(collector)
    while progress.batch < config.batches:
        batch = next(batches)
        stats = ppo_update(batch, learner, config)
        progress.batch += 1
        progress.frames += config.frames_per_batch
        progress.gradient_steps += config.n_epochs * config.minibatches
        progress.loss_rows.append({"batch": progress.batch, "low_level_steps": progress.frames,
                                   "mean_reward": float(batch.get(("next", shapes.group, "reward")).mean()),
                                   **stats})
        write_curve(run_dir / "losses.csv", progress.loss_rows)
        last = progress.batch == config.batches
        if progress.frames >= progress.next_eval and not last:  # the last batch's is the final one
            progress.next_eval = (progress.frames // config.eval_freq + 1) * config.eval_freq
            evaluate_now()
        counter.num_timesteps = progress.frames
        lines.on_step()
        if every > 0 and progress.frames >= progress.next_checkpoint and not last:
            progress.next_checkpoint = (progress.frames // every + 1) * every
            progress.wall_time_s = time.perf_counter() - start
            _save_checkpoint(run_dir, config, progress, learner)
    lines.on_training_end()
    evaluate_now()
    wall = time.perf_counter() - start
    lines.close()
    collector.shutdown()
    # Closing TorchRL's SerialEnv raises torch's thread count by its worker count.
    torch.set_num_threads(config.threads)
    save_model(run_dir / "model.pt", learner.policy, learner.critic, shapes, config)
    plot_curve(run_dir / "curve.csv", run_dir / "curve.png", title=f"{config.method} on {config.task}")
    summary = {
        "method": config.method, "task": config.task, "seed": config.seed,
        "low_level_steps": progress.frames, "gradient_steps": progress.gradient_steps,
        "wall_time_s": round(wall, 1),
        **final_and_best(progress.curve_rows, best_model=BEST_TORCH_MODEL_FILE),
        "config": files.config_values(config),
    }
    files.finish_run(run_dir, summary)
    eval_env.close()  # the collector's shutdown closed the training env
    return summary


def evaluate_saved(config: TorchRLPpoConfig) -> dict[str, Any]:
    """Evaluate ``config.model`` (a ``model.pt``) on the fixed seeds, with the episode length it
    was trained with unless ``--max-cycles`` says otherwise (so its curve's last row is
    reproduced); optionally write ``config.video``."""
    torch.set_num_threads(config.threads)
    policy, shapes, trained = load_model(Path(config.model), config)
    if config.max_cycles is None and trained.get("max_cycles") is not None:
        config = dataclasses.replace(config, max_cycles=trained["max_cycles"])
    predict = deterministic_predict(policy, shapes.group, torch.device("cpu"))
    env = make_eval_env(config, render_mode="rgb_array" if config.video else None)
    env.env.render_preset = config.render_preset
    try:
        if config.video is not None:
            frames: list[np.ndarray] = []
            evaluate(predict, env, episodes=1, on_step=lambda _seed, _info: frames.append(env.render()))
            write_video(frames, config.video, fps=env.env.metadata["render_fps"])
        return dataclasses.asdict(evaluate(predict, env, episodes=config.eval_episodes))
    finally:
        env.close()


def compare_config(config_class: type[TorchRLPpoConfig], task: str, seed: int, budget: Budget,
                   out: Path) -> TorchRLPpoConfig:
    """The comparison's run of a method: the budget in team steps, under ``out/<method>``."""
    steps = budget.env_steps
    return config_class(task=task, seed=seed, eval_episodes=budget.eval_episodes,
                        out=out, progress=False, env_steps=steps,
                        eval_freq=max(1, steps // budget.evaluations))


def run_cli(config_class: type[TorchRLPpoConfig], description: str) -> None:
    """``python -m baselines.<method>``: train, or with ``--model MODEL`` evaluate a saved model."""
    argv = check_retired_flags(sys.argv[1:])
    with usage_errors_on_one_line():
        config = tyro.cli(config_class, description=description, args=argv)
    config = checkpoints.resumed_config(config)
    if config.model is not None:
        print(json.dumps(evaluate_saved(config), indent=2))
        return
    summary = train(config)
    final = summary["final_eval"]
    print(
        f"{config.method} {config.task} seed {config.seed}: success rate {final['success_rate']:.2f} "
        f"(at episode end {final['final_success_rate']:.2f}) after {summary['low_level_steps']} env steps "
        f"in {summary['wall_time_s']:.0f} s; {best_model_line(summary)}outputs in {config.run_dir}"
    )
