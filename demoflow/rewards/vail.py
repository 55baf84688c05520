"""VAIL: variational adversarial imitation learning (Peng et al. 2019), a seed 000 baseline.

GAIL with a variational information bottleneck on the discriminator: an encoder E(z|s, a) =
N(μ, σ²) and a classifier D(z) (the probability of AGENT, as in GAIL). The discriminator step
minimises::

    BCE(D(z_agent), 1) + BCE(D(z_expert), 0) + β·(E[KL(E(z|s,a) ‖ N(0, I))] − I_c)

with z sampled, the KL averaged over the agent and expert batches, and β updated by dual ascent
after every step, ``β ← max(0, β + β_step·(E[KL] − I_c))`` (Peng et al. Eq. 9–10; β_step = 1e-5,
β starts at 0). The information constraint I_c is 0.2 for frames (seed 000 F.2, the default of
Karnewar's implementation) and 0.5 for state vectors (F.1). The reward uses the encoder mean:
``r = −log D(μ(s, a))``. β is a buffer, saved with the weights.

Networks. State vectors: MLP encoder [d + |A|] -> hidden (tanh, as GAIL) -> μ, logvar
(``latent_dim``) and a linear D(z). Frames (seed 000 F.2: "an additional convolutional layer
(with a kernel size of 4) as the final convolutional layer to encode the latent variable"): GAIL's
frame trunk (84 -> 7×7×16), then conv 4×4 to 2·``latent_channels`` channels (7 -> 4) split into μ
and logvar (each ``latent_channels``×4×4, flattened), and a linear D(z).

Logged by ``update``: loss, bce, kl, beta, agent_acc, expert_acc, agent_reward, expert_reward.

Reference numbers (seed 000 Table 2, VAIL): KungFuMaster 11,751.2; BattleZone 14,222.7;
Centipede 3,936.1; Seaquest 476.1; Qbert 8,314.8; Breakout 370.6; BeamRider 1,710.8;
SpaceInvaders 646.2. Table 4: InvertedPendulum 520.1, InvertedDoublePendulum 539.8.
"""

from __future__ import annotations

import torch
from pydantic import Field
from torch import nn

from demoflow.rewards.adversarial import AdversarialConfig, AdversarialLearner, frame_trunk, trunk_size
from demoflow.rewards.base import DataSpec, register_learner
from demoflow.rewards.losses import reparameterise
from demoflow.rewards.nets import activation, mlp


class VAILConfig(AdversarialConfig):
    """VAIL: GAIL's fields plus the bottleneck."""

    info_constraint: float | None = Field(
        None, ge=0, description="I_c in nats; None = 0.2 for frames (seed 000 F.2), 0.5 for state vectors (F.1)")
    beta_init: float = Field(0.0, ge=0, description="initial Lagrange multiplier β (Peng et al.: 0)")
    beta_step: float = Field(1e-5, ge=0, description="dual-ascent step size for β (Peng et al.: 1e-5)")
    latent_dim: int = Field(32, ge=1, description="state vectors: bottleneck width (proposal)")
    latent_channels: int = Field(4, ge=1, description="frames: channels of the 4×4 conv latent (proposal)")


class _FrameEncoder(nn.Module):
    def __init__(self, in_channels: int, hw: tuple[int, int], latent_channels: int) -> None:
        super().__init__()
        self.trunk, layers = frame_trunk(in_channels)
        h, w = trunk_size(hw, layers)
        if min(h, w) < 4:
            raise ValueError(f"frames of {hw[0]}×{hw[1]} are too small for VAIL's 4×4 latent conv")
        self.latent = nn.Conv2d(16, 2 * latent_channels, 4)
        self.out_features = latent_channels * (h - 3) * (w - 3)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, logvar = self.latent(self.trunk(x)).chunk(2, dim=1)
        return mu.flatten(1), logvar.flatten(1)


class _VectorEncoder(nn.Module):
    def __init__(self, in_features: int, hidden: tuple[int, ...], act: str, latent_dim: int) -> None:
        super().__init__()
        self.body = nn.Sequential(mlp([in_features, *hidden], act), activation(act))
        self.mu = nn.Linear(hidden[-1], latent_dim)
        self.logvar = nn.Linear(hidden[-1], latent_dim)
        self.out_features = latent_dim

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.body(x)
        return self.mu(h), self.logvar(h)


@register_learner
class VAIL(AdversarialLearner):
    """VAIL discriminator reward, r = −log D(μ(s, a)) with D = P(agent)."""

    name = "vail"
    Config = VAILConfig
    config: VAILConfig

    def _build(self, spec: DataSpec) -> nn.ModuleDict:
        cfg = self.config
        if spec.image:
            enc: nn.Module = _FrameEncoder(self.input_channels(spec), spec.obs_shape[1:], cfg.latent_channels)
        else:
            enc = _VectorEncoder(self.input_width(spec), cfg.hidden, cfg.activation, cfg.latent_dim)
        mods = nn.ModuleDict({"encoder": enc, "disc": nn.Linear(enc.out_features, 1)})
        mods.register_buffer("beta", torch.tensor(float(cfg.beta_init)))
        self.extra["info_constraint"] = self.info_constraint(spec)
        return mods

    def info_constraint(self, spec: DataSpec | None = None) -> float:
        """Resolved I_c: the configured value, else 0.2 (frames) / 0.5 (state vectors)."""
        spec = spec or self.spec
        if self.config.info_constraint is not None:
            return float(self.config.info_constraint)
        return 0.2 if spec.image else 0.5

    @property
    def beta(self) -> float:
        return float(self.net.beta)

    def _logits(self, x: torch.Tensor, sample: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
        mu, logvar = self.net["encoder"](x)
        z = reparameterise(mu, logvar) if sample else mu
        kl = -0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp()).sum(dim=1)  # per sample, vs N(0, I)
        return self.net["disc"](z).squeeze(1), kl

    def _extra_loss(self, kl: torch.Tensor | None) -> torch.Tensor:
        return self.net.beta * (kl - self.info_constraint())

    def _after_step(self, kl: torch.Tensor | None) -> dict[str, float]:
        kl_value = float(kl.detach())
        self.net.beta.copy_(dual_ascent(self.beta, kl_value, self.info_constraint(), self.config.beta_step))
        return {"kl": kl_value, "beta": self.beta}


def dual_ascent(beta: float, kl: float, info_constraint: float, step: float) -> torch.Tensor:
    """One dual-ascent step on the bottleneck multiplier: max(0, β + step·(KL − I_c))."""
    return torch.tensor(max(0.0, beta + step * (kl - info_constraint)))
