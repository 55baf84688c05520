"""Loss terms of seed 000 Eq. (1) and the reward reductions of §3, as small pure functions.

Eq. (1), which we *minimise* as its negative (VPERL-NOTES §5)::

    loss = recon + β·KL(q(z|s,s') ‖ p(z|s)) + α·action_term

with GIRIL's reductions: the reconstruction is a mean-reduced MSE (a fixed-variance Gaussian
log-likelihood, not a Bernoulli), the KL is *summed* over batch and latent dimensions, and the
action term is averaged over the batch.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

#: Frames are fed to the networks on the [0, 1] scale; multiplying the mean MSE by 255² gives
#: the value GIRIL computes on raw 0..255 frames (VPERL-NOTES §1, §5).
PIXEL_SCALE2 = 255.0**2


def reparameterise(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """z = μ + exp(½·logvar)·ε, ε ~ N(0, I) from torch's global RNG (seeded by ``fit``)."""
    return mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)


def gaussian_kl(mu_q: torch.Tensor, logvar_q: torch.Tensor, mu_p: torch.Tensor, logvar_p: torch.Tensor) -> torch.Tensor:
    """KL(N(μ_q, σ_q²) ‖ N(μ_p, σ_p²)) of diagonal Gaussians, summed over batch and dims.

    Per element: ½[logvar_p − logvar_q + (e^{logvar_q} + (μ_q − μ_p)²)/e^{logvar_p} − 1]
    (VPERL-NOTES §4). Inputs (B, m); returns a scalar.
    """
    return 0.5 * torch.sum(logvar_p - logvar_q + (logvar_q.exp() + (mu_q - mu_p).pow(2)) / logvar_p.exp() - 1.0)


def standard_normal_kl(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(μ, σ²) ‖ N(0, I)) = −½ Σ (1 + logvar − μ² − e^{logvar}), summed (GIRIL ``vae.py``)."""
    return -0.5 * torch.sum(1.0 + logvar - mu.pow(2) - logvar.exp())


def recon_loss(pred: torch.Tensor, target: torch.Tensor, pixel_scale: bool) -> torch.Tensor:
    """Mean-reduced MSE; ×255² for frames on [0, 1] (= GIRIL's MSE on raw 0..255 frames)."""
    mse = F.mse_loss(pred, target, reduction="mean")
    return mse * PIXEL_SCALE2 if pixel_scale else mse


def recon_loss_elbo(pred: torch.Tensor, target: torch.Tensor, pixel_scale: bool) -> torch.Tensor:
    """The ``loss_reduction: elbo`` alternative (§10.2): squared error summed per sample, batch mean."""
    per_sample = (pred - target).pow(2).flatten(1).sum(dim=1)
    return per_sample.mean() * (PIXEL_SCALE2 if pixel_scale else 1.0)


def action_loss(z: torch.Tensor, actions: torch.Tensor, discrete: bool) -> torch.Tensor:
    """Action term of Eq. (1), averaged over the batch.

    Discrete: CE(z, a_E) = KL(π_E ‖ softmax(z)) for a one-hot expert label (the direction of the
    paper's KL that is finite; GIRIL computes it on the *sampled* z). Continuous (seed 000 F.1):
    MSE(z, a_E), z read directly as the back-traced action.

    Args:
        z: (B, n_A) logits or (B, action_dim) actions.
        actions: (B,) int64 expert actions, or (B, action_dim) floats.
    """
    if discrete:
        return F.cross_entropy(z, actions)
    return F.mse_loss(z, actions, reduction="mean")


def action_accuracy(z: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """Top-1 accuracy of argmax z against discrete actions (B,)."""
    return (z.argmax(dim=1) == actions).float().mean()


def reduce_map(reward_map: torch.Tensor, reduce: str) -> torch.Tensor:
    """R_Max = max R or R_Mean = mean R over the map (seed 000 §3), per sample.

    Args:
        reward_map: (B, 1, *S) or (B, *S).
        reduce: "max" or "mean".

    Returns:
        (B,) rewards.
    """
    flat = reward_map.flatten(1)
    if reduce == "max":
        return flat.amax(dim=1)
    if reduce == "mean":
        return flat.mean(dim=1)
    raise ValueError(f"reduce must be 'max' or 'mean', got {reduce!r}")


def prediction_error(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Per-sample mean squared error (B,): the curiosity-style reward of GIRIL and the transition
    ablation, on [0, 1] frames or normalised vectors (no clamping, unlike GIRIL quirk (f))."""
    return (pred - target).pow(2).flatten(1).mean(dim=1)
