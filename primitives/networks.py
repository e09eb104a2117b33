"""Small MLPs written for low per-call overhead on CPU.

The twin critics are one :class:`EnsembleMLP` (weights stacked on a leading ensemble axis and run
with batched matmuls), and every network can be evaluated with *detached* parameters, so that one
backward pass over the sum of all losses gives each network only its own loss's gradient.
"""

from __future__ import annotations

import math
from itertools import pairwise

import torch
from torch import nn

from primitives.precision import output_layer


def _uniform(shape: tuple[int, ...], bound: float, generator: torch.Generator) -> nn.Parameter:
    return nn.Parameter(torch.empty(shape).uniform_(-bound, bound, generator=generator))


class MLP(nn.Module):
    """``in -> [hidden, ReLU] x layers -> out``, initialised like `torch.nn.Linear`, from ``generator``."""

    def __init__(
        self, in_size: int, out_size: int, hidden_size: int, hidden_layers: int,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        sizes = [in_size] + [hidden_size] * hidden_layers + [out_size]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in pairwise(sizes):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(_uniform((fan_in, fan_out), bound, generator))
            self.biases.append(_uniform((fan_out,), bound, generator))

    def forward(self, x: torch.Tensor, detach: bool = False) -> torch.Tensor:
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            if detach:
                w, b = w.detach(), b.detach()
            if i < last:
                x = torch.relu(torch.addmm(b, x, w))
            else:
                x = output_layer(torch.addmm, b, x, w)
        return x


class EnsembleMLP(nn.Module):
    """``n`` independent MLPs on the same input, run together; output ``(n, batch, out)``."""

    def __init__(
        self, n: int, in_size: int, out_size: int, hidden_size: int, hidden_layers: int,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        sizes = [in_size] + [hidden_size] * hidden_layers + [out_size]
        self.n = n
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in pairwise(sizes):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(_uniform((n, fan_in, fan_out), bound, generator))
            self.biases.append(_uniform((n, 1, fan_out), bound, generator))

    def forward(self, x: torch.Tensor, detach: bool = False) -> torch.Tensor:
        weights, biases = list(self.weights), list(self.biases)
        if detach:
            weights = [w.detach() for w in weights]
            biases = [b.detach() for b in biases]
        # First layer: one (batch, in) x (in, n * hidden) matmul instead of n copies of the input.
        w0 = weights[0]
        h = (x @ w0.permute(1, 0, 2).reshape(w0.shape[1], -1)).view(x.shape[0], self.n, -1)
        h = torch.relu(h.transpose(0, 1) + biases[0])
        last = len(weights) - 1
        for i in range(1, last):
            h = torch.relu(torch.baddbmm(biases[i], h, weights[i]))
        return output_layer(torch.baddbmm, biases[last], h, weights[last])


LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


class TanhGaussianPolicy(nn.Module):
    """SAC's policy: a Gaussian squashed by tanh, actions in (-1, 1)."""

    def __init__(
        self, in_size: int, action_size: int, hidden_size: int, hidden_layers: int,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.action_size = action_size
        self.net = MLP(in_size, 2 * action_size, hidden_size, hidden_layers, generator)

    def mean_log_std(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.net(x).split(self.action_size, dim=-1)
        return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)

    def sample(
        self, x: torch.Tensor, generator: torch.Generator | None = None,
        noise: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterised action and its log-probability (summed over action dims).

        The standard-normal ``noise`` is drawn from ``generator`` unless given (a compiled caller
        passes it in, since generators do not trace).
        """
        mean, log_std = self.mean_log_std(x)
        if noise is None:
            noise = torch.randn(mean.shape, generator=generator).to(mean.device)
        u = mean + log_std.exp() * noise
        # log N(u) - sum log(1 - tanh(u)^2), the latter in softplus form for stability.
        log_prob = (
            -0.5 * noise.square() - log_std - 0.5 * math.log(2 * math.pi)
            - 2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))
        ).sum(-1)
        return torch.tanh(u), log_prob

    def deterministic(self, x: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.mean_log_std(x)[0])
