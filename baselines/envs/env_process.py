"""The training env in a second process, its next step running while SAC makes its gradient step.

The main job's loop is strictly sequential in SB3: choose an action, step the env (for the
hierarchy: ``skill_interval`` low-level steps of physics and primitive inference), store the
transition, make one gradient step, repeat. The env step and the gradient step hold one core each
for about a third and a half of the time; threads cannot overlap them (SB3's update is hundreds of
small torch calls and the env step is Python around MuJoCo, so the GIL serialises most of both:
measured 0.90x of their sum). Two processes can:

* `EnvProcess` is a `gymnasium.Env` whose episodes run in a spawned worker process (an
  `baselines.run.episodes.EpisodeRecorder` around ``make_env()``, so ``--resume`` replays there). It keeps
  a local, never-stepped copy of the env for the spaces and the vectorised ``compute_reward`` that
  HER calls on every minibatch. ``step_async(action)`` starts a step in the worker;
  ``step(action)`` then collects it.
* `PrefetchedCollection` (a mixin of SAC and TQC, see `baselines.sac.sac_her.algorithm_class`) makes
  SB3's loop use that: at the start of each ``train`` call it chooses the *next* action (SB3's own
  ``_sample_action``, with the policy before this gradient step) and starts its env step, then
  makes the gradient step, while the worker steps the env. The next ``collect_rollouts`` takes
  that action and collects the step.

What this changes in learning: each action is chosen by the policy of one gradient step earlier
(a lag of one update in 15,000, as in asynchronous actor-learner setups), and the random draws of
acting and learning come in another order. Runs stay deterministic: same seed, same run, and
``--resume`` continues to the same final model bit for bit (the checkpoint holds the chosen
action whose step is in flight; tests/test_env_process.py checks both). A bad action raises the
env's own error in the training process, and a worker that dies raises `EnvProcessError`.
"""

from __future__ import annotations

import pickle
import traceback
from collections.abc import Callable
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from baselines.run import episodes
from baselines.run.eval_worker import start_worker, stop_worker


class EnvProcessError(RuntimeError):
    """The env's process failed or exited; the message holds its traceback where it sent one."""


class EnvProcess(gymnasium.Env):
    """``make_env()``'s episodes, in a worker process; see the module docstring.

    Duck-types `baselines.run.episodes.EpisodeRecorder` (``record``, ``replay``) for the checkpoints.

    Args:
        make_env: builds the env; must pickle (a module-level function or a `functools.partial`
            of one), since the worker is started with ``spawn``.
        local: an env of this process that ``make_env`` built, read for the spaces, the skill
            interval and the stateless ``compute_reward`` only (the trainer's evaluation env, so
            that this process builds one env, not two); None: built here, and closed with this.
    """

    def __init__(self, make_env: Callable[[], gymnasium.Env], *, local: gymnasium.Env | None = None) -> None:
        self._conn, self._process = start_worker(_serve, make_env, name="coopskill-env",
                                                 what="the env process", flag="env_process")
        self._owns_local = local is None
        try:  # built while the worker starts and builds its own
            self.local = make_env() if local is None else local
        except BaseException:
            self._process.kill()
            raise
        self.observation_space = self.local.observation_space
        self.action_space = self.local.action_space
        self.metadata = self.local.metadata
        self.render_mode = None
        #: The action whose step `step_async` started and `step` has not collected, and the
        #: worker's answer to it where it was read early (for `record`).
        self._in_flight: np.ndarray | None = None
        self._answer: tuple[str, Any] | None = None
        self._unpack(self._receive_message())  # the worker's env is built (or its error raised here)

    # --- what HER and the trainers read ------------------------------------------------------
    @property
    def steps_per_action(self) -> int:
        return self.local.steps_per_action

    def compute_reward(self, achieved_goal, desired_goal, info):
        return self.local.compute_reward(achieved_goal, desired_goal, info)

    # --- episodes ----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        return self._call("reset", seed, options)

    def step_async(self, action: Any) -> None:
        """Start the env step of ``action`` in the worker; `step` with the same action collects it."""
        if self._in_flight is not None:
            raise RuntimeError("step_async() while a step is in flight; collect it with step() first")
        action = np.array(action, copy=True)
        self._send(("step", (action,)))
        self._in_flight, self._answer = action, None

    def step(self, action: Any):
        if self._in_flight is None:
            return self._call("step", action)
        started = self._in_flight
        answer = self._take_in_flight()
        if not np.array_equal(np.asarray(action), started):
            raise RuntimeError(
                f"step({action!r}) while the step of another action ({started!r}) was in flight"
            )
        return self._unpack(answer)

    @property
    def record(self) -> episodes.EpisodeRecord | None:
        """The episode in progress up to the last collected step (`EpisodeRecorder.record`)."""
        if self._in_flight is None:
            return self._call("record")
        self._in_flight_answer()  # the worker answers in order: the step first
        self._send(("record", ()))
        record = self._unpack(self._receive_message())
        if record is not None:
            record.actions.pop()  # started, not collected: the checkpoint holds its action instead
        return record

    def replay(self, record: episodes.EpisodeRecord) -> Any:
        """Rebuild ``record``'s episode in the worker (`EpisodeRecorder.replay`); its last observation."""
        return self._call("replay", record)

    def close(self) -> None:
        stop_worker(self._conn, self._process)
        if self._owns_local:
            self.local.close()

    # --- the pipe ----------------------------------------------------------------------------
    def _in_flight_answer(self) -> tuple[str, Any]:
        """The worker's answer to the step in flight (waiting for it), kept until it is taken."""
        if self._answer is None:
            self._answer = self._receive_message()
        return self._answer

    def _take_in_flight(self) -> tuple[str, Any]:
        """The answer to the step in flight (waiting for it), which is then no longer in flight."""
        answer = self._in_flight_answer()
        self._in_flight = self._answer = None
        return answer

    def _call(self, name: str, *args: Any) -> Any:
        if self._in_flight is not None:
            # A step started and never collected (the run ended right after starting it): the
            # env moves on from it, as an in-process env would after an unused step.
            self._take_in_flight()
        self._send((name, args))
        return self._unpack(self._receive_message())

    def _send(self, message: Any) -> None:
        try:
            self._conn.send(message)
        except (BrokenPipeError, OSError) as error:
            raise self._exited() from error

    def _receive_message(self) -> tuple[str, Any]:
        try:
            return self._conn.recv()
        except (EOFError, OSError) as error:
            raise self._exited() from error

    @staticmethod
    def _unpack(message: tuple[str, Any]) -> Any:
        kind, value = message
        if kind == "raise":  # the env's own exception (a bad action's ActionError, ...), re-raised here
            error, text = value
            raise error from EnvProcessError(f"raised in the env process:\n{text}")
        if kind == "error":
            raise EnvProcessError(f"the env process failed:\n{value}")
        return value

    def _exited(self) -> EnvProcessError:
        self._process.join(timeout=5)
        return EnvProcessError(
            f"the env process exited (code {self._process.exitcode}) before answering; its own "
            "traceback, if it got to print one, is on stderr above. A script that trains must start "
            "under `if __name__ == '__main__':` (the process is spawned and imports it); "
            "env_process=False steps the env in-process"
        )


