"""SB3's SAC and sb3-contrib's TQC with their gradient steps in bf16 autocast, for CPUs with bf16
units, AMX or avx512_bf16 (see `primitives.precision`).

`BF16SAC` is `stable_baselines3.SAC` (`BF16TQC`: `sb3_contrib.TQC`) whose ``train`` (the gradient
steps, forward and backward) runs under ``torch.autocast(dtype=bfloat16)``. Weights, Adam state and
target networks stay fp32, so a saved model is an ordinary SAC (TQC) model. The output layers (the
actor's mean and log-std heads, each critic's last layer) are kept in fp32, so the Q-values,
log-probabilities and losses are fp32 numbers; only the hidden layers' matmuls, where the
arithmetic is, run in bf16. Collection (``predict``) and evaluation stay fp32.
"""

from __future__ import annotations

import types

import torch
from sb3_contrib import TQC
from stable_baselines3 import SAC
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from primitives.precision import autocast, clear_cast_cache_after, output_layer


def _fp32_forward(self: torch.nn.Linear, x: torch.Tensor) -> torch.Tensor:
    return output_layer(_linear, self.bias, x, self.weight)


def _linear(bias: torch.Tensor, x: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    return torch.nn.functional.linear(x, weight, bias)


def keep_output_layers_fp32(model: SAC | TQC) -> None:
    """Make the actor's heads and every critic's (and target critic's) last layer compute in fp32."""
    heads = [model.actor.mu, model.actor.log_std]
    for critic in (model.critic, model.critic_target):
        # SAC's and TQC's critics alike hold q_networks, each a Sequential ending in its head.
        heads += [q_net[-1] for q_net in critic.q_networks]
    for head in heads:
        if not isinstance(head, torch.nn.Linear):
            raise TypeError(f"expected an nn.Linear output layer, got {type(head).__name__}")
        head.forward = types.MethodType(_fp32_forward, head)


def fused_adam_kwargs(enabled: bool, device: torch.device | str) -> dict:
    """The policy kwargs that give SB3's actor and critics Adam's fused kernel, where asked and this
    torch has it for ``device`` (CPU: torch >= 2.4); else none (SB3's default Adam)."""
    if not enabled:
        return {}
    try:
        torch.optim.Adam([torch.zeros(1, device=device, requires_grad=True)], fused=True)
    except (RuntimeError, TypeError, ValueError):
        return {}
    return {"optimizer_kwargs": {"fused": True}}


class BF16Updates(OffPolicyAlgorithm):
    """The bf16 gradient steps of `BF16SAC` and `BF16TQC`; see the module docstring."""

    def _setup_model(self) -> None:
        super()._setup_model()
        keep_output_layers_fp32(self)
        # One train() call steps the critic, then reads it again for the actor loss (and, with
        # several gradient steps, everything again): the cached casts must not outlive a step.
        # The polyak update of the target critics follows the actor's step with no cast between.
        for optimizer in (self.actor.optimizer, self.critic.optimizer, self.ent_coef_optimizer):
            if optimizer is not None:
                clear_cast_cache_after(optimizer)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        with autocast(True, self.device):
            super().train(gradient_steps, batch_size)


class BF16SAC(BF16Updates, SAC):
    """SAC whose gradient steps run in bf16 autocast; see the module docstring."""


class BF16TQC(BF16Updates, TQC):
    """TQC whose gradient steps run in bf16 autocast; see the module docstring."""
