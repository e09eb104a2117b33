"""What every trainer in `baselines` shares: seeded evaluation, learning-curve files, videos.

Evaluation is deterministic and on a fixed set of episode seeds, so that two methods (or two
checkpoints) are compared on the same goal layouts. Every evaluation env runs its task with
termination off (`eval_task_kwargs`; the goal-conditioned and skill envs do by default), so that
one episode gives both figures, side by side as ManiSkill reports them:

* **success once** (``success_rate``): the task's success condition held at the end of some step
  (for the hierarchy, of some skill interval). Up to its first success an episode runs the same
  steps as with the task's default termination, so this is the success of that default;
* **success at the end** (``final_success_rate``): it holds at the episode's last step, with
  termination off: a policy that passes through the goal, or leaves it, does not count.

The fraction in which it held at any *low-level* step, inside a skill interval too, is reported
as well (``any_step_success_rate``); for flat methods, whose steps are the task's, it is the
success once.

**The best model.** Beside each evaluation, a run evaluates the same policy on *validation* seeds
(`validation_seeds`: disjoint from the evaluation's and, for any run seed below
`VALIDATION_SEED_BASE - 10**6`, from the training episodes' too) and keeps ``best_model.zip``: the
policy of the evaluation with the best validation figures (`validation_key`; the earliest on a tie),
as SB3's ``EvalCallback`` keeps its ``best_model.zip``. The validation figures choose the model and
are never reported as results: the summary reports the last and the best model on the evaluation
seeds (`best_row`).
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from baselines.run.files import atomic_path

#: Episode seeds of evaluation: far from the training seeds (which count up from the run's seed).
EVAL_SEED_BASE = 1_000_000


@dataclass(frozen=True)
class EvalResult:
    """Success statistics of one evaluation."""

    success_rate: float
    """success once: fraction of episodes in which the goal was reached at some step, in [0, 1]"""
    final_success_rate: float
    """success at the end: fraction of episodes that ended in a successful state (the task's
    termination off, `eval_task_kwargs`), in [0, 1]"""
    any_step_success_rate: float
    """fraction of episodes in which the goal was reached at some low-level task step, in [0, 1]"""
    mean_return: float
    """mean undiscounted return (sparse: steps spent in success)"""
    mean_cooperation: float | None
    """mean over episodes of the smaller robot's contact share, where the task reports one"""
    episodes: int
    """number of evaluated episodes"""
    cooperative_success_rate: float | None = None
    """fraction of episodes that reached the goal with every robot's contact share at least
    `COOPERATIVE_SHARE` at the first success, where the task reports shares (else None)"""


#: Smallest contact share of every robot for a success to count as cooperative: below it, one
#: robot did (almost) all the pushing.
COOPERATIVE_SHARE = 0.2


