"""Evaluation in a second process, on snapshots of the policy, while training goes on.

The main job trains on one core; its evaluations (20 episodes of 500 low-level steps every 1,500
skill choices, about 15% of its time) can run on the other. `ConcurrentSuccessEvalCallback` is
`baselines.run.evaluation.SuccessEvalCallback` with each evaluation but the last handed to an
`EvalWorker`: at the evaluation's step the actor's weights are copied (a ``state_dict`` snapshot)
and sent to the worker, which evaluates them with its own env on the same fixed seeds, while
training continues. Results come back in order and are recorded at the step they were taken at,
so ``curve.csv`` lists the same rows as an in-process run. The final evaluation waits for the
pending ones and then evaluates the model itself, half of its episodes in process and half in the
worker, so the curve's last row is the saved model.

Deterministic evaluation draws no random numbers in the training process, so moving it to
another process changes nothing in training: the same seed gives the same curve, bit for bit
(tests/test_speed.py checks it).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import queue
import threading
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import torch
from stable_baselines3.common.base_class import BaseAlgorithm

from baselines.run.evaluation import (
    EvalResult,
    SuccessEvalCallback,
    atomic_save,
    episode_outcomes,
    eval_seeds,
    evaluate,
    save_with_actor,
    summarize,
    validation_seeds,
)


class EvalWorkerError(RuntimeError):
    """The evaluation process failed; the message holds its traceback."""


class EvalWorker:
    """A process that evaluates snapshots of an SB3 model's actor on ``episodes`` fixed seeds.

    The process is started with ``spawn``, so it imports the ``__main__`` module of the trainer:
    a script that trains must do so under ``if __name__ == "__main__":``.

    Args:
        make_env: builds the evaluation env in the worker; must pickle (a module-level function
            or a `functools.partial` of one), since the worker is started with ``spawn``.
        model: the model being trained; the worker builds a policy of the same class and spaces.
        episodes: evaluation episodes per snapshot.
    """

    def __init__(self, make_env: Callable[[], Any], model: BaseAlgorithm, *, episodes: int) -> None:
        policy_spec = {
            "policy_class": model.policy_class, "observation_space": model.observation_space,
            "action_space": model.action_space, "lr_schedule": model.lr_schedule,
            "policy_kwargs": model.policy_kwargs,
        }
        self._conn, self._process = start_worker(
            _serve, make_env, policy_spec, episodes, name="coopskill-eval",
            what="evaluation in a second process", flag="eval_process",
        )
        self.pending: list[Any] = []

    def submit(
        self, key: Any, actor_state: dict[str, torch.Tensor], seeds: Sequence[int] | None = None
    ) -> None:
        """Queue an evaluation of ``actor_state``; its result comes back with ``key``: an
        `EvalResult` of the ``episodes`` fixed seeds, or with ``seeds`` the list of their
        `EpisodeOutcome` (a part of an evaluation, for `summarize`)."""
        self._conn.send((key, actor_state, None if seeds is None else list(seeds)))
        self.pending.append(key)

    def results(self, *, wait: bool = False) -> list[tuple[Any, EvalResult]]:
        """The finished evaluations, in submission order; with ``wait``, all pending ones."""
        done = []
        while self.pending and (wait or self._conn.poll()):
            try:
                key, result = self._conn.recv()
            except (EOFError, OSError) as error:
                self._process.join(timeout=5)
                raise EvalWorkerError(
                    f"the evaluation process exited (code {self._process.exitcode}) before answering; "
                    "its own traceback, if it got to print one, is on stderr above. One cause is "
                    "common: a script that trains must start under `if __name__ == '__main__':` "
                    "(the process is spawned and imports it); eval_process=False evaluates in-process"
                ) from error
            if key == "error":
                raise EvalWorkerError(f"evaluation in the worker process failed:\n{result}")
            if key != self.pending[0]:
                raise EvalWorkerError(
                    f"evaluation results out of order: {key!r}, expected {self.pending[0]!r}"
                )
            self.pending.pop(0)
            done.append((key, result))
        return done

    def close(self) -> None:
        """Stop the worker once it has evaluated what was sent (after 10 s it is terminated)."""
        stop_worker(self._conn, self._process)


def start_worker(target: Callable[..., None], make_env: Callable[[], Any], *args: Any, name: str, what: str,
                 flag: str) -> tuple[Any, multiprocessing.Process]:
    """Spawn ``target(conn, make_env, *args)`` in a process; returns this side's pipe end and the
    process. ``make_env`` must pickle (a ValueError naming ``what`` and the ``flag`` that turns the
    worker off, else)."""
    try:
        pickle.dumps(make_env)
    except (pickle.PicklingError, AttributeError, TypeError) as error:
        raise ValueError(
            f"{what} needs a picklable env factory (a module-level function or functools.partial), "
            f"got {make_env!r} ({error}); or turn {flag} off"
        ) from error
    # spawn, not fork: a forked copy of a process that has started OpenMP or EGL can hang.
    context = multiprocessing.get_context("spawn")
    conn, child = context.Pipe()
    process = context.Process(target=target, args=(child, make_env, *args), daemon=True, name=name)
    process.start()
    child.close()
    return conn, process


def stop_worker(conn: Any, process: multiprocessing.Process) -> None:
    """Ask a `start_worker` process to stop (None down the pipe); after 10 s it is terminated."""
    if process.is_alive():
        try:
            conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        process.join(timeout=10)
        if process.is_alive():
            process.terminate()
            process.join()
    conn.close()


def _yield_to_training() -> None:
    """Lower this process's priority: where the cores are few, the training process and its env
    process are the run's critical path, and evaluations only have to be done by its end."""
    try:
        os.nice(EVAL_NICENESS)
    except (AttributeError, OSError):  # no nice() here, or not allowed: run at normal priority
        pass


