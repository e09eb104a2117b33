"""The run layer of the baselines: a run's folder, the files it writes, its checkpoints, resuming.

**Files.** Everything a run writes (``curve.csv``, ``curve.png``, ``model.zip``, ``summary.json``,
``checkpoint.zip``) goes to a temp file in the same folder, ``<name>.tmp-<random>``, that is then
renamed over the target (`atomic_path`): a kill leaves the old file or the new one, never half of
one. Temp files left by a killed run are removed when a run starts or resumes in the folder
(`prepare_run_dir`). ``summary.json`` keeps each config value's JSON type (`config_values`).

**Checkpoints.** Every ``--checkpoint-every`` trainer steps (by default at each evaluation's
interval; 0: never) the `Checkpointer` callback writes ``checkpoint.zip``, one file:

* ``model.zip``: SB3's ``model.save`` (networks, optimizers, ``num_timesteps``, ``_n_updates``,
  ``_episode_num``, ``_last_obs``, ``_last_episode_starts``, the episode-info buffers);
* ``replay_buffer.pkl``: the replay buffer of an off-policy model (`HerReplayBuffer` included;
  it is given the env again with ``set_env`` on resume);
* ``state.pkl``: the run's config, the RNG states (Python's ``random``, NumPy's global generator,
  torch's, the action space's), the evaluation callback's curve rows and call count, the
  ``Monitor``'s episode counters, how the training episode in progress began
  (`EpisodeRecord`), and, with the env in a second process (`baselines.env_process`), the action
  already chosen whose env step is in flight (the record leaves that step out; the resumed run
  steps it first, as the uninterrupted run collects it).

It is written between two of SB3's rollouts (``on_rollout_start``): after the gradient steps of
the last collected step and before the next env step, where SB3's own loop can pick up again.

**Resuming.** ``--resume RUN_DIR`` reads the run's config from its checkpoint (flags that
contradict it are refused, see `resumed_config`), loads the model and the buffer, restores every
generator, rebuilds the training episode in progress and continues with
``learn(..., reset_num_timesteps=False)`` to the configured budget. A finished run deletes its
checkpoint.

**The episode in progress.** A checkpoint may fall inside a training episode. The single env of
`baselines.sac_her` is wrapped in an `EpisodeRecorder`, which keeps the env's generator states
from just before the episode's reset and every action since; the task copies of
`baselines.flat_marl` are recorded the same way, one record per copy, by a `VecEpisodeRecorder`.
Since an episode is a deterministic function of those (the tasks' seeded rollouts are pinned bit
for bit), replaying them on a fresh env rebuilds the simulator, the goals, the step count and the
hierarchy's state exactly; the replayed observation is checked against the model's saved
``_last_obs``. So a resumed ``hier_her``, ``flat_her`` or ``flat_marl`` run ends with the same
``model.zip`` parameters, bit for bit, as an uninterrupted one with the same seed
(tests/test_resume.py). One exception: ``flat_marl --num-cpus N`` (N > 0) steps its copies in
SuperSuit's worker processes, out of reach; its resumed run restarts the copies' episodes with a
reset seeded ``seed + num_timesteps``, a different, equally valid continuation from the
checkpoint on.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import json
import os
import pickle
import random
import shutil
import time
import zipfile
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor

from coopskill_envs.core.files import TEMP_MARK, atomic_path
from primitives.precision import DEVICES

#: The checkpoint file in a run folder.
CHECKPOINT = "checkpoint.zip"
#: Version of the layout of ``checkpoint.zip``.
CHECKPOINT_FORMAT = "coopskill-baselines-checkpoint-1"
#: Config fields that ``--resume`` takes from the command line instead of the checkpoint.
RUNTIME_FIELDS = frozenset({"resume", "progress"})


class RunError(ValueError):
    """A run folder that cannot be started or resumed, or a checkpoint that cannot be read."""


# --- files -----------------------------------------------------------------------------------------
def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as temp:
        temp.write_text(text)


def remove_stale_temp_files(run_dir: Path) -> list[Path]:
    """Delete the temp files (and folders) of `atomic_path` that a killed run left in ``run_dir``."""
    removed = []
    for stale in Path(run_dir).glob(f"*{TEMP_MARK}*"):
        if stale.is_dir():
            shutil.rmtree(stale)
        else:
            stale.unlink(missing_ok=True)
        removed.append(stale)
    return removed


def check_run_options(config: Any) -> None:
    """The checks every trainer's config shares (``video``, ``eval``, ``resume``,
    ``checkpoint_every``, ``log_every_s``, ``device``): a ValueError naming the option and value."""
    if config.video is not None and config.eval is None:
        raise ValueError("--video needs --eval MODEL")
    if config.checkpoint_every is not None and config.checkpoint_every < 0:
        raise ValueError(f"checkpoint_every must be >= 0 or None, got {config.checkpoint_every}")
    if config.resume is not None and config.eval is not None:
        raise ValueError("give --resume RUN_DIR or --eval MODEL, not both")
    if not config.log_every_s > 0:
        raise ValueError(f"log_every_s must be positive, got {config.log_every_s}")
    if config.device not in DEVICES:
        raise ValueError(f"device must be one of {list(DEVICES)}, got {config.device!r}")


def prepare_run_dir(run_dir: Path, *, resuming: bool) -> None:
    """Create ``run_dir`` and clear stale temp files; refuse to start a new run over the
    checkpoint of an unfinished one (that is what ``--resume`` is for)."""
    run_dir = Path(run_dir)
    if resuming and not (run_dir / CHECKPOINT).is_file():
        raise RunError(f"--resume: no {CHECKPOINT} in {run_dir} (a finished run deletes its checkpoint)")
    run_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_temp_files(run_dir)
    if not resuming and (run_dir / CHECKPOINT).is_file():
        raise RunError(
            f"{run_dir} holds the checkpoint of an unfinished run: pass --resume {run_dir} to "
            f"continue it, or delete {run_dir / CHECKPOINT} to start over"
        )


def config_values(config: Any) -> dict[str, Any]:
    """A config dataclass as JSON values of their own types (paths as strings, tuples as lists)."""

    def plain(value: Any) -> Any:
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        if isinstance(value, (tuple, list)):
            return [plain(v) for v in value]
        if isinstance(value, dict):
            return {str(k): plain(v) for k, v in value.items()}
        return value

    return {f.name: plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


def write_summary(run_dir: Path, summary: dict[str, Any]) -> None:
    atomic_write_text(Path(run_dir) / "summary.json", json.dumps(summary, indent=2) + "\n")


def finish_run(run_dir: Path, summary: dict[str, Any]) -> None:
    """Write ``summary.json``, then drop the checkpoint: the run is complete."""
    write_summary(run_dir, summary)
    (Path(run_dir) / CHECKPOINT).unlink(missing_ok=True)


# --- the episode in progress -----------------------------------------------------------------------
@dataclasses.dataclass
class EpisodeRecord:
    """How the training episode in progress began, and what was done since."""

    seed: int | None
    """the seed its reset got (None: the env's generators continued)"""
    options: dict | None
    """the options its reset got"""
    generator_states: dict[str, Any]
    """bit-generator states of the env's generators just before that reset"""
    actions: list[np.ndarray]
    """the actions of its steps so far, in order"""


def _generators(env: gymnasium.Env) -> dict[str, np.random.Generator]:
    """The env's NumPy generators: Gymnasium's own, where set, and a wrapped task's ``np_random``."""
    found = {}
    if getattr(env, "_np_random", None) is not None:
        found["env"] = env._np_random
    task = getattr(env, "task", None)
    if task is not None and hasattr(task, "np_random"):
        found["task"] = task.np_random
    return found


class EpisodeRecorder(gymnasium.Wrapper):
    """Keeps the `EpisodeRecord` of the episode in progress, so that `replay` can rebuild it."""

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.record: EpisodeRecord | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        generators = _generators(self.env.unwrapped)
        states = {name: copy.deepcopy(g.bit_generator.state) for name, g in generators.items()}
        self.record = EpisodeRecord(seed, copy.deepcopy(options), states, [])
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self.record.actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def replay(self, record: EpisodeRecord) -> Any:
        """Rebuild the recorded episode on this env; returns its last observation."""
        for name, generator in _generators(self.env.unwrapped).items():
            if name in record.generator_states:
                generator.bit_generator.state = copy.deepcopy(record.generator_states[name])
        observation, _ = self.env.reset(seed=record.seed, options=copy.deepcopy(record.options))
        for action in record.actions:
            observation, *_ = self.env.step(action)
        self.record = copy.deepcopy(record)
        return observation


class VecEpisodeRecorder(VecEnvWrapper):
    """`EpisodeRecorder` for a `VecEnv` of task copies in this process: one `EpisodeRecord` per
    copy (its agents are consecutive sub-envs), for `replay` to rebuild every copy's episode.

    Args:
        venv: the vectorised env.
        copies: its task copies (`MultiRobotEnv`), in sub-env order.
    """

    def __init__(self, venv: VecEnv, copies: list) -> None:
        super().__init__(venv)
        self.copies = list(copies)
        self.agents_per_copy = venv.num_envs // len(self.copies)
        self.records: list[EpisodeRecord | None] = [None] * len(self.copies)
        self._seeded = False
        self._states_before_step: list[dict] = []
        self._actions: np.ndarray | None = None

    @property
    def record(self) -> list[EpisodeRecord | None]:
        return self.records

    def seed(self, seed: int | None = None):
        self._seeded = seed is not None
        return self.venv.seed(seed)

    def reset(self):
        states = self._generator_states()
        observations = self.venv.reset()
        # A seeded reset leaves each copy's seed in the copy (how the vec env spreads the seed
        # over copies is its own rule).
        self.records = [
            EpisodeRecord(task._np_random_seed if self._seeded else None, None, state, [])
            for task, state in zip(self.copies, states)
        ]
        self._seeded = False
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.array(actions, copy=True)
        # The tasks draw randomness only when they reset (auto-reset inside this step included),
        # so the states before the step are the states before such a reset.
        self._states_before_step = self._generator_states()
        self.venv.step_async(actions)

    def step_wait(self):
        observations, rewards, dones, infos = self.venv.step_wait()
        n = self.agents_per_copy
        for c, state in enumerate(self._states_before_step):
            if dones[c * n:(c + 1) * n].all():
                self.records[c] = EpisodeRecord(None, None, state, [])
            else:
                self.records[c].actions.append(self._actions[c * n:(c + 1) * n].copy())
        return observations, rewards, dones, infos

    def replay(self, records: list[EpisodeRecord]) -> np.ndarray:
        """Rebuild every copy's recorded episode on its task; returns the stacked observation."""
        # A reset of the whole vec env first, so that its own bookkeeping (a pending seed, a
        # batch's "needs reset") is that of a started episode; each copy is then reset again.
        self.venv.seed(0)
        self.venv.reset()
        rows = []
        for task, record in zip(self.copies, records):
            task.np_random.bit_generator.state = copy.deepcopy(record.generator_states["task"])
            observations, _ = task.reset(seed=record.seed, options=copy.deepcopy(record.options))
            for actions in record.actions:
                observations, *_ = task.step(dict(zip(task.possible_agents, actions)))
            rows.extend(observations[agent] for agent in task.possible_agents)
        self.records = copy.deepcopy(records)
        return np.stack(rows)

    def _generator_states(self) -> list[dict]:
        return [{"task": task.np_random.bit_generator.state} for task in self.copies]  # a new dict each


#: The episode counters of SB3's monitors, saved in a checkpoint.
_MONITOR_FIELDS = {
    Monitor: ("rewards", "needs_reset", "episode_returns", "episode_lengths", "episode_times",
              "total_steps", "current_reset_info"),
    VecMonitor: ("episode_returns", "episode_lengths", "episode_count"),
}


# --- checkpoints -----------------------------------------------------------------------------------
def _rng_states(model: BaseAlgorithm) -> dict[str, Any]:
    return {
        "python": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
        "cuda": torch.cuda.get_rng_state_all() if torch.cuda.is_initialized() else None,
        "action_space": copy.deepcopy(model.action_space.np_random.bit_generator.state),
    }


def _set_rng_states(model: BaseAlgorithm, states: dict[str, Any]) -> None:
    random.setstate(states["python"])
    np.random.set_state(states["numpy"])
    torch.set_rng_state(states["torch"])
    if states["cuda"] is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])
    model.action_space.np_random.bit_generator.state = copy.deepcopy(states["action_space"])


