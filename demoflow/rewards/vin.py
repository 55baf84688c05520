"""VIN baseline (Tamar et al. 2016; seed 000 Tables 2 and 4): a value iteration network trained
supervised on the demonstrator's (s_t, a_E), with the same model base as vPERL.

Model: R = f_R(s_t) -> V* = VI_K(R) -> f_a -> action logits (or the action, continuous), trained
with CE(logits, a_E) (MSE for continuous actions). The input is s_t alone (C channels, or one
channel for a state vector), which is what distinguishes it from ``vperl-abt`` (which sees
concat(s_t, s_{t+1})). Reward: R_Mean of the reward map f_R(s_t) (the paper does not name the
reduction; mean is our proposal, VPERL-NOTES §8); ``reduce: max`` is available.

Optimiser and data protocol are vPERL's (Adam 3e-5, batch 32, subsample 4 / 20) for a fair
comparison ("we used the same VIN as the model base for all the baselines", seed 000 F.1).

Usage::

    learner = make_learner("vin", {"size": "small"})
    learner.fit(transitions, seed=0)
    r = learner.reward(obs, None, next_obs)   # next_obs is not used

Logged per epoch: loss (= action), acc (discrete actions only), r_mean, r_max.

Reference numbers (seed 000): Table 2 VIN KungFuMaster 190.4, BattleZone 3,372, Centipede 1,907.6,
Seaquest 148, Qbert 283.4, Breakout 0.4, BeamRider 351.4, SpaceInvaders 227.4; Table 4
InvertedPendulum 21.0, InvertedDoublePendulum 181.1.
"""

from __future__ import annotations

import torch
from torch import nn

from demoflow.rewards.base import DataSpec, register_learner
from demoflow.rewards.losses import action_accuracy, action_loss, reduce_map
from demoflow.rewards.training import Batch, DemoRewardLearner
from demoflow.rewards.vperl import EncoderConfig
from demoflow.rewards.vperl_nets import ActionBackTracing


class VINConfig(EncoderConfig):
    """VIN: the vPERL action back-tracing architecture on s_t alone (fields as vPERL's encoder)."""


def _single(s: torch.Tensor, image: bool) -> torch.Tensor:
    return s if image else s.unsqueeze(1)


@register_learner
class VIN(DemoRewardLearner):
    """VIN trained supervised on demonstrations; reward = R_Mean (or R_Max) of f_R(s_t)."""

    name = "vin"
    Config = VINConfig
    has_reward_map = True
    has_value_map = True

    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        cfg = self.config
        arch = cfg.arch(spec)
        self.extra["map_shape"] = list(arch.map_shape)
        return nn.ModuleDict({"encoder": ActionBackTracing(arch, arch.channels, spec.action_dim, cfg.fa_hidden,
                                                           stochastic=False, fr_activation=cfg.fr_activation)})

    def _loss(self, batch: Batch) -> dict[str, torch.Tensor]:
        r, _, logits, _ = self.net["encoder"](_single(batch.obs, self.spec.image))
        loss = action_loss(logits, batch.actions, self.spec.discrete)
        out = {"loss": loss, "action": loss.detach(), "r_mean": reduce_map(r, "mean").mean(), "r_max": reduce_map(r, "max").mean()}
        if self.spec.discrete:
            out["acc"] = action_accuracy(logits, batch.actions)
        return out

    def _map(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net["encoder"].fr(_single(obs, self.spec.image))

    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        return reduce_map(self._map(obs), self.config.reduce)

    def _reward_map(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        return self._map(obs).squeeze(1)

    def _value_map(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.net["encoder"].vi(self._map(obs)).squeeze(1)