#: How much lower the evaluation process's priority is than the training's (``os.nice``).
EVAL_NICENESS = 10


def _receive_all(conn, inbox: queue.Queue) -> None:
    """Move every message from the pipe into ``inbox`` (None at the end), so that a snapshot sent
    while an evaluation runs never waits in the pipe, which would block the trainer's send."""
    try:
        while (message := conn.recv()) is not None:
            inbox.put(message)
    except (EOFError, OSError):  # the trainer exited
        pass
    inbox.put(None)


def _serve(conn, make_env: Callable[[], Any], policy_spec: dict[str, Any], episodes: int) -> None:
    """The worker's loop: build env and policy once, then evaluate each snapshot sent."""
    torch.set_num_threads(1)
    _yield_to_training()
    inbox: queue.Queue = queue.Queue()
    threading.Thread(target=_receive_all, args=(conn, inbox), daemon=True).start()
    try:
        env = make_env()
        spec = dict(policy_spec)
        policy = spec.pop("policy_class")(
            spec["observation_space"], spec["action_space"], spec["lr_schedule"], **spec["policy_kwargs"]
        )
        policy.set_training_mode(False)
        predict = lambda obs: policy.predict(obs, deterministic=True)[0]  # noqa: E731
        while (message := inbox.get()) is not None:
            key, actor_state, seeds = message
            policy.actor.load_state_dict(actor_state)
            conn.send((key, evaluate(predict, env, episodes=episodes) if seeds is None
                       else episode_outcomes(predict, env, seeds)))
        env.close()
    except (BrokenPipeError, EOFError):  # the trainer exited
        pass
    except Exception:  # any failure goes back to the trainer, which raises it
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


