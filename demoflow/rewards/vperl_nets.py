"""vPERL's networks (seed 000 §3, Fig. 2; layer lists in VPERL-NOTES §2–§4, §7).

* :class:`ActionBackTracing` q_φ(z|s,s') = f_a(VI_K(f_R(s,s'))): the reward map R = f_R(x),
  value iteration to V*, then Gaussian heads for z. VIN reuses it with x = s alone.
* :class:`Transition` p_θ(s'|z,s) = f_s'(invVI_K(f_V'(s,z))).
* :class:`Prior` p_θ(z|s): GIRIL's conv encoder on s (frames) or an MLP (vectors).

Frames: Large keeps 84×84 maps (3×3 convs, padding 1); Small works on 18×18 maps (a stem to 20×20,
then a 3×3 valid conv). Vectors (seed 000 F.1): the state is a 1-D signal of length d, every conv
is a kernel-2 Conv1d with 'same' padding and the map size stays d. No BatchNorm on the f_R path,
so the PPO-time reward does not depend on batch statistics.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from demoflow.rewards.base import DataSpec
from demoflow.rewards.nets import (
    LEAKY_SLOPE,
    SameConv1d,
    STEM_CHANNELS,
    ConvEncoder,
    GaussianHeads,
    activation,
    make_stem,
    make_stem_transpose,
    stem_sizes,
    xavier_init,
)
from demoflow.rewards.vi import InverseValueIteration, ValueIteration


class Arch:
    """Resolved architecture choices (from a learner config) plus the data they apply to.

    Args:
        spec: the fitted data description.
        size: "large" (maps = frame size) or "small" (maps = stem output − 2); frames only.
        stem: Small stem kind, "conv8s4" or "giril"; frames only.
        k: VI / inverse-VI iterations K.
        l_h: channels of the h conv (and of f_V''s state branch).
        l_q: channels of each (inverse) VI convolution before the max.
    """

    def __init__(self, spec: DataSpec, size: str = "small", stem: str = "conv8s4", k: int = 10, l_h: int = 150,
                 l_q: int = 10) -> None:
        self.spec, self.size, self.stem, self.k, self.l_h, self.l_q = spec, size, stem, k, l_h, l_q
        self.dims = 2 if spec.image else 1
        if spec.image:
            c, h, w = spec.obs_shape
            self.channels, self.hw = c, (h, w)
            if size == "large":
                self.map_shape: tuple[int, ...] = (h, w)
            else:
                sh, sw = stem_sizes(stem, (h, w))[-1]
                self.map_shape = (sh - 2, sw - 2)
                if min(self.map_shape) < 1:
                    raise ValueError(f"frames of {h}×{w} are too small for the Small stem")
        else:
            self.channels, self.hw = 1, None
            self.map_shape = spec.obs_shape

    @property
    def map_numel(self) -> int:
        return math.prod(self.map_shape)


class RewardMapNet(nn.Module):
    """f_R: input x -> reward map R, (B, 1, *map_shape).

    Frames: [stem (Small)] -> h (3×3 conv to l_h, bias) -> [optional activation] -> r (1×1 conv
    to 1 channel, no bias). VIN has no nonlinearity between h and r, so f_R is in effect one
    convolutional layer (seed 000 §3: "f_R is a convolutional layer"). Vectors: h and r are
    kernel-2 'same' Conv1d layers (seed 000 F.1).
    """

    def __init__(self, arch: Arch, in_channels: int, fr_activation: str = "none") -> None:
        super().__init__()
        if arch.dims == 2:
            small = arch.size == "small"
            self.stem = make_stem(arch.stem, in_channels) if small else nn.Identity()
            self.h = nn.Conv2d(STEM_CHANNELS if small else in_channels, arch.l_h, 3, padding=0 if small else 1)
            self.r = nn.Conv2d(arch.l_h, 1, 1, bias=False)
        else:
            self.stem = nn.Identity()
            self.h = SameConv1d(in_channels, arch.l_h, 2)
            self.r = SameConv1d(arch.l_h, 1, 2, bias=False)
        self.act = activation(fr_activation)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.r(self.act(self.h(self.stem(x))))


class ActionBackTracing(nn.Module):
    """q_φ(z|x) = f_a(VI_K(f_R(x))) with Gaussian (or deterministic) heads.

    Args:
        arch: resolved architecture.
        in_channels: channels of x: 2C for vPERL's concat(s, s'), C for VIN's s (vectors: 2 or 1).
        z_dim: latent width (n_A, or the action dimension).
        fa_hidden: width of f_a's hidden layer (seed 000 F.1: 32).
        stochastic: build the logvar head (vPERL) or not (deterministic ablations, VIN).

    Shapes:
        forward(x) -> (R (B,1,*S), V* (B,1,*S), μ (B,z_dim), logvar (B,z_dim) or None).
    """

    def __init__(self, arch: Arch, in_channels: int, z_dim: int, fa_hidden: int = 32, stochastic: bool = True,
                 fr_activation: str = "none") -> None:
        super().__init__()
        self.fr = RewardMapNet(arch, in_channels, fr_activation)
        self.vi = ValueIteration(arch.dims, arch.k, arch.l_q)
        self.fa = nn.Sequential(nn.Flatten(1), nn.Linear(arch.map_numel, fa_hidden), nn.LeakyReLU(LEAKY_SLOPE))
        self.heads = GaussianHeads(fa_hidden, z_dim, stochastic)
        xavier_init(self)
        self.vi.reset_parameters()

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]:
        r = self.fr(x)
        v = self.vi(r)
        mu, logvar = self.heads(self.fa(v))
        return r, v, mu, logvar


class Transition(nn.Module):
    """p_θ(s'|z,s) = f_s'(invVI_K(f_V'(s, z))) (VPERL-NOTES §3, §7; layers are proposals).

    Frames: f_V' has a state branch (Large: 3×3 conv C->l_h; Small: stem + 3×3 valid conv, own
    weights) and an action branch (z -> 64 -> map), concatenated and mixed by a 1×1 conv into V'.
    invVI gives R'; f_s' decodes R' to the next frame stack (Large: three 3×3 convs; Small: the
    mirrored transposed stem). Outputs are linear and predict frames on the [0, 1] scale.
    Vectors: state branch kernel-2 conv 1->l_h, action branch Linear z->d, 1×1 conv -> V',
    invVI, then kernel-2 conv 1->32 and 1×1 conv 32->1.

    Args:
        arch: resolved architecture.
        z_dim: latent width.
        out_channels: predicted frames (C for the full stack, 1 for only the newest frame).
        skip: concatenate s before the output conv (GIRIL's decoder does; off = paper formula).

    Shapes:
        forward(s, z): s (B, C, H, W) or (B, d), z (B, z_dim) -> ŝ' (B, out_channels, H, W) or (B, d).
    """

    def __init__(self, arch: Arch, z_dim: int, out_channels: int | None = None, skip: bool = False) -> None:
        super().__init__()
        self.arch, self.skip = arch, skip
        lrelu = lambda: nn.LeakyReLU(LEAKY_SLOPE)  # noqa: E731
        if arch.dims == 2:
            c = arch.channels
            out_channels = out_channels or c
            if arch.size == "small":
                self.state = nn.Sequential(make_stem(arch.stem, c), nn.Conv2d(STEM_CHANNELS, arch.l_h, 3), lrelu())
                self.decode = nn.Sequential(nn.ConvTranspose2d(1, 32, 3), lrelu(), make_stem_transpose(arch.stem, arch.hw))
            else:
                self.state = nn.Sequential(nn.Conv2d(c, arch.l_h, 3, padding=1), lrelu())
                self.decode = nn.Sequential(nn.Conv2d(1, 32, 3, padding=1), lrelu(), nn.Conv2d(32, 32, 3, padding=1), lrelu())
            self.action = nn.Sequential(nn.Linear(z_dim, 64), lrelu(), nn.Linear(64, arch.map_numel))
            self.value = nn.Conv2d(arch.l_h + 1, 1, 1)
            self.out = nn.Conv2d(32 + (c if skip else 0), out_channels, 3, padding=1)
        else:
            self.state = nn.Sequential(SameConv1d(1, arch.l_h, 2), lrelu())
            self.action = nn.Linear(z_dim, arch.map_numel)
            self.value = nn.Conv1d(arch.l_h + 1, 1, 1)
            self.decode = nn.Sequential(SameConv1d(1, 32, 2), lrelu())
            self.out = nn.Conv1d(32 + (1 if skip else 0), 1, 1)
        self.invvi = InverseValueIteration(arch.dims, arch.k, arch.l_q)
        xavier_init(self)
        self.invvi.reset_parameters()

    def value_map(self, s: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """V' = f_V'(s, z), (B, 1, *map_shape)."""
        x = s if self.arch.dims == 2 else s.unsqueeze(1)
        a = self.action(z).reshape(z.shape[0], 1, *self.arch.map_shape)
        return self.value(torch.cat([self.state(x), a], dim=1))

    def forward(self, s: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        r = self.invvi(self.value_map(s, z))
        h = self.decode(r)
        if self.skip:
            h = torch.cat([h, s if self.arch.dims == 2 else s.unsqueeze(1)], dim=1)
        out = self.out(h)
        return out if self.arch.dims == 2 else out.squeeze(1)


class Prior(nn.Module):
    """p_θ(z|s), a diagonal Gaussian (VPERL-NOTES §4).

    Frames: GIRIL's encoder on s (4 × [conv 3×3/2, BatchNorm, LeakyReLU], 84 -> 4, 1,024
    features); BatchNorm is harmless here because the prior is not run at PPO time. Vectors: MLP
    d -> 32 (LeakyReLU). Then Linear heads for μ_p and logvar_p.

    Shapes:
        forward(s) -> (μ_p (B, z_dim), logvar_p (B, z_dim)).
    """

    def __init__(self, arch: Arch, z_dim: int, hidden: int = 32) -> None:
        super().__init__()
        if arch.dims == 2:
            self.body: nn.Module = ConvEncoder(arch.channels, arch.hw)
            features = self.body.out_features
        else:
            self.body = nn.Sequential(nn.Linear(arch.map_numel, hidden), nn.LeakyReLU(LEAKY_SLOPE))
            features = hidden
        self.heads = GaussianHeads(features, z_dim, stochastic=True)
        xavier_init(self)

    def forward(self, s: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mu, logvar = self.heads(self.body(s))
        return mu, logvar  # type: ignore[return-value]