def _serve(conn, make_env: Callable[[], gymnasium.Env]) -> None:
    """The worker's loop: build the env once, then answer every request in order."""
    import torch

    torch.set_num_threads(1)
    try:
        env = episodes.EpisodeRecorder(make_env())
    except Exception:
        conn.send(("error", traceback.format_exc()))
        conn.close()
        return
    calls = {
        "reset": lambda seed, options: env.reset(seed=seed, options=options),
        "step": env.step,
        "record": lambda: env.record,
        "replay": env.replay,
    }
    conn.send(("ok", None))
    try:
        while (message := conn.recv()) is not None:
            name, args = message
            try:
                conn.send(("ok", calls[name](*args)))
            except Exception as error:  # back to the trainer, which raises it
                text = traceback.format_exc()
                try:
                    pickle.dumps(error)
                    conn.send(("raise", (error, text)))
                except Exception:
                    conn.send(("error", text))
        env.close()
    except (BrokenPipeError, EOFError, OSError):  # the trainer exited
        pass
    finally:
        conn.close()


def env_process_of(model: OffPolicyAlgorithm) -> EnvProcess | None:
    """The `EnvProcess` under ``model``'s single training env (through its wrappers), or None."""
    venv = model.get_env()
    envs = getattr(venv, "envs", None)
    if venv is None or envs is None or len(envs) != 1:
        return None
    env = envs[0]
    while isinstance(env, gymnasium.Wrapper):
        env = env.env
    return env if isinstance(env, EnvProcess) else None


class PrefetchedCollection(OffPolicyAlgorithm):
    """SB3's off-policy loop with each env step started before the gradient step it overlaps;
    see the module docstring. Without an `EnvProcess` under the model it is the base class."""

    #: (env actions, buffer actions) chosen for the step in flight, which the next
    #: ``collect_rollouts`` takes instead of choosing again; saved in checkpoints.
    prefetched_action: tuple[np.ndarray, np.ndarray] | None = None

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "prefetched_action"]

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        env = env_process_of(self)
        if env is not None and self.prefetched_action is None:
            actions, buffer_actions = self._sample_action(self.learning_starts, self.action_noise, 1)
            env.step_async(actions[0])
            self.prefetched_action = (actions, buffer_actions)
        super().train(gradient_steps, batch_size)

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        if self.prefetched_action is not None:
            # A resumed run restores it with no step in flight: the env then steps it in step().
            chosen, self.prefetched_action = self.prefetched_action, None
            return chosen
        return super()._sample_action(learning_starts, action_noise, n_envs)