def eval_task_kwargs(task_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The task arguments of an evaluation env: ``task_kwargs`` with termination off, so that an
    episode gives the success once and the success at the end (see the module docstring)."""
    return {**(task_kwargs or {}), "terminate_on_success": False}


def eval_seeds(episodes: int) -> list[int]:
    """The fixed episode seeds of an evaluation with ``episodes`` episodes."""
    return [EVAL_SEED_BASE + i for i in range(episodes)]


#: Episode seeds of validation (`validation_seeds`): after the evaluation's, which stay below it
#: for any evaluation of up to a million episodes.
VALIDATION_SEED_BASE = 2_000_000

#: The file of the best model on validation, beside ``model.zip`` (the last) in the run folder.
BEST_MODEL_FILE = "best_model.zip"


def validation_seeds(episodes: int) -> list[int]:
    """The fixed episode seeds of a validation with ``episodes`` episodes: they choose the best
    model, and no evaluation seed is among them."""
    return [VALIDATION_SEED_BASE + i for i in range(episodes)]


#: The curve columns of a validation, from `EvalResult`'s fields of the same names.
VALIDATION_COLUMNS = {"validation_success_rate": "success_rate",
                      "validation_final_success_rate": "final_success_rate"}


def validation_key(row: dict[str, Any]) -> tuple[float, float] | None:
    """What ranks an evaluation's policy for the best model: its validation success once, then at
    the end (None for a row without a validation)."""
    if row.get("validation_success_rate") in (None, ""):
        return None
    return float(row["validation_success_rate"]), float(row["validation_final_success_rate"])


def best_row(rows: Sequence[dict[str, Any]]) -> dict[str, Any] | None:
    """The curve row of the best model: the best `validation_key`, the earliest of equals (None
    where no row has a validation)."""
    best, best_key = None, None
    for row in rows:
        key = validation_key(row)
        if key is not None and (best_key is None or key > best_key):
            best, best_key = row, key
    return best


def is_new_best(rows: Sequence[dict[str, Any]]) -> bool:
    """Whether the last of ``rows`` is the best model so far (`best_row`)."""
    return bool(rows) and best_row(rows) is rows[-1]


def evaluation_figures(row: dict[str, Any]) -> dict[str, Any]:
    """A curve row without its validation columns: what a summary reports of a model."""
    return {key: value for key, value in row.items() if key not in VALIDATION_COLUMNS}


def final_and_best(rows: Sequence[dict[str, Any]], *, best_model: str = BEST_MODEL_FILE) -> dict[str, Any]:
    """A summary's figures of the last model (``final_eval``) and, where the run validated, of the
    best one (``best_eval``, with the ``timesteps`` it was taken at, and its file), both on the
    evaluation seeds."""
    summary: dict[str, Any] = {"final_eval": evaluation_figures(rows[-1])}
    best = best_row(rows)
    if best is not None:
        summary.update(best_eval=evaluation_figures(best), best_model=best_model)
    return summary


def best_model_line(summary: dict[str, Any]) -> str:
    """The best model's part of a trainer's closing line ("" where the run kept none)."""
    best = summary.get("best_eval")
    if best is None:
        return ""
    return (f"best on validation at {best['low_level_steps']} low-level steps: {best['success_rate']:.2f} "
            f"(at episode end {best['final_success_rate']:.2f}) in {summary['best_model']}; ")


def save_with_actor(model: BaseAlgorithm, actor_state: dict[str, Any], path: Path) -> None:
    """`atomic_save` of ``model`` with its actor's weights set to ``actor_state`` for the file
    only (the model's own come back after): the best model of an evaluation that ran in another
    process on a snapshot, while the model trained on. Its critics and optimizers are of the time
    it is written: it is for evaluating and playing, not for resuming."""
    current = {key: value.detach().clone() for key, value in model.actor.state_dict().items()}
    model.actor.load_state_dict(actor_state)
    try:
        atomic_save(model, path)
    finally:
        model.actor.load_state_dict(current)


def evaluate(
    predict: Callable[[Any], np.ndarray], env, *, episodes: int,
    on_step: Callable[[int, dict], None] | None = None,
) -> EvalResult:
    """Run ``episodes`` episodes with ``predict(observation) -> action`` on the fixed seeds.

    ``on_step(seed, info)``, if given, is called after every env step with the episode's seed and
    the step's info (to render a frame, or to gather per-episode diagnostics).
    """
    return summarize(episode_outcomes(predict, env, eval_seeds(episodes), on_step=on_step))


@dataclass(frozen=True)
class EpisodeOutcome:
    """What `summarize` needs of one evaluation episode."""

    reached: bool
    reached_low_level: bool
    final: bool
    total_return: float
    share: float | None
    """the smaller contact share at the episode's end, where the task reports shares"""
    cooperative: bool
    """reached, with every robot's share at least `COOPERATIVE_SHARE` at the first success"""


def episode_outcomes(
    predict: Callable[[Any], np.ndarray], env, seeds: Sequence[int], *,
    on_step: Callable[[int, dict], None] | None = None,
) -> list[EpisodeOutcome]:
    """One deterministic episode per seed of ``seeds`` (see `evaluate`), in order."""
    outcomes = []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        done, total, ever, ever_low_level, info = False, 0.0, False, False, {}
        share_at_success = None
        while not done:
            observation, reward, terminated, truncated, info = env.step(predict(observation))
            total += float(reward)
            if not ever and info.get("is_success", False):
                share_at_success = _cooperation_share(info)
            ever |= bool(info.get("is_success", False))
            ever_low_level |= bool(info.get("success_during_interval", info.get("is_success", False)))
            done = terminated or truncated
            if on_step is not None:
                on_step(seed, info)
        outcomes.append(EpisodeOutcome(
            reached=ever, reached_low_level=ever_low_level, final=bool(info.get("is_success", False)),
            total_return=total, share=_cooperation_share(info),
            cooperative=share_at_success is not None and share_at_success >= COOPERATIVE_SHARE,
        ))
    return outcomes


def summarize(outcomes: Sequence[EpisodeOutcome]) -> EvalResult:
    """The `EvalResult` of these episodes (in the order given: the same order, the same floats)."""
    shared = [outcome for outcome in outcomes if outcome.share is not None]
    return EvalResult(
        success_rate=float(np.mean([o.reached for o in outcomes])),
        final_success_rate=float(np.mean([o.final for o in outcomes])),
        any_step_success_rate=float(np.mean([o.reached_low_level for o in outcomes])),
        mean_return=float(np.mean([o.total_return for o in outcomes])),
        mean_cooperation=float(np.mean([o.share for o in shared])) if shared else None,
        episodes=len(outcomes),
        cooperative_success_rate=float(np.mean([o.cooperative for o in shared])) if shared else None,
    )


class StackedAgentsEnv:
    """A PettingZoo ``ParallelEnv`` seen as one env by a parameter-shared policy, for `evaluate`.

    The observation is the agents' observations stacked, ``(n_agents, obs_size)`` (one batch for
    SB3's ``predict``); the action is ``(n_agents, action_size)``, row ``i`` for
    ``possible_agents[i]``. Reward and info are the first agent's (the coopskill tasks share reward
    and success across the team); ``terminated``/``truncated`` say how the episode ended.

    Args:
        env: the parallel env; all its agents must be present until the episode ends.
    """

    def __init__(self, env) -> None:
        self.env = env
        self.agents = list(env.possible_agents)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        observations, infos = self.env.reset(seed=seed, options=options)
        return self._stack(observations), infos[self.agents[0]]

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        actions = np.asarray(actions)
        if actions.ndim < 1 or actions.shape[0] != len(self.agents):
            raise ValueError(
                f"actions must have one row per agent {self.agents}, got shape {actions.shape}"
            )
        observations, rewards, terminations, _, infos = self.env.step(dict(zip(self.agents, actions)))
        first = self.agents[0]
        terminated = all(terminations.values())
        truncated = not self.env.agents and not terminated
        return self._stack(observations), float(rewards[first]), terminated, truncated, infos[first]

    def render(self):
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def _stack(self, observations: dict[str, np.ndarray]) -> np.ndarray:
        return np.stack([observations[agent] for agent in self.agents])


def _cooperation_share(info: dict) -> float | None:
    task_info = info.get("task_info", info)
    shares = task_info.get("contact_impulse_shares") if isinstance(task_info, dict) else None
    if shares is None:
        return None
    return float(np.min(shares))


def gradient_steps(model: BaseAlgorithm) -> int:
    """Optimizer steps an SB3 model has made (its PPO counts epochs in ``_n_updates``, not
    minibatches), for the run summaries."""
    if isinstance(model, PPO):
        return model._n_updates * -(-model.n_steps * model.n_envs // model.batch_size)
    return model._n_updates


class SuccessEvalCallback(BaseCallback):
    """Evaluate every ``eval_freq`` env steps; log ``eval/success_rate``, keep a curve and the best
    model on validation.

    Args:
        eval_env: the env to evaluate on (separate from the training env).
        eval_freq: training env steps (the trainer's own steps) between evaluations.
        episodes: evaluation episodes (fixed seeds, deterministic actions).
        steps_per_env_step: low-level env steps per trainer step, to plot against env steps.
        curve_path: CSV file written (atomically) after each evaluation.
        validation_episodes: validation episodes beside each evaluation (`validation_seeds`); 0:
            none, and no best model.
        best_model_path: where the best model on validation is written (atomically) each time it
            changes (default: `BEST_MODEL_FILE` beside ``curve_path``).
    """

    def __init__(self, eval_env, *, eval_freq: int, episodes: int, steps_per_env_step: Callable[[], int],
                 curve_path: Path, validation_episodes: int = 0, best_model_path: Path | None = None,
                 verbose: int = 0) -> None:
        super().__init__(verbose)
        self.eval_env, self.eval_freq, self.episodes = eval_env, eval_freq, episodes
        self.validation_episodes = validation_episodes
        self.low_level_steps = steps_per_env_step
        self.curve_path = Path(curve_path)
        self.best_model_path = Path(best_model_path or self.curve_path.parent / BEST_MODEL_FILE)
        self.rows: list[dict[str, Any]] = []

    def _on_training_start(self) -> None:
        if not self.rows:  # a resumed run has its curve so far, its start included
            self._evaluate()

    def _on_step(self) -> bool:
        # The last step's evaluation would see the policy one update before the saved one (SB3
        # trains once more after the last step's callback): the final evaluation takes its place.
        if self.n_calls % self.eval_freq == 0 and self.num_timesteps < self.model._total_timesteps:
            self._evaluate()
        return True

    def _on_training_end(self) -> None:
        if self.rows and self.rows[-1]["timesteps"] == self.num_timesteps:
            self.rows.pop()  # a run resumed from a checkpoint of its very last step
        self._evaluate()

    def _evaluate(self) -> None:
        predict = lambda obs: self.model.predict(obs, deterministic=True)[0]  # noqa: E731
        result = evaluate(predict, self.eval_env, episodes=self.episodes)
        seeds = validation_seeds(self.validation_episodes)
        validation = summarize(episode_outcomes(predict, self.eval_env, seeds)) if seeds else None
        self._record(self.num_timesteps, self.low_level_steps(), result, validation,
                     save_best=lambda: atomic_save(self.model, self.best_model_path))

    def _record(self, timesteps: int, low_level_steps: int, result: EvalResult,
                validation: EvalResult | None = None, save_best: Callable[[], None] | None = None) -> None:
        """Add the evaluation of the policy as it was at ``timesteps`` to the curve and the logs;
        with its ``validation``, ``save_best()`` writes that policy where it is the best so far."""
        row = {
            "timesteps": timesteps,
            "low_level_steps": low_level_steps,
            "success_rate": result.success_rate,
            "final_success_rate": result.final_success_rate,
            "any_step_success_rate": result.any_step_success_rate,
            "mean_return": result.mean_return,
            "mean_cooperation": result.mean_cooperation,
            "cooperative_success_rate": result.cooperative_success_rate,
        }
        if validation is not None:
            row.update({column: getattr(validation, field) for column, field in VALIDATION_COLUMNS.items()})
        self.rows.append(row)
        if validation is not None and save_best is not None and is_new_best(self.rows):
            save_best()
        self.logger.record("eval/success_rate", result.success_rate)
        self.logger.record("eval/final_success_rate", result.final_success_rate)
        self.logger.record("eval/any_step_success_rate", result.any_step_success_rate)
        self.logger.record("eval/mean_return", result.mean_return)
        self.logger.record("eval/low_level_steps", row["low_level_steps"])
        if result.mean_cooperation is not None:
            self.logger.record("eval/min_contact_share", result.mean_cooperation)
            self.logger.record("eval/cooperative_success_rate", result.cooperative_success_rate)
        if validation is not None:
            self.logger.record("validation/success_rate", validation.success_rate)
        self.logger.dump(timesteps)
        write_curve(self.curve_path, self.rows)


def write_curve(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write the learning curve as CSV, atomically (a temp file, then rename)."""
    with atomic_path(path) as temp, open(temp, "w", newline="") as f:
        # Every row's columns, in order of appearance: a run resumed from a checkpoint written
        # before a column existed has earlier rows without it (left blank).
        writer = csv.DictWriter(f, fieldnames=list(dict.fromkeys(key for row in rows for key in row)))
        writer.writeheader()
        writer.writerows(rows)


def plot_curve(curve_csv: Path, png: Path, *, title: str) -> None:
    """Success rate against low-level env steps (the layout of the seed paper's Fig. 5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(curve_csv) as f:
        rows = list(csv.DictReader(f))
    steps = [int(r["low_level_steps"]) for r in rows]
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=100)
    ax.plot(steps, [float(r["success_rate"]) for r in rows], marker="o", label="reached")
    ax.plot(steps, [float(r["final_success_rate"]) for r in rows], marker=".", ls="--",
            label="at episode end")
    if "any_step_success_rate" in rows[0]:
        ax.plot(steps, [float(r["any_step_success_rate"]) for r in rows], marker=".", ls=":",
                label="at any low-level step")
    ax.set_xlabel("low-level env steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    with atomic_path(png) as temp:
        fig.savefig(temp, format="png")
    plt.close(fig)


def atomic_save(model, path: Path) -> None:
    """`model.save` to a temp file in the same folder, then rename, so a crash never leaves half a file."""
    with atomic_path(path) as temp, open(temp, "wb") as f:
        model.save(f)  # a file object: given a path, SB3 would append ".zip" to the temp name


def write_video(frames: Sequence[np.ndarray], path: Path, *, fps: int) -> None:
    """Write RGB frames as a video (mp4 via imageio-ffmpeg, or GIF by extension)."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, list(frames), duration=1.0 / fps)
    else:
        imageio.mimsave(path, list(frames), fps=fps, macro_block_size=1)
