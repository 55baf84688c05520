"""Exact tests of the Eq. (1) loss terms and the R_Max / R_Mean reductions."""

from __future__ import annotations

import math

import pytest
import torch
import torch.nn.functional as F
from torch.distributions import Normal, kl_divergence

from demoflow.rewards.losses import (
    PIXEL_SCALE2,
    action_accuracy,
    action_loss,
    gaussian_kl,
    prediction_error,
    recon_loss,
    recon_loss_elbo,
    reduce_map,
    reparameterise,
    standard_normal_kl,
)


def test_gaussian_kl_matches_torch_distributions_summed():
    torch.manual_seed(0)
    mu_q, lv_q, mu_p, lv_p = (torch.randn(6, 4, dtype=torch.float64) for _ in range(4))
    expected = kl_divergence(Normal(mu_q, (0.5 * lv_q).exp()), Normal(mu_p, (0.5 * lv_p).exp())).sum()
    torch.testing.assert_close(gaussian_kl(mu_q, lv_q, mu_p, lv_p), expected)


def test_gaussian_kl_hand_value():
    # one dim: q = N(1, e^0), p = N(0, e^{ln 4}) -> ½[ln4 − 0 + (1 + 1)/4 − 1] = ½ ln 4 − ¼
    value = gaussian_kl(torch.tensor([[1.0]]), torch.tensor([[0.0]]), torch.tensor([[0.0]]), torch.tensor([[math.log(4)]]))
    assert value.item() == pytest.approx(0.5 * math.log(4) - 0.25, abs=1e-6)


def test_standard_normal_kl_closed_form_and_special_case():
    torch.manual_seed(1)
    mu, lv = torch.randn(5, 3, dtype=torch.float64), torch.randn(5, 3, dtype=torch.float64)
    closed = -0.5 * torch.sum(1 + lv - mu**2 - lv.exp())
    torch.testing.assert_close(standard_normal_kl(mu, lv), closed)
    torch.testing.assert_close(standard_normal_kl(mu, lv), kl_divergence(Normal(mu, (0.5 * lv).exp()), Normal(0.0, 1.0)).sum())
    torch.testing.assert_close(standard_normal_kl(mu, lv), gaussian_kl(mu, lv, torch.zeros_like(mu), torch.zeros_like(lv)))
    assert standard_normal_kl(torch.zeros(2, 3), torch.zeros(2, 3)).item() == 0.0


def test_recon_scaling_equals_mse_on_raw_frames():
    """255²·mean((ŝ − s'/255)²) on [0,1] frames = GIRIL's mean MSE on raw 0..255 frames."""
    torch.manual_seed(2)
    raw_target = torch.randint(0, 256, (3, 4, 6, 6)).double()
    pred01 = torch.rand(3, 4, 6, 6, dtype=torch.float64)
    ours = recon_loss(pred01, raw_target / 255.0, pixel_scale=True)
    giril = F.mse_loss(pred01 * 255.0, raw_target)
    torch.testing.assert_close(ours, giril)
    assert PIXEL_SCALE2 == 65025.0
    # state vectors: no scaling
    assert recon_loss(torch.ones(2, 3), torch.zeros(2, 3), pixel_scale=False).item() == 1.0


def test_recon_elbo_reduction_sums_per_sample():
    pred, target = torch.ones(2, 3), torch.zeros(2, 3)
    assert recon_loss_elbo(pred, target, pixel_scale=False).item() == 3.0
    assert recon_loss_elbo(pred, target, pixel_scale=True).item() == 3.0 * 65025.0


def test_action_term_ce_on_logits_and_mse_for_continuous():
    z = torch.tensor([[2.0, 0.0, -1.0], [0.0, 0.0, 0.0]])
    a = torch.tensor([0, 2])
    expected = -(torch.log_softmax(z, dim=1)[0, 0] + torch.log_softmax(z, dim=1)[1, 2]) / 2
    torch.testing.assert_close(action_loss(z, a, discrete=True), expected)
    # CE(z, onehot) = KL(onehot ‖ softmax z) since H(onehot) = 0
    kl = (F.one_hot(a, 3) * (torch.log(F.one_hot(a, 3).float().clamp_min(1e-30)) - torch.log_softmax(z, 1))).sum(1).mean()
    torch.testing.assert_close(action_loss(z, a, discrete=True), kl)
    zc, ac = torch.tensor([[1.0, 2.0], [0.0, -1.0]]), torch.tensor([[0.0, 0.0], [0.0, 1.0]])
    assert action_loss(zc, ac, discrete=False).item() == pytest.approx((1 + 4 + 0 + 4) / 4)
    assert action_accuracy(z, a).item() == 0.5  # row 1 ties -> argmax 0 ≠ 2


def test_reparameterise_uses_mu_and_std():
    torch.manual_seed(3)
    mu, lv = torch.full((20000, 1), 2.0), torch.full((20000, 1), math.log(9.0))
    z = reparameterise(mu, lv)
    assert z.mean().item() == pytest.approx(2.0, abs=0.1) and z.std().item() == pytest.approx(3.0, abs=0.1)


def test_r_max_and_r_mean_per_sample():
    maps = torch.tensor([[[1.0, -2.0], [3.0, 0.0]], [[-1.0, -1.0], [-1.0, -5.0]]]).unsqueeze(1)  # (2,1,2,2)
    assert reduce_map(maps, "max").tolist() == [3.0, -1.0]
    assert reduce_map(maps, "mean").tolist() == [0.5, -2.0]
    assert reduce_map(torch.tensor([[1.0, 2.0, 6.0]]), "mean").tolist() == [3.0]  # (B, d) maps
    with pytest.raises(ValueError):
        reduce_map(maps, "median")


def test_prediction_error_per_sample_mean():
    pred = torch.zeros(2, 2, 2)
    target = torch.tensor([[[1.0, 1.0], [1.0, 1.0]], [[2.0, 0.0], [0.0, 0.0]]])
    assert prediction_error(pred, target).tolist() == [1.0, 1.0]
