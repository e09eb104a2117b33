"""`coopskill_envs.play` with Stable-Baselines3 models as policies.

    python -m baselines.play --task two_ant_bar_push_v2 --model MODEL.zip --video out.mp4
    python -m baselines.play --task two_ant_reach_v0 \\
        --model runs/flat_marl/two_ant_reach_v0_s0/model.zip --video trained.mp4 --episodes 3

Every flag is `coopskill_envs.play`'s; ``--model`` is the path of an SB3 model (PPO or
SAC) whose observation and action spaces are one agent's, used for every agent (a
parameter-shared policy, what ``baselines.flat_marl`` saves in
``runs/flat_marl/<task>_s<seed>/model.zip``). The env layer reads no policy file itself:
this module hands it :func:`shared_sb3_policy` as the loader of ``.zip`` files.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.run import describe_load_error
from coopskill_envs import play
from coopskill_envs.core.cli import run_main
from coopskill_envs.core.errors import PolicyError


def load_sb3_model(path: Path):
    """A PPO or SAC model saved by Stable-Baselines3 (the algorithm is read from the file)."""
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.sac.policies import SACPolicy

    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"no saved model at {path}")
    try:
        data, _, _ = load_from_zip_file(path, device="cpu", print_system_info=False)
        algorithm = SAC if issubclass(data["policy_class"], SACPolicy) else PPO
        return algorithm.load(path, device="cpu")
    except Exception as error:  # SB3 raises zipfile/pickle/key errors of many kinds for a bad file
        raise PolicyError(
            f"{path} is not a readable SB3 PPO or SAC model ({describe_load_error(error)})"
        ) from error


def shared_sb3_policy(path: Path, env, *, seed: int) -> play.Policy:
    """The SB3 model at ``path`` acting for every agent of ``env`` (deterministic actions; the
    seed is unused); a `PolicyError` if its spaces are not one agent's."""
    model = load_sb3_model(path)
    agents = list(env.possible_agents)
    expected = (env.observation_space(agents[0]).shape, env.action_space(agents[0]).shape)
    given = (model.observation_space.shape, model.action_space.shape)
    if given != expected:
        raise PolicyError(
            f"{path}: the model's observation and action shapes are {given}, expected one agent's "
            f"{expected} of {env.metadata['name']}"
        )

    def shared(observations: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        actions, _ = model.predict(np.stack([observations[a] for a in agents]), deterministic=True)
        return dict(zip(agents, actions))

    return shared


#: The policy files this command reads, by suffix.
LOADERS = {".zip": shared_sb3_policy}


def main(argv: Sequence[str] | None = None) -> None:
    play.main(argv, loaders=LOADERS, description=f"{__doc__}\n{play.__doc__}",
              prog="python -m baselines.play")


if __name__ == "__main__":
    run_main(main)
