"""vPERL: variational planning-embedded reward learning (seed 000), and its Table 3 ablations.

Registered learners (all share the architecture of :mod:`demoflow.rewards.vperl_nets`):

============================  ================================================  ===================
name                          trained with                                      reward
============================  ================================================  ===================
``vperl``                     Eq. (1): 255²·MSE recon + ΣKL(q‖p) + α·CE(z, a_E)  R_Max / R_Mean of R
``vperl-abt``                 action back-tracing only, plain CE(μ, a_E)         R_Mean of R
``vperl-transition``          transition only, recon MSE with z = onehot(a_E)    next-state prediction error
``perl``                      both submodules as an autoencoder (z = μ), recon   R_Mean of R
``supervised-perl``           PERL + α·CE(μ, a_E) (vPERL without the VAE part)   R_Mean of R
============================  ================================================  ===================

Usage::

    learner = make_learner("vperl", {"size": "small", "reduce": "mean"})   # vPERL-Small-R_Mean
    metrics = learner.fit(transitions, seed=0)
    r = learner.reward(obs, actions, next_obs)          # (B,) = mean of f_R(s_t/255, s_{t+1}/255)
    maps = learner.reward_map(obs, next_obs)            # (B, 18, 18) Small, (B, 84, 84) Large, (B, d)
    values = learner.value_map(obs, next_obs)           # V* of the VI block, same shapes

Implementation details (seed 000 §3–§4.1, F.1; VPERL-NOTES §1–§8):

* Inputs are frames/255 (the policy's convention) and the recon MSE is multiplied by 255², which
  equals GIRIL's MSE on raw frames (§5). State vectors use the expert's frozen normalisation and
  an unscaled MSE (F.1).
* The action term is CE on the *sampled* z for discrete actions and MSE(z, a) for continuous
  ones; α defaults to 100 for frames (§4.1, beside the 255²-scaled recon) and 1 for state
  vectors (F.1), whatever the action kind (so CartPole-style state + discrete uses CE with α = 1).
  The KL is summed over batch and latent dims (GIRIL).
* The reward needs only f_R (one conv layer at PPO time); the action is not used (§6).
* Defaults are the paper's: K = 10, Adam 3e-5, batch 32, 50,000 epochs, subsample 4 / 20.

Logged per epoch (``history``): loss, recon, kl, action, acc (top-1 of z; discrete only), r_mean
and r_max (batch means of R_Mean and R_Max); each learner logs the terms it has.

Reference numbers (seed 000 Table 2, vPERL-Small-R_Mean, 50M PPO steps): KungFuMaster 20,518;
BattleZone 21,899; Centipede 21,113; Seaquest 1,634; Qbert 135,598; Breakout 348.8; BeamRider
3,801.8; SpaceInvaders 1,106.5. Table 4: InvertedPendulum 1,000; InvertedDoublePendulum 9,357.8.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import torch
import torch.nn.functional as F
from pydantic import Field
from torch import nn

from demoflow.rewards.base import DataSpec, register_learner
from demoflow.rewards.losses import (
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
from demoflow.rewards.training import Batch, DemoRewardLearner, TrainConfig
from demoflow.rewards.vperl_nets import ActionBackTracing, Arch, Prior, Transition

# --------------------------------------------------------------------------------------------
# Config field groups
# --------------------------------------------------------------------------------------------


class ArchConfig(TrainConfig):
    """Architecture of the VI model base (VPERL-NOTES §2, §9)."""

    size: Literal["large", "small"] = Field(
        "small", description="frames only: large = 84×84 maps (k3, padding), small = 18×18 maps (seed 000 §4.1)")
    small_stem: Literal["conv8s4", "giril"] = Field(
        "conv8s4", description="frames, size=small: 8×8/4 conv (default) or GIRIL-like 2×(3×3/2) before the 3×3 valid conv")
    k: int = Field(10, ge=1, description="VI and inverse-VI iterations K (seed 000: 10; App. B.3 also 5, 15)")
    l_h: int = Field(150, ge=1, description="channels of f_R's h conv and f_V''s state branch (VIN default 150)")
    l_q: int = Field(10, ge=1, description="channels of each (inverse) VI conv before the max (VIN default 10)")

    def arch(self, spec: DataSpec) -> Arch:
        return Arch(spec, self.size, self.small_stem, self.k, self.l_h, self.l_q)


class EncoderConfig(ArchConfig):
    """Fields of the action back-tracing submodule and the map reward."""

    fa_hidden: int = Field(32, ge=1, description="f_a hidden width (seed 000 F.1: 32)")
    fr_activation: Literal["none", "relu", "leaky_relu"] = Field(
        "none", description="nonlinearity between f_R's h and r convs (VIN: none; VPERL-NOTES §10.3)")
    reduce: Literal["max", "mean"] = Field("mean", description="reward = R_Max (max) or R_Mean (mean) of the reward map")


class DecoderConfig(ArchConfig):
    """Fields of the transition submodule."""

    recon_target: Literal["stack", "newest"] = Field(
        "stack", description="frames: reconstruct the whole 4-frame stack (GIRIL) or only its newest frame (§10.8)")
    decoder_skip: bool = Field(False, description="concatenate s before f_s''s output conv (GIRIL's decoder; §10.7)")
    loss_reduction: Literal["giril", "elbo"] = Field(
        "giril", description="giril: mean MSE and summed KL; elbo: per-sample sums, batch mean (§10.2)")


class ABTConfig(EncoderConfig):
    """vperl-abt: action back-tracing alone, trained with CE(μ, a_E) (MSE for continuous)."""


class TransitionConfig(DecoderConfig):
    """vperl-transition: the transition submodule alone, z = onehot(a_E) (or a_E), recon only."""


class PERLConfig(EncoderConfig, DecoderConfig):
    """perl: both submodules as a deterministic autoencoder (z = μ), recon only."""


class SupervisedPERLConfig(PERLConfig):
    """supervised-perl: PERL plus α·action_term on z = μ."""

    alpha: float | None = Field(
        None, ge=0, description="action-term weight; None = 100 for frames (CE, §4.1), 1 for vectors (F.1)")


class VPERLConfig(SupervisedPERLConfig):
    """vperl: the full objective of seed 000 Eq. (1)."""

    prior: Literal["learned", "standard_normal"] = Field(
        "learned", description="KL against a learned p(z|s) (paper) or N(0, I) (GIRIL; ablation)")
    beta: float = Field(1.0, ge=0, description="KL weight (GIRIL lambda_kl = 1; Eq. 1 has none)")


# --------------------------------------------------------------------------------------------
# The learners
# --------------------------------------------------------------------------------------------


def pair_input(s: torch.Tensor, s_next: torch.Tensor, image: bool) -> torch.Tensor:
    """x = concat(s, s') on channels: (B, 2C, H, W) for frames, (B, 2, d) for vectors."""
    return torch.cat([s, s_next], dim=1) if image else torch.stack([s, s_next], dim=1)


class _VPERLFamily(DemoRewardLearner):
    """Shared code; ``variant`` picks the submodules and the loss."""

    variant: ClassVar[str]
    encoder_variants: ClassVar[frozenset[str]] = frozenset({"vperl", "abt", "perl", "supervised-perl"})
    decoder_variants: ClassVar[frozenset[str]] = frozenset({"vperl", "transition", "perl", "supervised-perl"})
    has_reward_map = True

    # -- construction ---------------------------------------------------------------------------

    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        cfg, arch = self.config, self.config.arch(spec)
        mods = nn.ModuleDict()
        if self.variant in self.encoder_variants:
            in_ch = 2 * arch.channels if spec.image else 2
            mods["encoder"] = ActionBackTracing(arch, in_ch, spec.action_dim, cfg.fa_hidden,
                                                stochastic=self.variant == "vperl", fr_activation=cfg.fr_activation)
        if self.variant in self.decoder_variants:
            out = 1 if (spec.image and cfg.recon_target == "newest") else None
            mods["decoder"] = Transition(arch, spec.action_dim, out_channels=out, skip=cfg.decoder_skip)
        if self.variant == "vperl" and cfg.prior == "learned":
            mods["prior"] = Prior(arch, spec.action_dim, hidden=cfg.fa_hidden)
        self.extra["map_shape"] = list(arch.map_shape)
        if hasattr(cfg, "alpha"):
            self.extra["alpha"] = self.alpha(spec)
        return mods

    def alpha(self, spec: DataSpec | None = None) -> float:
        """Resolved action-term weight α (100 for frames, 1 for vectors unless configured)."""
        spec = spec or self.spec
        if self.config.alpha is not None:
            return float(self.config.alpha)
        return 100.0 if spec.image else 1.0

    # -- training -------------------------------------------------------------------------------

    def _target(self, s_next: torch.Tensor) -> torch.Tensor:
        if self.spec.image and self.config.recon_target == "newest":
            return s_next[:, -1:]
        return s_next

    def _recon(self, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        fn = recon_loss_elbo if self.config.loss_reduction == "elbo" else recon_loss
        return fn(pred, target, pixel_scale=self.spec.image)

    def _action_code(self, actions: torch.Tensor) -> torch.Tensor:
        """What the transition-only ablation feeds as z: onehot(a) or the action vector."""
        return F.one_hot(actions, self.spec.n_actions).float() if self.spec.discrete else actions

    def _loss(self, batch: Batch) -> dict[str, torch.Tensor]:
        s, a, s_next = batch
        discrete, out = self.spec.discrete, {}
        if self.variant == "transition":
            out["recon"] = self._recon(self.net["decoder"](s, self._action_code(a)), self._target(s_next))
            out["loss"] = out["recon"]
            return out
        r, _, mu, logvar = self.net["encoder"](pair_input(s, s_next, self.spec.image))
        z = reparameterise(mu, logvar) if self.variant == "vperl" else mu
        out["r_mean"], out["r_max"] = reduce_map(r, "mean").mean(), reduce_map(r, "max").mean()
        if discrete:
            out["acc"] = action_accuracy(z, a)
        if self.variant == "abt":
            out["action"] = action_loss(mu, a, discrete)
            out["loss"] = out["action"]
            return out
        out["recon"] = self._recon(self.net["decoder"](s, z), self._target(s_next))
        loss = out["recon"]
        if self.variant in ("supervised-perl", "vperl"):
            out["action"] = action_loss(z, a, discrete)
            loss = loss + self.alpha() * out["action"]
        if self.variant == "vperl":
            if self.config.prior == "learned":
                mu_p, logvar_p = self.net["prior"](s)
                kl = gaussian_kl(mu, logvar, mu_p, logvar_p)
            else:
                kl = standard_normal_kl(mu, logvar)
            if self.config.loss_reduction == "elbo":
                kl = kl / s.shape[0]
            out["kl"] = kl
            loss = loss + self.config.beta * kl
        out["loss"] = loss
        return out

    # -- scoring --------------------------------------------------------------------------------

    def _map(self, s: torch.Tensor, s_next: torch.Tensor) -> torch.Tensor:
        return self.net["encoder"].fr(pair_input(s, s_next, self.spec.image))  # f_R only (§6)

    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        return reduce_map(self._map(obs, next_obs), self.config.reduce)

    def _reward_map(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        return self._map(obs, next_obs).squeeze(1)

    def _value_map(self, obs: torch.Tensor, next_obs: torch.Tensor) -> torch.Tensor:
        return self.net["encoder"].vi(self._map(obs, next_obs)).squeeze(1)


@register_learner
class VPERL(_VPERLFamily):
    """vPERL (seed 000 Eq. 1): CVAE over (s, s') with planning-embedded encoder and decoder.

    Config: :class:`VPERLConfig`. Variants of Table 2 are ``size`` ∈ {large, small} ×
    ``reduce`` ∈ {max, mean}; the headline run is Small + mean (the defaults).
    """

    name = "vperl"
    variant = "vperl"
    Config = VPERLConfig
    has_value_map = True


@register_learner
class VPERLActionBackTracing(_VPERLFamily):
    """Table 3 "Action Back-tracing": f_a(VI(f_R(s,s'))) trained with supervised CE; R_Mean."""

    name = "vperl-abt"
    variant = "abt"
    Config = ABTConfig
    has_value_map = True


@register_learner
class VPERLTransition(_VPERLFamily):
    """Table 3 "Transition Modeling": f_s'(invVI(f_V'(s, onehot(a_E)))) trained on recon alone.

    Reward: the next-state prediction error given the agent's own action a_t, the per-sample
    mean squared error on [0, 1] frames (normalised vectors), GIRIL-style without its clamping.
    ``reward_map(obs, next_obs, actions)`` is the per-pixel squared error (mean over channels).
    """

    name = "vperl-transition"
    variant = "transition"
    Config = TransitionConfig
    uses_actions = True

    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        pred = self.net["decoder"](obs, self._action_code(actions))
        return prediction_error(pred, self._target(next_obs))

    def _reward_map(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        err = (self.net["decoder"](obs, self._action_code(actions)) - self._target(next_obs)).pow(2)
        return err.mean(dim=1) if self.spec.image else err


@register_learner
class PERL(_VPERLFamily):
    """Table 3 "PERL": both submodules trained as a plain autoencoder (z = μ, no KL/prior/CE)."""

    name = "perl"
    variant = "perl"
    Config = PERLConfig
    has_value_map = True


@register_learner
class SupervisedPERL(_VPERLFamily):
    """Table 3 "Supervised PERL": PERL + α·CE(μ, a_E); vPERL without sampling and KL."""

    name = "supervised-perl"
    variant = "supervised-perl"
    Config = SupervisedPERLConfig
    has_value_map = True