class Checkpointer(BaseCallback):
    """Write ``checkpoint.zip`` at the first rollout start at or after every ``every`` model
    timesteps (SB3's ``num_timesteps``; 0: never); see the module docstring.

    Args:
        run_dir: the run folder.
        every: model timesteps between checkpoints (0: none).
        config: the run's config (a dataclass), saved for ``--resume``.
        eval_callback: the run's `baselines.evaluation.SuccessEvalCallback` (its curve rows and
            call count are saved).
        recorder: the training env's `EpisodeRecorder` or `VecEpisodeRecorder`, or None (the
            episodes in progress are then not saved, and a resumed run starts new ones).
        monitor: the training env's `Monitor` or `VecMonitor`, or None.
    """

    def __init__(self, run_dir: Path, *, every: int, config: Any, eval_callback: BaseCallback,
                 recorder: EpisodeRecorder | VecEpisodeRecorder | None = None,
                 monitor: Monitor | VecMonitor | None = None) -> None:
        super().__init__(0)
        self.run_dir, self.every, self.config = Path(run_dir), int(every), config
        self.eval_callback, self.recorder, self.monitor = eval_callback, recorder, monitor
        self.next_due = self.every

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        if self.every > 0 and self.num_timesteps >= self.next_due:
            self.next_due = (self.num_timesteps // self.every + 1) * self.every
            self.save()

    def save(self) -> Path:
        """Write the checkpoint now (atomically); returns its path."""
        model = self.model
        state = {
            "format": CHECKPOINT_FORMAT,
            "config": self.config,
            "num_timesteps": model.num_timesteps,
            "rng": _rng_states(model),
            "curve_rows": copy.deepcopy(self.eval_callback.rows),
            "eval_calls": self.eval_callback.n_calls,
            # Snapshots still being evaluated in a second process (`baselines.eval_worker`): the
            # resumed run evaluates them again, so its curve is the uninterrupted run's.
            "evaluations_in_flight": list(getattr(self.eval_callback, "in_flight", [])),
            "next_due": self.next_due,
            "monitor": None if self.monitor is None else {
                "fields": copy.deepcopy({k: getattr(self.monitor, k)
                                         for k in _MONITOR_FIELDS[type(self.monitor)]}),
                "elapsed_s": time.time() - self.monitor.t_start,
            },
            "episode": None if self.recorder is None else copy.deepcopy(self.recorder.record),
            # The action whose env step is in flight (`baselines.env_process`): the resumed run
            # steps it first, as the uninterrupted run collects it.
            "prefetched_action": copy.deepcopy(getattr(model, "prefetched_action", None)),
        }
        model_bytes = io.BytesIO()
        model.save(model_bytes)
        path = self.run_dir / CHECKPOINT
        with atomic_path(path) as temp, zipfile.ZipFile(temp, "w", zipfile.ZIP_STORED) as archive:
            archive.writestr("model.zip", model_bytes.getvalue())
            archive.writestr("state.pkl", pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
            buffer = getattr(model, "replay_buffer", None)
            if buffer is not None:
                with archive.open("replay_buffer.pkl", "w", force_zip64=True) as stream:
                    pickle.dump(_filled_part(buffer), stream, protocol=pickle.HIGHEST_PROTOCOL)
            archive.writestr("meta.json", json.dumps({
                "format": CHECKPOINT_FORMAT, "num_timesteps": model.num_timesteps,
                "config": config_values(self.config),
            }, indent=2))
        return path


def _filled_part(buffer: Any) -> tuple[Any, list[str]]:
    """A shallow copy of a replay buffer whose per-slot arrays are cut to the filled slots, and
    the names of those arrays: SB3 allocates all ``buffer_size`` slots at once, so pickling the
    buffer as it is would write the whole capacity (1 GB for flat_her's) at every checkpoint."""
    part = copy.copy(buffer)
    cut = []
    if not buffer.full:
        for name, value in vars(buffer).items():
            if isinstance(value, np.ndarray) and value.ndim and value.shape[0] == buffer.buffer_size:
                setattr(part, name, value[: buffer.pos])
                cut.append(name)
            elif isinstance(value, dict) and value and all(
                isinstance(v, np.ndarray) and v.ndim and v.shape[0] == buffer.buffer_size
                for v in value.values()
            ):
                setattr(part, name, {k: v[: buffer.pos] for k, v in value.items()})
                cut.append(name)
    return part, cut


def _full_size(buffer: Any, cut: list[str]) -> Any:
    """The inverse of `_filled_part`: the cut arrays back at full capacity, zeros after the
    filled slots as SB3 allocates them."""

    def grow(array: np.ndarray) -> np.ndarray:
        full = np.zeros((buffer.buffer_size, *array.shape[1:]), dtype=array.dtype)
        full[: len(array)] = array
        return full

    for name in cut:
        value = getattr(buffer, name)
        grown = {k: grow(v) for k, v in value.items()} if isinstance(value, dict) else grow(value)
        setattr(buffer, name, grown)
    return buffer


@dataclasses.dataclass
class Checkpoint:
    """What `read_checkpoint` found in a run folder."""

    path: Path
    """the checkpoint file"""
    state: dict[str, Any]
    """the contents of ``state.pkl`` (see `Checkpointer.save`)"""

    def model_file(self) -> io.BytesIO:
        """``model.zip`` as a file object, for ``Algorithm.load``."""
        with zipfile.ZipFile(self.path) as archive:
            return io.BytesIO(archive.read("model.zip"))

    def replay_buffer(self) -> Any:
        with zipfile.ZipFile(self.path) as archive:
            if "replay_buffer.pkl" not in archive.namelist():
                return None
            with archive.open("replay_buffer.pkl") as stream:
                return _full_size(*pickle.load(stream))


def read_checkpoint(run_dir: Path) -> Checkpoint:
    """The checkpoint of ``run_dir``; a `RunError` naming the file if it is missing or unreadable."""
    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        raise RunError(f"--resume: no {CHECKPOINT} in {run_dir} (a finished run deletes its checkpoint)")
    try:
        with zipfile.ZipFile(path) as archive:
            state = pickle.loads(archive.read("state.pkl"))
    except Exception as error:  # zipfile and pickle raise many kinds for a damaged file
        raise RunError(f"{path} is not a readable checkpoint ({error})") from error
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise RunError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint")
    return Checkpoint(path, state)


def resumed_config(config: Any) -> Any:
    """``config`` itself, or with ``config.resume`` set, the config saved in that run's checkpoint.

    Flags given beside ``--resume`` must agree with the saved run: a field that differs from both
    its default and the saved value is a `RunError` (the run continues with its own settings).
    ``progress`` is taken from the command line. A config saved before a field was renamed
    (docs/index.md "Command-line vocabulary") is brought to the current names (`current_config`).
    """
    if config.resume is None:
        return config
    saved = read_checkpoint(config.resume).state["config"]
    if type(saved) is type(config):
        saved = current_config(saved)
    else:
        raise RunError(
            f"--resume {config.resume}: the checkpoint is of a {type(saved).__name__} run, "
            f"not {type(config).__name__}"
        )
    defaults = type(config)()
    conflicts = [
        f"--{f.name.replace('_', '-')} (given {getattr(config, f.name)!r}, the run has "
        f"{getattr(saved, f.name)!r})"
        for f in dataclasses.fields(config)
        if f.name not in RUNTIME_FIELDS
        and getattr(config, f.name) != getattr(defaults, f.name)
        and getattr(config, f.name) != getattr(saved, f.name)
    ]
    if conflicts:
        raise RunError(f"--resume continues a run with its saved config; these flags differ: "
                       f"{'; '.join(conflicts)}")
    return dataclasses.replace(saved, **{name: getattr(config, name) for name in RUNTIME_FIELDS})


def current_config(saved: Any) -> Any:
    """A config unpickled from a checkpoint, rebuilt with the current field names.

    Unpickling restores the saved attributes without calling ``__init__``, so a field renamed
    since would read the class's default. The saved values are passed to the constructor under
    their new names (the class's ``RENAMED_FIELDS``, old -> new); a deprecated field kept under its
    old name (``timesteps``) is converted by ``__post_init__`` as a flag would be, without the
    warning; a field added since takes the value the old run had in effect (the class's
    ``OLDER_CHECKPOINT_VALUES``), else its default. A value the config no longer knows is a
    `RunError`.
    """
    import warnings

    names = {f.name for f in dataclasses.fields(saved)}
    values = dict(vars(saved))
    if set(values) == names:
        return saved
    renamed = getattr(type(saved), "RENAMED_FIELDS", {})
    values = {**getattr(type(saved), "OLDER_CHECKPOINT_VALUES", {}),
              **{renamed.get(k, k): v for k, v in values.items()}}
    unknown = sorted(set(values) - names)
    if unknown:
        raise RunError(f"the checkpoint's {type(saved).__name__} has fields {unknown} that this version "
                       f"does not know; resume it with the version that wrote it")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        return type(saved)(**values)


def load_model(algorithm: type[BaseAlgorithm], checkpoint: Checkpoint, env, *, device: str,
               tensorboard_log: Path) -> BaseAlgorithm:
    """The checkpoint's model on ``env``, with its replay buffer, ready for `restore_state`."""
    # force_reset=False keeps the saved _last_obs; the env is brought to it by restore_state.
    model = algorithm.load(checkpoint.model_file(), env=env, device=device, force_reset=False,
                           tensorboard_log=str(tensorboard_log))
    buffer = checkpoint.replay_buffer()
    if buffer is not None:
        if isinstance(buffer, HerReplayBuffer):
            buffer.set_env(model.get_env())
        model.replay_buffer = buffer
    return model


def restore_state(model: BaseAlgorithm, checkpoint: Checkpoint, *, eval_callback: BaseCallback,
                  checkpointer: Checkpointer, recorder: EpisodeRecorder | VecEpisodeRecorder | None = None,
                  monitor: Monitor | VecMonitor | None = None, fresh_reset_seed: int | None = None) -> None:
    """Put the training env, the callbacks and every generator back where the checkpoint was.

    With a ``recorder`` the episode in progress is replayed and checked against the model's
    ``_last_obs``; without one the env starts new episodes (``reset`` seeded ``fresh_reset_seed``).
    """
    state = checkpoint.state
    venv = model.get_env()
    if recorder is not None and state["episode"] is not None:
        observation = recorder.replay(state["episode"])
        _check_replayed(checkpoint, observation, model._last_obs)
        venv._reset_seeds()  # load() seeded the env's next reset; no reset is due
    else:
        venv.seed(fresh_reset_seed)
        model._last_obs = venv.reset()
        model._last_episode_starts = np.ones((venv.num_envs,), dtype=bool)
    if monitor is not None and state["monitor"] is not None:
        for name, value in copy.deepcopy(state["monitor"]["fields"]).items():
            setattr(monitor, name, value)
        monitor.t_start = time.time() - state["monitor"]["elapsed_s"]
    eval_callback.rows[:] = copy.deepcopy(state["curve_rows"])
    eval_callback.n_calls = state["eval_calls"]
    in_flight = state.get("evaluations_in_flight", [])
    if in_flight and not hasattr(eval_callback, "in_flight"):
        raise RunError(f"{checkpoint.path}: its run evaluated in a second process, and "
                       f"{len(in_flight)} evaluation(s) were in flight; resume it with eval_process on")
    if in_flight:
        eval_callback.in_flight[:] = in_flight
    checkpointer.next_due = state["next_due"]
    if state.get("prefetched_action") is not None:
        if not hasattr(model, "prefetched_action"):
            raise RunError(f"{checkpoint.path}: its run stepped the env in a second process with an "
                           "action in flight; resume it with env_process on")
        model.prefetched_action = copy.deepcopy(state["prefetched_action"])
    _set_rng_states(model, state["rng"])


def _check_replayed(checkpoint: Checkpoint, observation: Any, last_obs: Any) -> None:
    replayed = observation if isinstance(observation, dict) else {"": observation}
    saved = last_obs if isinstance(last_obs, dict) else {"": last_obs}
    for key, value in saved.items():
        if not np.array_equal(np.asarray(replayed[key], dtype=value.dtype).reshape(value.shape), value):
            raise RunError(
                f"{checkpoint.path}: replaying the episode in progress gave another observation "
                f"({key or 'observation'}) than the saved one; was the task or its code changed?"
            )
