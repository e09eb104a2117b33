"""Checkpoints and resuming: what ``checkpoint.zip`` holds, how it is written, read and restored.

**Checkpoints.** Every ``--checkpoint-every`` trainer steps (by default at each evaluation's
interval; 0: never) the `Checkpointer` callback writes ``checkpoint.zip``, one file:

* ``model.zip``: SB3's ``model.save`` (networks, optimizers, ``num_timesteps``, ``_n_updates``,
  ``_episode_num``, ``_last_obs``, ``_last_episode_starts``, the episode-info buffers);
* ``replay_buffer.pkl``: the replay buffer of an off-policy model (`HerReplayBuffer` included;
  it is given the env again with ``set_env`` on resume);
* ``state.pkl``: the run's config, the RNG states (Python's ``random``, NumPy's global generator,
  torch's, the action space's), the evaluation callback's curve rows and call count, the
  ``Monitor``'s episode counters, how the training episode in progress began
  (`EpisodeRecord`), and, with the env in a second process (`baselines.envs.env_process`), the action
  already chosen whose env step is in flight (the record leaves that step out; the resumed run
  steps it first, as the uninterrupted run collects it).

It is written between two of SB3's rollouts (``on_rollout_start``): after the gradient steps of
the last collected step and before the next env step, where SB3's own loop can pick up again.

**Resuming.** ``--resume RUN_FOLDER`` reads the run's config from its checkpoint (flags that
contradict it are refused, see `resumed_config`), loads the model and the buffer, restores every
generator, rebuilds the training episode in progress and continues with
``learn(..., reset_num_timesteps=False)`` to the configured budget. A finished run deletes its
checkpoint.
"""

from __future__ import annotations

import copy
import dataclasses
import io
import json
import pickle
import random
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecMonitor

from baselines.run import describe_load_error
from baselines.run.episodes import EpisodeRecorder, VecEpisodeRecorder
from baselines.run.files import CHECKPOINT, RunError, config_values
from coopskill_envs.core.files import atomic_path

#: Version of the layout of ``checkpoint.zip``.
CHECKPOINT_FORMAT = "coopskill-baselines-checkpoint-1"
#: Config fields that ``--resume`` takes from the command line instead of the checkpoint.
RUNTIME_FIELDS = frozenset({"resume", "progress"})

#: The episode counters of SB3's monitors, saved in a checkpoint.
_MONITOR_FIELDS = {
    Monitor: ("rewards", "needs_reset", "episode_returns", "episode_lengths", "episode_times",
              "total_steps", "current_reset_info"),
    VecMonitor: ("episode_returns", "episode_lengths", "episode_count"),
}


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
        eval_callback: the run's `baselines.run.evaluation.SuccessEvalCallback` (its curve rows and
            call count are saved).
        recorder: the training env's `EpisodeRecorder` or `VecEpisodeRecorder`, or None (the
            episodes in progress are then not saved, and a resumed run starts new ones).
        monitor: the training env's `Monitor` or `VecMonitor`, or None.
        stateful: more of the run's parts whose state a checkpoint keeps, by name: each has
            ``state_dict()`` and ``load_state_dict(state)`` (`baselines.run.exploration.ExplorationLog`).
    """

    def __init__(self, run_dir: Path, *, every: int, config: Any, eval_callback: BaseCallback,
                 recorder: EpisodeRecorder | VecEpisodeRecorder | None = None,
                 monitor: Monitor | VecMonitor | None = None, stateful: dict[str, Any] | None = None) -> None:
        super().__init__(0)
        self.run_dir, self.every, self.config = Path(run_dir), int(every), config
        self.eval_callback, self.recorder, self.monitor = eval_callback, recorder, monitor
        self.stateful = dict(stateful or {})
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
            # Snapshots still being evaluated in a second process (`baselines.run.eval_worker`): the
            # resumed run evaluates them again, so its curve is the uninterrupted run's.
            "evaluations_in_flight": list(getattr(self.eval_callback, "in_flight", [])),
            "next_due": self.next_due,
            "monitor": None if self.monitor is None else {
                "fields": copy.deepcopy({k: getattr(self.monitor, k)
                                         for k in _MONITOR_FIELDS[type(self.monitor)]}),
                "elapsed_s": time.time() - self.monitor.t_start,
            },
            "episode": None if self.recorder is None else copy.deepcopy(self.recorder.record),
            # The action whose env step is in flight (`baselines.envs.env_process`): the resumed run
            # steps it first, as the uninterrupted run collects it.
            "prefetched_action": copy.deepcopy(getattr(model, "prefetched_action", None)),
            "stateful": {name: copy.deepcopy(part.state_dict()) for name, part in self.stateful.items()},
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
                try:
                    return _full_size(*pickle.load(stream))
                except ModuleNotFoundError as error:  # a class of a module that has moved since
                    raise RunError(f"{self.path}: its replay buffer does not load "
                                   f"({describe_load_error(error)})") from error


def read_checkpoint(run_dir: Path) -> Checkpoint:
    """The checkpoint of ``run_dir``; a `RunError` naming the file if it is missing or unreadable."""
    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        raise RunError(f"--resume: no {CHECKPOINT} in {run_dir} (a finished run deletes its checkpoint)")
    try:
        with zipfile.ZipFile(path) as archive:
            state = pickle.loads(archive.read("state.pkl"))
    except Exception as error:  # zipfile and pickle raise many kinds for a damaged file
        raise RunError(f"{path} is not a readable checkpoint ({describe_load_error(error)})") from error
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise RunError(f"{path} is not a {CHECKPOINT_FORMAT} checkpoint")
    return Checkpoint(path, state)


def resumed_config(config: Any) -> Any:
    """``config`` itself, or with ``config.resume`` set, the config saved in that run's checkpoint.

    Flags given beside ``--resume`` must agree with the saved run: a field that differs from both
    its default and the saved value is a `RunError` (the run continues with its own settings).
    ``progress`` is taken from the command line. A config saved before a field was renamed
    (docs/index.md "Command-line vocabulary") is brought to the current names (`current_config`).
    The config is built from the saved one once (``dataclasses.replace``), and not rebuilt after.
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


