"""GAIL: generative adversarial imitation learning (Ho & Ermon 2016), a baseline in all three seeds.

A discriminator D(s, a) (the probability that (s, a) came from the agent) is trained with BCE to
tell agent pairs (label 1) from expert pairs (label 0); the policy maximises ``r = −log D(s, a)``
(seed 000 F.2). The discriminator is trained during policy optimisation: ``fit`` records the
demonstrations, ``update`` is called by the finetune stage with every rollout (see
:mod:`demoflow.rewards.adversarial` for the protocol and the input encoding).

Networks. State vectors: MLP [d + |A| or d + action_dim] -> hidden (seed 001: [100, 100] tanh;
seed 002: 32 units) -> 1 logit. Frames (seed 000 F.2): 4-frame stack /255 with |A| one-hot action
planes -> conv 7×7/3, 5×5/2, 3×3, 3×3 (16 ch, LeakyReLU; the T-REX network of Brown et al., a
proposal: F.2 names no layers) -> Linear 64 -> 1 logit.

Usage (finetune stage)::

    learner = load_reward_model(reward_dir)        # adversarial = True
    for rollout in ...:
        stats = learner.update(rollout.obs, rollout.actions, rollout.next_obs)
        rewards = learner.reward(rollout.obs, rollout.actions, rollout.next_obs)

Logged by ``update``: loss (BCE), agent_acc, expert_acc, agent_reward, expert_reward, updates.

Reference numbers: seed 000 Table 2 GAIL KungFuMaster 1.3, BattleZone 6,200, Centipede 1,306.5,
Seaquest 60, Qbert 25, Breakout 2.0, BeamRider 286.5, SpaceInvaders 113.9; Table 4
InvertedPendulum 572.2, InvertedDoublePendulum 519.6. Seed 001: Pendulum ≈ expert with 5 demos;
UAV 20 optimal demos 1,048 ± 292. Seed 002: 2M steps ≈ 0.92.
"""

from __future__ import annotations

import torch
from torch import nn

from demoflow.rewards.adversarial import AdversarialConfig, AdversarialLearner, frame_trunk, trunk_size
from demoflow.rewards.base import DataSpec, register_learner
from demoflow.rewards.nets import LEAKY_SLOPE, mlp


class GAILConfig(AdversarialConfig):
    """GAIL discriminator settings (all fields from :class:`AdversarialConfig`)."""


@register_learner
class GAIL(AdversarialLearner):
    """GAIL discriminator reward, r = −log D(s, a) with D = P(agent)."""

    name = "gail"
    Config = GAILConfig

    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        if spec.image:
            trunk, layers = frame_trunk(self.input_channels(spec))
            h, w = trunk_size(spec.obs_shape[1:], layers)
            disc = nn.Sequential(trunk, nn.Flatten(1), nn.Linear(16 * h * w, 64), nn.LeakyReLU(LEAKY_SLOPE), nn.Linear(64, 1))
        else:
            disc = mlp([self.input_width(spec), *self.config.hidden, 1], self.config.activation)
        return nn.ModuleDict({"disc": disc})

    def _logits(self, x: torch.Tensor, sample: bool) -> tuple[torch.Tensor, None]:
        return self.net["disc"](x).squeeze(1), None