class ConcurrentSuccessEvalCallback(SuccessEvalCallback):
    """`SuccessEvalCallback` whose evaluations (all but the final one) run in an `EvalWorker`.

    Args:
        make_env: the evaluation env's factory for the worker (see `EvalWorker`).
        eval_env, eval_freq, episodes, steps_per_env_step, curve_path: as `SuccessEvalCallback`;
            ``eval_env`` is used for the final, in-process evaluation.
    """

    def __init__(self, eval_env, *, make_env: Callable[[], Any], **kwargs: Any) -> None:
        super().__init__(eval_env, **kwargs)
        self.make_env = make_env
        self.worker: EvalWorker | None = None
        #: Snapshots sent to the worker whose results have not come back, in submission order.
        self.in_flight: list[tuple[Any, dict[str, torch.Tensor]]] = []

    def _init_callback(self) -> None:
        self.worker = EvalWorker(self.make_env, self.model, episodes=self.episodes)
        # A resumed run's evaluations that were in flight at its checkpoint (`baselines.run`).
        for key, state in self.in_flight:
            self.worker.submit(key, state, seeds=self._seeds() if self.validation_episodes else None)

    def _on_training_start(self) -> None:
        # A resumed run's evaluations in flight (its start's included) come back from the worker;
        # an empty curve then does not mean a fresh run.
        if not self.in_flight:
            super()._on_training_start()

    def _on_step(self) -> bool:
        keep_going = super()._on_step()
        self._record_finished(wait=False)
        return keep_going

    def _evaluate(self) -> None:
        if self.num_timesteps >= self.model._total_timesteps:
            return  # the last step's evaluation is replaced by the final one: do not wait for it
        state = self._snapshot()
        key = (self.num_timesteps, self.low_level_steps())
        # With a validation, one job of both seed lists: its episode outcomes come back in order.
        self.worker.submit(key, state, seeds=self._seeds() if self.validation_episodes else None)
        self.in_flight.append((key, state))

    def _on_training_end(self) -> None:
        self._record_finished(wait=True)
        if self.rows and self.rows[-1]["timesteps"] == self.num_timesteps:
            self.rows.pop()  # see SuccessEvalCallback._on_training_end
        # The final evaluation is of the model itself, split between this process and the worker
        # (nothing else is left to run): the same episodes, in the same order, in half the time.
        seeds = self._seeds()
        half = (len(seeds) + 1) // 2
        here, there = seeds[:half], seeds[half:]
        if there:
            self.worker.submit("final", self._snapshot(), seeds=there)
        outcomes = episode_outcomes(
            lambda obs: self.model.predict(obs, deterministic=True)[0], self.eval_env, here
        )
        if there:
            [(_, theirs)] = self.worker.results(wait=True)
            outcomes += theirs
        self.worker.close()
        self._record(self.num_timesteps, self.low_level_steps(), *self._split(outcomes),
                     save_best=lambda: atomic_save(self.model, self.best_model_path))

    def _seeds(self) -> list[int]:
        """The evaluation's seeds, then the validation's."""
        return eval_seeds(self.episodes) + validation_seeds(self.validation_episodes)

    def _split(self, outcomes: list) -> tuple[EvalResult, EvalResult | None]:
        """The evaluation and the validation of the outcomes of `_seeds`, in that order."""
        return (summarize(outcomes[:self.episodes]),
                summarize(outcomes[self.episodes:]) if self.validation_episodes else None)

    def _snapshot(self) -> dict[str, torch.Tensor]:
        # On the CPU whatever the device: the worker evaluates there.
        return {k: v.detach().cpu().clone() for k, v in self.model.actor.state_dict().items()}

    def _record_finished(self, *, wait: bool) -> None:
        for (timesteps, low_level_steps), result in self.worker.results(wait=wait):
            _, state = self.in_flight.pop(0)
            evaluation, validation = (result, None) if isinstance(result, EvalResult) else self._split(result)
            save = lambda state=state: save_with_actor(self.model, state, self.best_model_path)  # noqa: E731
            self._record(timesteps, low_level_steps, evaluation, validation, save_best=save)