#: The one migration of a config saved in a checkpoint by an older version: fields renamed since,
#: old -> new, of every trainer's config (the value and its unit unchanged).
RENAMED_FIELDS = {
    "progress_bar": "progress", "torch_threads": "threads", "net_width": "hidden_size",
    "net_depth": "hidden_layers", "num_threads": "step_threads", "eval": "model",
}
#: Fields of older configs whose unit or meaning changed since: a checkpoint holding one (with a value
#: other than the one that needs no conversion) is refused, naming the field.
CHANGED_FIELDS = {
    "step_unit": ("env_steps", "buffer_size, learning_starts, train_freq, eval_freq and checkpoint_every "
                               "counted skill choices"),
    "timesteps": (None, "the budget was --timesteps, in the trainer's steps"),
    "num_cpus": (None, "flat_marl's buffer_size and learning_starts counted agent transitions"),
}


def current_config(saved: Any) -> Any:
    """A config unpickled from a checkpoint, rebuilt with the current field names.

    Unpickling restores the saved attributes without calling ``__init__``, so a field renamed
    since would read the class's default. The saved values are passed to the constructor under
    their new names (`RENAMED_FIELDS`, the one migration); a field added since takes its default
    (which is what runs did before it existed). A field whose unit changed (`CHANGED_FIELDS`) or
    that the config no longer knows is a `RunError`: resume such a run with the version that
    wrote it.
    """
    names = {f.name for f in dataclasses.fields(saved)}
    values = dict(vars(saved))
    if set(values) == names:
        return saved
    kind = type(saved).__name__
    for name, (harmless, change) in CHANGED_FIELDS.items():
        if name in values and values.pop(name) != harmless:
            raise RunError(f"the checkpoint's {kind} was saved by an older version ({change}); resume it "
                           f"with the version that wrote it")
    values = {RENAMED_FIELDS.get(k, k): v for k, v in values.items()}
    unknown = sorted(set(values) - names)
    if unknown:
        raise RunError(f"the checkpoint's {kind} has fields {unknown} that this version "
                       f"does not know; resume it with the version that wrote it")
    return type(saved)(**values)


def load_model(algorithm: type[BaseAlgorithm], checkpoint: Checkpoint, env, *, device: str,
               tensorboard_log: Path) -> BaseAlgorithm:
    """The checkpoint's model on ``env``, with its replay buffer, ready for `restore_state`."""
    # force_reset=False keeps the saved _last_obs; the env is brought to it by restore_state.
    try:
        model = algorithm.load(checkpoint.model_file(), env=env, device=device, force_reset=False,
                               tensorboard_log=str(tensorboard_log))
    except ModuleNotFoundError as error:  # a class of a module that has moved since
        raise RunError(
            f"{checkpoint.path}: its model does not load ({describe_load_error(error)})"
        ) from error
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
    for name, part in checkpointer.stateful.items():
        if name in state.get("stateful", {}):  # a checkpoint written before the part existed has none
            part.load_state_dict(copy.deepcopy(state["stateful"][name]))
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
