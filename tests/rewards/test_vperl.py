"""vPERL, its ablations, VIN and GIRIL: map shapes, loss composition, what the reward reads."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from demoflow.rewards import make_learner
from demoflow.rewards.base import DataSpec
from demoflow.rewards.losses import gaussian_kl, reduce_map, standard_normal_kl
from demoflow.rewards.training import Batch
from demoflow.rewards.vperl_nets import Arch, Prior, Transition
from tests.rewards.helpers import image_transitions, state_transitions, tiny_config

B = 3


def _fit(name, t, **cfg):
    learner = make_learner(name, tiny_config(name, **cfg))
    learner.fit(t, seed=0)
    return learner


@pytest.mark.parametrize(("size", "stem", "shape"), [("small", "conv8s4", (18, 18)), ("small", "giril", (18, 18)),
                                                      ("large", "conv8s4", (84, 84))])
def test_vperl_frame_maps_shapes(size, stem, shape):
    t = image_transitions(n=4)
    learner = _fit("vperl", t, size=size, small_stem=stem)
    obs, nxt = t.obs[:B], t.next_obs[:B]
    assert learner.reward_map(obs, nxt).shape == (B, *shape)
    assert learner.value_map(obs, nxt).shape == (B, *shape)
    assert learner.reward(obs, None, nxt).shape == (B,)
    # the decoder rebuilds the whole 84×84 stack from either stem
    s = learner.scale(torch.as_tensor(obs))
    assert learner.net["decoder"](s, torch.zeros(B, 3)).shape == (B, 4, 84, 84)


def test_vperl_continuous_maps_have_the_state_length():
    t = state_transitions(n=8, d=7)
    learner = _fit("vperl", t)
    assert learner.reward_map(t.obs[:B], t.next_obs[:B]).shape == (B, 7)
    assert learner.value_map(t.obs[:B], t.next_obs[:B]).shape == (B, 7)
    assert learner.net["decoder"](torch.zeros(B, 7), torch.zeros(B, 2)).shape == (B, 7)


def test_small_stem_decoder_restores_odd_frame_sizes():
    spec = DataSpec((4, 90, 87), True, True, 3, 3)
    for stem in ("conv8s4", "giril"):
        arch = Arch(spec, "small", stem, k=1, l_h=2, l_q=1)
        assert Transition(arch, 3)(torch.zeros(2, 4, 90, 87), torch.zeros(2, 3)).shape == (2, 4, 90, 87)
    assert Prior(Arch(spec, "small"), 3)(torch.zeros(2, 4, 90, 87))[0].shape == (2, 3)


def test_reward_is_the_reduced_f_r_map_of_scaled_frames_and_ignores_actions():
    t = image_transitions(n=4)
    for reduce in ("max", "mean"):
        learner = _fit("vperl", t, reduce=reduce)
        obs, nxt = torch.as_tensor(t.obs[:B]), torch.as_tensor(t.next_obs[:B])
        with torch.no_grad():
            r_map = learner.net["encoder"].fr(torch.cat([obs.float() / 255, nxt.float() / 255], dim=1))
        torch.testing.assert_close(learner.reward(obs, None, nxt), reduce_map(r_map, reduce))
        assert torch.equal(learner.reward(obs, torch.tensor([0, 1, 2]), nxt), learner.reward(obs, torch.tensor([2, 2, 2]), nxt))


def test_state_reward_uses_the_frozen_normalisation():
    t = state_transitions(n=8, d=4)
    learner = _fit("vperl", t)
    norm = lambda x: torch.as_tensor((x - t.obs_mean) / t.obs_std).float()  # noqa: E731
    with torch.no_grad():
        r_map = learner.net["encoder"].fr(torch.stack([norm(t.obs[:B]), norm(t.next_obs[:B])], dim=1))
    torch.testing.assert_close(learner.reward(t.obs[:B], None, t.next_obs[:B]), r_map.flatten(1).mean(1))


def _batch(learner, t):
    return Batch(learner.scale(torch.as_tensor(t.obs)), torch.as_tensor(t.actions), learner.scale(torch.as_tensor(t.next_obs)))


@pytest.mark.parametrize("prior", ["learned", "standard_normal"])
def test_vperl_loss_is_recon_plus_summed_kl_plus_alpha_ce_on_sampled_z(prior):
    t = image_transitions(n=4)
    learner = _fit("vperl", t, prior=prior)
    assert ("prior" in learner.net) == (prior == "learned")
    batch = _batch(learner, t)
    torch.manual_seed(7)
    terms = learner._loss(batch)
    torch.manual_seed(7)
    s, a, s1 = batch
    _, _, mu, logvar = learner.net["encoder"](torch.cat([s, s1], dim=1))
    z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
    recon = 255.0**2 * F.mse_loss(learner.net["decoder"](s, z), s1)
    kl = gaussian_kl(mu, logvar, *learner.net["prior"](s)) if prior == "learned" else standard_normal_kl(mu, logvar)
    ce = F.cross_entropy(z, a)
    for key, value in {"recon": recon, "kl": kl, "action": ce}.items():
        torch.testing.assert_close(terms[key], value, rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(terms["loss"], recon + kl + 100.0 * ce, rtol=1e-4, atol=1e-3)
    assert learner.extra["alpha"] == 100.0


def test_vperl_continuous_loss_uses_unscaled_mse_and_alpha_one():
    t = state_transitions(n=6)
    learner = _fit("vperl", t, prior="standard_normal", beta=0.5)
    batch = _batch(learner, t)
    torch.manual_seed(1)
    terms = learner._loss(batch)
    torch.manual_seed(1)
    s, a, s1 = batch
    _, _, mu, logvar = learner.net["encoder"](torch.stack([s, s1], dim=1))
    z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
    recon = F.mse_loss(learner.net["decoder"](s, z), s1)
    expected = recon + 0.5 * standard_normal_kl(mu, logvar) + 1.0 * F.mse_loss(z, a)
    torch.testing.assert_close(terms["loss"], expected, rtol=1e-5, atol=1e-5)
    assert learner.extra["alpha"] == 1.0 and "acc" not in terms


def test_ablations_have_the_submodules_and_losses_of_table_3():
    t = image_transitions(n=4)
    abt, trans, perl, sup = (_fit(n, t) for n in ("vperl-abt", "vperl-transition", "perl", "supervised-perl"))
    assert set(abt.net) == {"encoder", "scaler"} and abt.net["encoder"].heads.logvar is None
    assert set(trans.net) == {"decoder", "scaler"}
    assert set(perl.net) == set(sup.net) == {"encoder", "decoder", "scaler"}
    assert perl.net["encoder"].heads.logvar is None  # deterministic z = μ
    b = _batch(perl, t)
    s, a, s1 = b
    _, _, mu, _ = perl.net["encoder"](torch.cat([s, s1], 1))
    recon = 255.0**2 * F.mse_loss(perl.net["decoder"](s, mu), s1)
    torch.testing.assert_close(perl._loss(b)["loss"], recon, rtol=1e-5, atol=1e-3)
    _, _, mu, _ = sup.net["encoder"](torch.cat([s, s1], 1))
    expected = 255.0**2 * F.mse_loss(sup.net["decoder"](s, mu), s1) + 100.0 * F.cross_entropy(mu, a)
    torch.testing.assert_close(sup._loss(b)["loss"], expected, rtol=1e-5, atol=1e-3)
    _, _, mu, _ = abt.net["encoder"](torch.cat([s, s1], 1))
    torch.testing.assert_close(abt._loss(b)["loss"], F.cross_entropy(mu, a))
    pred = trans.net["decoder"](s, F.one_hot(a, 3).float())
    torch.testing.assert_close(trans._loss(b)["loss"], 255.0**2 * F.mse_loss(pred, s1), rtol=1e-5, atol=1e-3)


def test_transition_reward_is_the_prediction_error_given_the_agents_action():
    t = image_transitions(n=4)
    learner = _fit("vperl-transition", t)
    obs, act, nxt = t.obs[:B], torch.as_tensor(t.actions[:B]), t.next_obs[:B]
    s, s1 = learner.scale(torch.as_tensor(obs)), learner.scale(torch.as_tensor(nxt))
    with torch.no_grad():
        err = (learner.net["decoder"](s, F.one_hot(act, 3).float()) - s1).pow(2)
    torch.testing.assert_close(learner.reward(obs, act, nxt), err.flatten(1).mean(1))
    torch.testing.assert_close(learner.reward_map(obs, nxt, act), err.mean(1))
    assert not torch.equal(learner.reward(obs, act, nxt), learner.reward(obs, (act + 1) % 3, nxt))


def test_newest_frame_target_and_decoder_skip():
    t = image_transitions(n=4)
    learner = _fit("vperl", t, recon_target="newest", decoder_skip=True)
    s = learner.scale(torch.as_tensor(t.obs[:B]))
    assert learner.net["decoder"](s, torch.zeros(B, 3)).shape == (B, 1, 84, 84)
    assert learner.net["decoder"].out.in_channels == 32 + 4


def test_vin_reads_only_the_current_state():
    t = image_transitions(n=4)
    learner = _fit("vin", t)
    obs = t.obs[:B]
    r1 = learner.reward(obs, None, t.next_obs[:B])
    r2 = learner.reward(obs, None, np.zeros_like(t.next_obs[:B]))
    assert torch.equal(r1, r2) and learner.reward_map(obs, t.next_obs[:B]).shape == (B, 18, 18)
    assert learner.net["encoder"].fr.stem[0].in_channels == 4


def test_giril_reward_is_the_decoder_error_with_the_true_action():
    t = image_transitions(n=4)
    learner = _fit("giril", t)
    obs, act, nxt = t.obs[:B], torch.as_tensor(t.actions[:B]), t.next_obs[:B]
    s, s1 = learner.scale(torch.as_tensor(obs)), learner.scale(torch.as_tensor(nxt))
    with torch.no_grad():
        pred = learner.net["decoder"](F.one_hot(act, 3).float(), s)
    assert pred.shape == (B, 4, 84, 84)
    torch.testing.assert_close(learner.reward(obs, act, nxt), (pred - s1).pow(2).flatten(1).mean(1))
    assert learner.reward_map(obs, nxt, act).shape == (B, 84, 84)
    assert learner.extra["alpha"] == 100.0


def test_a_failed_fit_leaves_the_learner_unfitted():
    from demoflow.errors import DataError

    t = image_transitions(n=4)
    small = dataclasses.replace(t, obs=t.obs[:, :, :24, :24].copy(), next_obs=t.next_obs[:, :, :24, :24].copy())
    learner = make_learner("vperl", tiny_config("vperl"))
    with pytest.raises(DataError, match="too small"):
        learner.fit(small, seed=0)
    assert not learner.fitted
    # one-sample episodes with stride 2 and offset 1 keep no pair at all
    seed = next(s for s in range(100) if int(torch.randint(2, (1,), generator=torch.Generator().manual_seed(s))) == 1)
    singles = state_transitions(n=6)
    singles = dataclasses.replace(singles, episode_index=np.arange(6))
    learner = make_learner("vperl", tiny_config("vperl", stride=2))
    with pytest.raises(DataError, match="no pairs"):
        learner.fit(singles, seed=seed)
    assert not learner.fitted
