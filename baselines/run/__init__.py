"""The run layer of the baselines: what every trainer shares below its algorithm.

* :mod:`baselines.run.files`: a run's folder, the files it writes (atomically), its summary.
* :mod:`baselines.run.episodes`: the training episode in progress, recorded for resuming.
* :mod:`baselines.run.checkpoints`: ``checkpoint.zip``, written, read, restored; ``--resume``.
* :mod:`baselines.run.evaluation`: the fixed evaluation seeds, success once and at the end.
* :mod:`baselines.run.eval_worker`: evaluation in a second process while training goes on.
* :mod:`baselines.run.progress`: progress lines in the log file.
* :mod:`baselines.run.options`: `RunOptions`, the settings every trainer's config extends.

Nothing here knows a task, a skill or an algorithm's update: the envs that wrap the tasks
(:mod:`baselines.envs`), the SAC parts (:mod:`baselines.sac`), the PPO trainer
(:mod:`baselines.ppo`) and the methods on top (``python -m baselines.<method>``) import it.
"""

#: Names of the former module ``baselines.run``, by the module of this package that holds each
#: now: a checkpoint written before the split pickled its episode record as
#: ``baselines.run.EpisodeRecord``, which must still load.
FORMER_NAMES = {"EpisodeRecord": "episodes", "RunError": "files", "Checkpoint": "checkpoints"}


def __getattr__(name: str):
    if name in FORMER_NAMES:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{FORMER_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
