"""Frozen skill policies: what downstream code (the hierarchy, evaluation) acts with."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch

from coopskill_envs.core.fast_paths import fast_path_of
from coopskill_envs.core.robot_spec import FRAMES, WORLD_FRAME
from coopskill_envs.robots.object_features import OBJECT_OBSERVATION, PROPRIOCEPTION
from primitives import checkpoint
from primitives.checkpoint import POLICY_FORMAT, CheckpointError
from primitives.networks import MLP, TanhGaussianPolicy
from primitives.skill_space import SKILL_SPACES, SPHERE_SKILLS

__all__ = ["POLICY_FORMAT", "CheckpointError", "SkillPolicy", "load", "shipped_weights"]


class SkillPolicy:
    """A trained primitive pi(a | s, z), deterministic (the tanh of the Gaussian's mean), frozen.

    Call it on one observation ``(obs_size,)`` and one skill ``(skill_dim,)`` to get one action
    ``(action_size,)``, or on batches ``(n, obs_size)`` and ``(n, skill_dim)`` (or one skill for
    the whole batch) to get ``(n, action_size)``. Inputs may be any real dtype; the output is
    float32 in [-1, 1]. Skills were trained on the unit sphere or in the unit ball (``skill_space``);
    others are passed through as given.

    Args:
        state: the content of a policy file (:func:`primitives.checkpoint.load`).
        source: the file it came from, named in errors.

    Attributes:
        robot, algo, skill_dim, obs_size, action_size, skill_input: how it was trained.
        observation: what its observation holds, ``"proprioception"`` or
            ``"proprioception+object"`` (then ``obs_size`` counts the object's features, see
            `coopskill_envs.robots.object_features`).
        frame: the frame of that observation, ``"world"`` or ``"start_heading"`` (seen from the
            robot's heading at the skill's start: `coopskill_envs.core.robot.Robot.to_heading_frame`;
            the hierarchy turns the task's observations so).
        skill_space: where its skills were trained, ``"sphere"`` (unit vectors: METRA, DIAYN) or
            ``"ball"`` (length <= 1, the speed: ``metra_speed``), `primitives.skill_space`.
        trained: epochs, env steps, updates, wall time and seed of the training run.
        has_phi: whether the file holds the objective's phi (files of the ball do), read by
            :meth:`phi`.
    """

    #: The largest magnitude of an output component (a tanh): the skill hierarchy checks it once
    #: against the action spaces instead of checking every action.
    action_bound = 1.0

    def __init__(self, state: dict, *, source: str | os.PathLike | None = None) -> None:
        self.robot: str = state["robot"]
        self.algo: str = state["algo"]
        self.skill_dim: int = int(state["skill_dim"])
        self.obs_size: int = int(state["obs_size"])
        self.action_size: int = int(state["action_size"])
        self.skill_input: str | None = state["skill_input"]
        # Files written before object-aware primitives existed see the proprioception only.
        self.observation: str = state.get("observation", PROPRIOCEPTION)
        # ... and in the world frame.
        self.frame: str = state.get("frame", WORLD_FRAME)
        if self.frame not in FRAMES:
            raise CheckpointError(f"{source}: frame must be one of {FRAMES}, got {self.frame!r}")
        # ... and with unit skills.
        self.skill_space: str = state.get("skill_space", SPHERE_SKILLS)
        if self.skill_space not in SKILL_SPACES:
            raise CheckpointError(f"{source}: skill_space must be one of {SKILL_SPACES}, got "
                                  f"{self.skill_space!r}")
        self.trained: dict = dict(state.get("trained", {}))
        self._net = TanhGaussianPolicy(
            self.obs_size + self.skill_dim, self.action_size, int(state["hidden_size"]),
            int(state["hidden_layers"]), torch.Generator(),
        )
        checkpoint.load_module_state(self._net, state["policy"], path=source, what="policy")
        self._net.requires_grad_(False)
        self._net.eval()
        self._phi: MLP | None = None
        if "phi" in state:
            self._phi = MLP(int(state["phi_input_size"]), self.skill_dim, int(state["phi_hidden_size"]),
                            int(state["hidden_layers"]), torch.Generator())
            checkpoint.load_module_state(self._phi, state["phi"], path=source, what="phi")
            self._phi.requires_grad_(False)
        # The frozen layers as plain tensors, for `act` (no module calls on the way).
        layers = list(zip(self._net.net.weights, self._net.net.biases))
        self._hidden_layers, self._output_layer = layers[:-1], layers[-1]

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
        action = self.act(obs2, skill2)
        return action[0] if single else action

    def _plain_act(self, observations: np.ndarray, skills: np.ndarray) -> np.ndarray:
        """The definition of `act`: the policy network's deterministic action."""
        with torch.no_grad():
            x = torch.from_numpy(np.concatenate((observations, skills), axis=1, dtype=np.float32))
            return self._net.deterministic(x).numpy()

    @fast_path_of("_plain_act")
    def act(self, observations: np.ndarray, skills: np.ndarray) -> np.ndarray:
        """The actions, ``(n, action_size)`` float32, for ``observations`` ``(n, obs_size)`` and
        ``skills`` ``(n, skill_dim)``, unchecked (what a caller that checked the shapes once calls
        at every step, as the skill hierarchy does); ``__call__`` checks, then calls this.

        The network's ops on its frozen tensors, without the modules' calls: the same ops in the
        same order as `_plain_act`, so the same bits (`tests/test_fast_paths.py`).
        """
        with torch.no_grad():
            x = torch.from_numpy(np.concatenate((observations, skills), axis=1, dtype=np.float32))
            for weight, bias in self._hidden_layers:
                x = torch.relu(torch.addmm(bias, x, weight))
            weight, bias = self._output_layer
            return torch.tanh(torch.addmm(bias, x, weight)[:, : self.action_size]).numpy()

    @property
    def has_phi(self) -> bool:
        return self._phi is not None

    def phi(self, skill_inputs: np.ndarray) -> np.ndarray:
        """phi(s_in), ``(n, skill_dim)`` float32, of skill inputs ``(n, phi input size)``: where the
        skills were trained to move (a ball primitive's skill z asks for phi(s') - phi(s) = z)."""
        if self._phi is None:
            raise ValueError(f"{self.robot} primitive ({self.algo}): its file holds no phi (only "
                             "files of the ball's objectives, such as metra_speed, do)")
        with torch.no_grad():
            return self._phi(torch.as_tensor(np.asarray(skill_inputs, dtype=np.float32))).numpy()

    @property
    def observes_object(self) -> bool:
        """Whether its observation holds the object's features after the proprioception."""
        return self.observation == OBJECT_OBSERVATION

    def __repr__(self) -> str:
        return (f"SkillPolicy(robot={self.robot!r}, algo={self.algo!r}, skill_dim={self.skill_dim}, "
                f"obs_size={self.obs_size}, action_size={self.action_size})")


def shipped_weights(robot: str) -> Path:
    """Path of the primitive shipped for ``robot`` inside the package."""
    return checkpoint.shipped_weights_dir() / f"{robot}.pt"


def load(robot_or_path: str | os.PathLike) -> SkillPolicy:
    """The shipped primitive of a robot (``load("ant")``), or one from a ``policy.pt`` path.

    A shipped file is checked against the sha256 in ``primitives/weights/SHA256SUMS``; every file
    against the checksum of its tensors written with it.

    Raises:
        ValueError: no primitive is shipped for that name, or the file is missing, corrupt, not a
            policy file or of the wrong shapes (:class:`primitives.checkpoint.CheckpointError`).
    """
    text = os.fspath(robot_or_path)
    looks_like_path = text.endswith(".pt") or os.sep in text
    if not looks_like_path:
        path = shipped_weights(text)
        if not path.is_file():
            shipped = sorted(p.stem for p in path.parent.glob("*.pt"))
            raise ValueError(f"no primitive shipped for {text!r}; shipped: {shipped}, or pass a path")
    else:
        path = Path(text)
    return SkillPolicy(checkpoint.load(path, POLICY_FORMAT), source=path)
