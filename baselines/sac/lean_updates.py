"""SB3's SAC and sb3-contrib's TQC gradient steps, the same arithmetic with less work.

In both ``train`` methods the actor's loss reads the critics (``critic(obs, actor's action)``)
after the critics' own optimiser step, and its ``backward`` then computes gradients for the
critics' weights too, which nothing uses: the critics' optimiser clears them before its next
step. `LeanActorStep` freezes the critics' parameters from their optimiser step until the actor's
step, so that backward pass computes only the gradient that reaches the actor through the
critics' input. The actor's gradient is the same computation, so training is the same bit for
bit (tests/test_speed.py checks the weights after a run of steps against SB3's own class).
"""

from __future__ import annotations

from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm


class LeanActorStep(OffPolicyAlgorithm):
    """SAC/TQC whose actor step computes no gradient of the critics' weights; see the module docstring."""

    def _setup_model(self) -> None:
        super()._setup_model()
        critic = self.critic
        self.critic.optimizer.register_step_post_hook(lambda *_: critic.requires_grad_(False))
        self.actor.optimizer.register_step_post_hook(lambda *_: critic.requires_grad_(True))
