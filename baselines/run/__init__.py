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


#: Modules that moved into the folders, former name -> current. The former names do not import
#: (nothing maps them to the modules they became). A checkpoint or model saved before the move
#: names its classes by the former module (pickle and SB3's saved data store classes by
#: reference: the HER buffer's class, a config's), so it no longer loads: the loaders say so
#: with `moved_module_error`, which names the current module.
MOVED_MODULES = {
    "baselines.evaluation": "baselines.run.evaluation", "baselines.eval_worker": "baselines.run.eval_worker",
    "baselines.progress": "baselines.run.progress", "baselines.method": "baselines.run.method",
    "baselines.goal_env": "baselines.envs.goal_env", "baselines.hierarchy": "baselines.envs.hierarchy",
    "baselines.vector_sb3": "baselines.envs.vector_sb3",
    "baselines.env_process": "baselines.envs.env_process",
    "baselines.sac_her": "baselines.sac.sac_her", "baselines.fused_sac": "baselines.sac.fused_sac",
    "baselines.her": "baselines.sac.her", "baselines.lean_updates": "baselines.sac.lean_updates",
    "baselines.precision": "baselines.sac.precision", "baselines.torchrl_ppo": "baselines.ppo.torchrl_ppo",
}


def moved_module_error(name: str) -> ModuleNotFoundError:
    """The error for the former module ``name`` (a key of `MOVED_MODULES`), naming its current one."""
    return ModuleNotFoundError(
        f"{name} moved to {MOVED_MODULES[name]}; a file saved before the move names its classes by "
        f"{name} and loads only with the version that wrote it", name=name)


def describe_load_error(error: BaseException) -> str:
    """Why a saved file did not load: ``str(error)``, or for a former module of `MOVED_MODULES`
    that the file names, the message of `moved_module_error`."""
    if isinstance(error, ModuleNotFoundError) and error.name in MOVED_MODULES:
        return str(moved_module_error(error.name))
    return str(error)


def __getattr__(name: str):
    if name in FORMER_NAMES:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{FORMER_NAMES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
