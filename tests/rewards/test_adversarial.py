"""GAIL / VAIL: the −log D sign convention, input encoding, discriminator learning, β dual ascent."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from demoflow.data.types import Transitions
from demoflow.rewards import make_learner
from demoflow.rewards.vail import dual_ascent
from tests.rewards.helpers import image_transitions, state_transitions, tiny_config


def _separable(n: int = 64, seed: int = 0):
    """Expert actions are +1, agent actions −1: a discriminator can tell them apart from a alone."""
    t = state_transitions(n=n, d=3, action_dim=1, seed=seed)
    expert = Transitions(t.obs, np.ones((n, 1), np.float32), t.next_obs, t.dones, t.episode_index,
                         action_low=-np.ones(1, np.float32), action_high=np.ones(1, np.float32),
                         obs_mean=t.obs_mean, obs_std=t.obs_std)
    return expert, -np.ones((n, 1), np.float32)


def test_reward_is_minus_log_d_with_d_the_agent_probability():
    t = state_transitions(n=8)
    learner = make_learner("gail", tiny_config("gail"))
    learner.fit(t, seed=0)
    obs = learner.scale(torch.as_tensor(t.obs[:4]))
    logits = learner.net["disc"](learner.encode(obs, torch.as_tensor(t.actions[:4]))).squeeze(1)
    d_agent = torch.sigmoid(logits)
    torch.testing.assert_close(learner.reward(t.obs[:4], t.actions[:4], t.next_obs[:4]), -torch.log(d_agent))


@pytest.mark.parametrize("name", ["gail", "vail"])
def test_discriminator_training_rewards_expert_like_pairs(name):
    expert, agent_actions = _separable()
    cfg = tiny_config(name, hidden=(16,), batch_size=32, demo_batch_size=32, updates_per_round=100, lr=1e-2)
    if name == "vail":
        cfg["info_constraint"] = 10.0  # a loose bottleneck: this test is about the sign, not β
    learner = make_learner(name, cfg)
    learner.fit(expert, seed=0)
    stats = learner.update(expert.obs, agent_actions)
    assert stats["updates"] == 100
    r_expert = learner.reward(expert.obs, expert.actions, expert.next_obs)
    r_agent = learner.reward(expert.obs, agent_actions, expert.next_obs)
    assert (r_expert > r_agent).float().mean() > 0.95
    assert r_expert.mean() > 1.0 > r_agent.mean()  # −log D: large when D(agent) -> 0
    again = learner.update(expert.obs, agent_actions)
    assert again["expert_acc"] > 0.9 and again["agent_acc"] > 0.9


def test_fit_records_demos_without_training():
    t = state_transitions(n=8)
    learner = make_learner("gail", tiny_config("gail"))
    metrics = learner.fit(t, seed=0)
    assert metrics == {"demo_pairs": 8, "pretrained": False}
    assert torch.equal(learner.demos["obs"], torch.as_tensor(t.obs)) and learner.adversarial


def test_continuous_actions_are_clipped_and_scaled_to_unit_range():
    t = state_transitions(n=4, d=2, action_dim=2)
    t = Transitions(t.obs, t.actions, t.next_obs, t.dones, t.episode_index, action_low=np.array([0.0, -2.0]),
                    action_high=np.array([1.0, 2.0]), obs_mean=t.obs_mean, obs_std=t.obs_std)
    learner = make_learner("gail", tiny_config("gail"))
    learner.fit(t, seed=0)
    x = learner.encode(torch.zeros(3, 2), torch.tensor([[0.5, 2.0], [2.0, -4.0], [0.0, 0.0]]))
    assert x[:, 2:].tolist() == [[0.0, 1.0], [1.0, -1.0], [-1.0, 0.0]]


def test_frame_input_has_one_hot_action_planes():
    t = image_transitions(n=4, n_actions=3)
    learner = make_learner("gail", tiny_config("gail"))
    learner.fit(t, seed=0)
    frames = torch.rand(2, 4, 84, 84)
    x = learner.encode(frames, torch.tensor([2, 0]))
    assert x.shape == (2, 7, 84, 84) and torch.equal(x[:, :4], frames)
    assert torch.equal(x[0, 4:].amax(dim=(1, 2)), torch.tensor([0.0, 0.0, 1.0])) and bool((x[0, 6] == 1).all())
    assert torch.equal(x[1, 4:].amin(dim=(1, 2)), torch.tensor([1.0, 0.0, 0.0]))
    assert learner.net["disc"][0][0].in_channels == 7


def test_vail_dual_ascent_step_and_resolved_constraint():
    assert dual_ascent(0.0, 0.7, 0.5, 0.1).item() == pytest.approx(0.02)
    assert dual_ascent(0.01, 0.0, 0.5, 0.1).item() == 0.0  # projected onto β ≥ 0
    learner = make_learner("vail", tiny_config("vail", beta_step=0.5, beta_init=0.1))
    learner.fit(state_transitions(n=8), seed=0)
    assert learner.extra["info_constraint"] == 0.5 and learner.beta == pytest.approx(0.1)
    stats = learner.update(*[x for x in (learner.demos["obs"].numpy(), learner.demos["actions"].numpy())])
    assert stats["beta"] == pytest.approx(max(0.0, 0.1 + 0.5 * (stats["kl"] - 0.5)), rel=1e-5)
    frames = make_learner("vail", tiny_config("vail"))
    frames.fit(image_transitions(n=4), seed=0)
    assert frames.extra["info_constraint"] == 0.2


def test_vail_loss_includes_the_bottleneck_term():
    learner = make_learner("vail", tiny_config("vail", beta_init=2.0, beta_step=0.0))
    learner.fit(state_transitions(n=8), seed=0)
    kl = torch.tensor(0.9)
    assert learner._extra_loss(kl).item() == pytest.approx(2.0 * (0.9 - 0.5))
    x = learner.encode(learner.scale(torch.as_tensor(learner.demos["obs"])), torch.as_tensor(learner.demos["actions"]))
    logits, kl_per_sample = learner._logits(x, sample=False)
    mu, logvar = learner.net["encoder"](x)
    torch.testing.assert_close(kl_per_sample, -0.5 * (1 + logvar - mu**2 - logvar.exp()).sum(1))
    torch.testing.assert_close(logits, learner.net["disc"](mu).squeeze(1))
    torch.testing.assert_close(learner.reward(learner.demos["obs"], learner.demos["actions"], learner.demos["obs"]),
                               F.softplus(-logits))
