"""The objective terms of METRA and DIAYN, one small pure function each.

Notation: ``dphi = phi(s') - phi(s)`` of shape ``(batch, D)``; ``z`` the skills ``(batch, D)``,
unit vectors drawn uniformly on the sphere S^(D-1) (`sample_skills`), or, for the speed objective,
vectors in the unit ball (`sample_ball_skills`).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from scipy import special


def metra_reward(dphi: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
    """METRA's temporal-distance reward (phi(s') - phi(s))^T z, per transition."""
    return (dphi * z).sum(-1)


def dphi_energy(dphi: torch.Tensor) -> torch.Tensor:
    """1/2 ||phi(s') - phi(s)||^2 per transition: what moving in phi's space costs in the speed
    objective's reward, so that moving faster than z asks no longer pays."""
    return 0.5 * dphi.square().sum(-1)


def speed_matching_reward(dphi: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
    """(phi(s') - phi(s))^T z - 1/2 ||phi(s') - phi(s)||^2 = -1/2 ||dphi - z||^2 + 1/2 ||z||^2, per
    transition: largest (1/2 ||z||^2) exactly where dphi = z, so the length of z sets the speed and
    z = 0 asks to hold still (the norm matching of Atanassov et al., 2024). Written as METRA's
    reward minus `dphi_energy` rather than as the squared error: the same value, and its terms
    are the ones logged."""
    return metra_reward(dphi, z) - dphi_energy(dphi)


def temporal_distance_penalty(dphi: torch.Tensor, slack: float) -> torch.Tensor:
    """min(1 - ||phi(s') - phi(s)||^2, epsilon): >= 0 where the 1-Lipschitz constraint holds.

    The slack epsilon caps the reward for being far inside the constraint, so that the dual term
    only pushes while a transition is close to violating it (METRA, Eq. 4 and Algorithm 1).
    """
    return torch.clamp(1.0 - dphi.square().sum(-1), max=slack)


def phi_loss(reward: torch.Tensor, penalty: torch.Tensor, dual_lambda: torch.Tensor) -> torch.Tensor:
    """phi maximises E[reward + lambda * penalty] (lambda held fixed)."""
    return -(reward + dual_lambda.detach() * penalty).mean()


def dual_lambda_loss(log_lambda: torch.Tensor, penalty: torch.Tensor) -> torch.Tensor:
    """Gradient descent on this raises lambda while the constraint is violated (penalty < 0)."""
    return log_lambda * penalty.detach().mean()


def log_sphere_area(dim: int) -> float:
    """log of the area of S^(dim-1), so that log p(z) = -log_sphere_area for uniform skills."""
    return math.log(2.0) + 0.5 * dim * math.log(math.pi) - math.lgamma(0.5 * dim)


def vmf_log_normalizer(dim: int, kappa: float) -> float:
    """log C_D(kappa) of the von Mises-Fisher density C_D(kappa) exp(kappa mu^T z) on S^(D-1)."""
    order = 0.5 * dim - 1.0
    # ive is the exponentially scaled Bessel function: log I_v(k) = log ive(v, k) + k.
    log_bessel = math.log(special.ive(order, kappa)) + kappa
    return order * math.log(kappa) - 0.5 * dim * math.log(2.0 * math.pi) - log_bessel


def vmf_log_prob(mean_direction: torch.Tensor, z: torch.Tensor, kappa: float) -> torch.Tensor:
    """log q(z | s') for the discriminator q = vMF(mu(s'), kappa); ``mean_direction`` unnormalised."""
    mu = torch.nn.functional.normalize(mean_direction, dim=-1)
    return kappa * (mu * z).sum(-1) + vmf_log_normalizer(z.shape[-1], kappa)


def diayn_reward(log_q: torch.Tensor, dim: int) -> torch.Tensor:
    """DIAYN's log q(z|s') - log p(z) with p uniform on the sphere."""
    return log_q + log_sphere_area(dim)


def sample_skills(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    """``n`` skills uniform on S^(dim-1) (normalised Gaussians), float32."""
    z = rng.standard_normal((n, dim))
    return (z / np.linalg.norm(z, axis=1, keepdims=True)).astype(np.float32)


def sample_ball_skills(rng: np.random.Generator, n: int, dim: int, *, zero_share: float) -> np.ndarray:
    """``n`` skills in the unit ball, float32: a direction uniform on S^(dim-1) (`sample_skills`)
    times a length uniform on [0, 1] (uniform in speed, not in the ball's volume, so that slow
    skills are as common as fast ones), and exactly z = 0 with probability ``zero_share``."""
    if not 0.0 <= zero_share < 1.0:
        raise ValueError(f"zero_share must be in [0, 1) (a share of the skills), got {zero_share!r}")
    directions = sample_skills(rng, n, dim)
    length = rng.uniform(0.0, 1.0, n)
    length[rng.uniform(0.0, 1.0, n) < zero_share] = 0.0
    return (directions * length[:, None]).astype(np.float32)
