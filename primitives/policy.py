"""Frozen skill policies: what downstream code (the hierarchy, evaluation) acts with."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import numpy as np
import torch

from primitives.networks import TanhGaussianPolicy

POLICY_FORMAT = "primitives-policy-v1"


class SkillPolicy:
    """A trained primitive pi(a | s, z), deterministic (the tanh of the Gaussian's mean), frozen.

    Call it on one observation ``(obs_size,)`` and one skill ``(skill_dim,)`` to get one action
    ``(action_size,)``, or on batches ``(n, obs_size)`` and ``(n, skill_dim)`` (or one skill for
    the whole batch) to get ``(n, action_size)``. Inputs may be any real dtype; the output is
    float32 in [-1, 1]. Skills were trained on the unit sphere; others are passed through as given.

    Attributes:
        robot, algo, skill_dim, obs_size, action_size, skill_input: how it was trained.
        trained: epochs, env steps, updates, wall time and seed of the training run.
    """

    def __init__(self, state: dict) -> None:
        self.robot: str = state["robot"]
        self.algo: str = state["algo"]
        self.skill_dim: int = int(state["skill_dim"])
        self.obs_size: int = int(state["obs_size"])
        self.action_size: int = int(state["action_size"])
        self.skill_input: str | None = state["skill_input"]
        self.trained: dict = dict(state.get("trained", {}))
        self._net = TanhGaussianPolicy(
            self.obs_size + self.skill_dim, self.action_size, int(state["hidden_size"]),
            int(state["hidden_layers"]), torch.Generator(),
        )
        self._net.load_state_dict(state["policy"])
        self._net.requires_grad_(False)
        self._net.eval()

    def __call__(self, observation: np.ndarray, z: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        skill = np.asarray(z, dtype=np.float32)
        single = obs.ndim == 1
        if obs.shape[-1:] != (self.obs_size,) or obs.ndim > 2:
            raise ValueError(
                f"{self.robot} primitive: observation has shape {obs.shape}, expected "
                f"({self.obs_size},) or (n, {self.obs_size})"
            )
        obs2 = obs.reshape(-1, self.obs_size)
        if skill.shape == (self.skill_dim,):
            skill2 = np.broadcast_to(skill, (obs2.shape[0], self.skill_dim))
        elif skill.shape == (obs2.shape[0], self.skill_dim) and not single:
            skill2 = skill
        else:
            raise ValueError(
                f"{self.robot} primitive: z has shape {skill.shape}, expected ({self.skill_dim},)"
                + ("" if single else f" or ({obs2.shape[0]}, {self.skill_dim})")
            )
        with torch.no_grad():
            x = torch.from_numpy(np.concatenate((obs2, skill2), axis=1))
            action = self._net.deterministic(x).numpy()
        return action[0] if single else action

    def __repr__(self) -> str:
        return (f"SkillPolicy(robot={self.robot!r}, algo={self.algo!r}, skill_dim={self.skill_dim}, "
                f"obs_size={self.obs_size}, action_size={self.action_size})")


def shipped_weights(robot: str) -> Path:
    """Path of the primitive shipped for ``robot`` inside the package."""
    return Path(str(resources.files("primitives") / "weights" / f"{robot}.pt"))


def load(robot_or_path: str | os.PathLike) -> SkillPolicy:
    """The shipped primitive of a robot (``load("ant")``), or one from a ``policy.pt`` path.

    Raises:
        ValueError: no primitive is shipped for that name, or the file is missing, corrupt or not
            a policy file (:class:`primitives.train.CheckpointError`).
    """
    from primitives.train import CheckpointError, _load

    text = os.fspath(robot_or_path)
    looks_like_path = text.endswith(".pt") or os.sep in text
    if not looks_like_path:
        path = shipped_weights(text)
        if not path.is_file():
            shipped = sorted(p.stem for p in path.parent.glob("*.pt"))
            raise ValueError(f"no primitive shipped for {text!r}; shipped: {shipped}, or pass a path")
    else:
        path = Path(text)
    state = _load(path)
    if not isinstance(state, dict) or state.get("format") != POLICY_FORMAT:
        raise CheckpointError(f"{path}: not a {POLICY_FORMAT} file (a training checkpoint? "
                              "use its sibling policy.pt)")
    return SkillPolicy(state)
