"""GIRIL: generative intrinsic reward driven imitation learning (Yu et al., ICML 2020), the strongest
baseline of seed 000 (Tables 2, 4).

A VAE over (s_t, s_{t+1}) whose latent is the action: the encoder q(z|s,s') gives Gaussian action
logits, the decoder p(s'|z,s) predicts the next state. Loss (GIRIL ``vae.py``, seed 000 SPEC row)::

    loss = 255²·mean((ŝ' − s'/255)²) + β·KL(q(z|s,s') ‖ N(0, I)) + λ_action·CE(z, a_E)

with the KL summed over batch and latent dims, CE on the *sampled* z, β = 1, λ_action = 100
(frames) and Adam 3e-5, batch 32, the same pair subsampling and epochs as vPERL.

Reward (GIRIL ``calculate_intrinsic_reward``): the next-state prediction error given the agent's
*own* action, ``mean((decoder(onehot(a_t), s_t) − s_{t+1})²)`` per sample, on [0, 1] frames (or
normalised state vectors). The encoder is not used at reward time. ``reward_map(obs, next_obs,
actions)`` is the per-pixel error averaged over the 4 frames.

Networks. Frames: GIRIL's ``models/cnn.py`` — encoder 4 × [conv 3×3/2, BatchNorm, LeakyReLU]
(32, 32, 64, 64 ch; 84 -> 4, 1,024 features) on concat(s, s'), μ/logvar heads of width n_A;
decoder z -> Linear 64 -> Linear 1,024 -> (64, 4, 4) -> 4 × [ConvT 3×3/2, LeakyReLU]
(64, 64, 32, 32 ch; 4 -> 9 -> 19 -> 39 -> 79) -> ConvT 6×6 (-> 84, C ch) -> concat s -> conv 3×3
dilation 2 (-> C ch), linear output. State vectors (proposal: GIRIL's code only has the conv
model; seed 000 F.1 gives no GIRIL layers): encoder MLP 2d -> 64 -> 64 (LeakyReLU), decoder MLP
concat(z, s) -> 64 -> 64 -> d, α = 1 with MSE(z, a) for continuous actions as in vPERL.

GIRIL code quirks we do **not** copy (VPERL-NOTES §1, §6):

* (a) its demo saver pairs each action with the observation *after* the step (off by one);
  our Transitions hold (o_t, a_t, o_{t+1}) recorded before stepping.
* (b) its data loader subsamples states from the random offset but actions from offset 0
  (misaligned when o ≠ 0); we use one index set for (s_t, a_t, s_{t+1}).
* (c) its PPO buffer's ``next_obs`` aliases ``obs`` with a shifted index, so it scores (s_t, s_t);
  the finetune stage passes the real s_{t+1} (the ``terminal_observation`` at episode end).
* (d) ``reduction='mean'`` gives one scalar shared by all envs at a step; ours is per sample.
* (e) its reward filter runs across rollouts instead of time (a transposed buffer); the
  standardisation lives in the finetune stage (VecNormalize on reward).
* (f) the reward clamps raw frames to [−1, 1] before the MSE, nearly binarising them; we take
  the error on [0, 1] frames.
* The decoder's BatchNorm layers are defined but never applied in GIRIL; we do not build them.

Logged per epoch: loss, recon, kl, action, acc (discrete actions only).

Reference numbers (seed 000 Table 2, GIRIL): KungFuMaster 26,742.6; BattleZone 7,372.8;
Centipede 11,446.5; Seaquest 624.8; Qbert 13,070.3; Breakout 430.3; BeamRider 1,599.5;
SpaceInvaders 556.6. Table 4: InvertedPendulum 993.2, InvertedDoublePendulum 9,184.5.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from pydantic import Field
from torch import nn

from demoflow.rewards.base import DataSpec, register_learner
from demoflow.rewards.losses import (
    action_accuracy,
    action_loss,
    prediction_error,
    recon_loss,
    reparameterise,
    standard_normal_kl,
)
from demoflow.rewards.nets import LEAKY_SLOPE, ConvEncoder, GaussianHeads, mlp, xavier_init
from demoflow.rewards.training import Batch, DemoRewardLearner, TrainConfig


class GIRILConfig(TrainConfig):
    """GIRIL hyper-parameters (GIRIL ``scripts/train_reward_module.sh``; seed 000 SPEC row)."""

    alpha: float | None = Field(
        None, ge=0, description="λ_action; None = 100 for frames (GIRIL), 1 for state vectors (as vPERL F.1)")
    beta: float = Field(1.0, ge=0, description="KL weight (GIRIL kld_loss_beta = 1)")
    mlp_hidden: int = Field(64, ge=1, description="state vectors: width of the MLP encoder/decoder layers (proposal)")


class GIRILFrameDecoder(nn.Module):
    """GIRIL's ``cnn.Decoder``: (z, s) -> ŝ', generalised from 84×84 to any frame size ≥ 31.

    Shapes:
        forward(z, s): z (B, z_dim), s (B, C, H, W) -> ŝ' (B, C, H, W).
    """

    def __init__(self, z_dim: int, channels: int, hw: tuple[int, int], hidden: int = 64) -> None:
        super().__init__()
        h4, w4 = ConvEncoder.sizes_for(hw)[-1]
        self.start = (64, h4, w4)
        lrelu = lambda: nn.LeakyReLU(LEAKY_SLOPE)  # noqa: E731
        self.linear = nn.Sequential(nn.Linear(z_dim, hidden), lrelu(), nn.Linear(hidden, 64 * h4 * w4), lrelu())
        layers: list[nn.Module] = []
        h, w = h4, w4
        for cin, cout in ((64, 64), (64, 64), (64, 32), (32, 32)):
            layers += [nn.ConvTranspose2d(cin, cout, 3, stride=2), lrelu()]
            h, w = 2 * h + 1, 2 * w + 1
        # the output transposed conv closes the gap to the frame size (6×6 for 84: 79 -> 84)
        layers.append(nn.ConvTranspose2d(32, channels, (hw[0] - h + 1, hw[1] - w + 1)))
        self.up = nn.Sequential(*layers)
        self.out = nn.Conv2d(2 * channels, channels, 3, dilation=2, padding=2)

    def forward(self, z: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
        x = self.up(self.linear(z).reshape(z.shape[0], *self.start))
        return self.out(torch.cat([x, s], dim=1))


class GIRILEncoder(nn.Module):
    """q(z|s,s'): GIRIL's conv encoder on concat(s, s') (frames) or an MLP on [s, s'] (vectors)."""

    def __init__(self, spec: DataSpec, hidden: int) -> None:
        super().__init__()
        self.image = spec.image
        if spec.image:
            c, h, w = spec.obs_shape
            self.body: nn.Module = ConvEncoder(2 * c, (h, w))
            features = self.body.out_features
        else:
            self.body = mlp([2 * spec.obs_shape[0], hidden, hidden], "leaky_relu", out_act="leaky_relu")
            features = hidden
        self.heads = GaussianHeads(features, spec.action_dim, stochastic=True)

    def forward(self, s: torch.Tensor, s_next: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, logvar = self.heads(self.body(torch.cat([s, s_next], dim=1)))
        return mu, logvar  # type: ignore[return-value]


class GIRILVectorDecoder(nn.Module):
    """p(s'|z,s) for state vectors: MLP concat(z, s) -> hidden -> hidden -> d (proposal)."""

    def __init__(self, spec: DataSpec, hidden: int) -> None:
        super().__init__()
        d = spec.obs_shape[0]
        self.body = mlp([spec.action_dim + d, hidden, hidden, d], "leaky_relu")

    def forward(self, z: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
        return self.body(torch.cat([z, s], dim=1))


@register_learner
class GIRIL(DemoRewardLearner):
    """GIRIL (Yu et al. 2020) without its code quirks; see the module docstring."""

    name = "giril"
    Config = GIRILConfig
    uses_actions = True
    has_reward_map = True

    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        if spec.image:
            c, h, w = spec.obs_shape
            decoder: nn.Module = GIRILFrameDecoder(spec.action_dim, c, (h, w))
        else:
            decoder = GIRILVectorDecoder(spec, self.config.mlp_hidden)
        mods = nn.ModuleDict({"encoder": GIRILEncoder(spec, self.config.mlp_hidden), "decoder": decoder})
        xavier_init(mods)
        self.extra["alpha"] = self.alpha(spec)
        return mods

    def alpha(self, spec: DataSpec | None = None) -> float:
        spec = spec or self.spec
        return float(self.config.alpha) if self.config.alpha is not None else (100.0 if spec.image else 1.0)

    def _action_code(self, actions: torch.Tensor) -> torch.Tensor:
        return F.one_hot(actions, self.spec.n_actions).float() if self.spec.discrete else actions

    def _loss(self, batch: Batch) -> dict[str, torch.Tensor]:
        s, a, s_next = batch
        mu, logvar = self.net["encoder"](s, s_next)
        z = reparameterise(mu, logvar)
        recon = recon_loss(self.net["decoder"](z, s), s_next, pixel_scale=self.spec.image)
        kl = standard_normal_kl(mu, logvar)
        act = action_loss(z, a, self.spec.discrete)
        loss = recon + self.config.beta * kl + self.alpha() * act
        out = {"loss": loss, "recon": recon, "kl": kl, "action": act}
        if self.spec.discrete:
            out["acc"] = action_accuracy(z, a)
        return out

    def _predict(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.net["decoder"](self._action_code(actions), obs)

    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        return prediction_error(self._predict(obs, actions), next_obs)

    def _reward_map(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        err = (self._predict(obs, actions) - next_obs).pow(2)
        return err.mean(dim=1) if self.spec.image else err
