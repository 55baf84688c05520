"""Small network pieces shared by the reward learners (stems, GIRIL's conv encoder, MLPs, init)."""

from __future__ import annotations

from typing import Sequence

import torch
import torch.nn.functional as F
from torch import nn

LEAKY_SLOPE = 0.01  # PyTorch's default LeakyReLU slope, as GIRIL uses


def activation(name: str) -> nn.Module:
    """An activation module by name: none, relu, leaky_relu, tanh."""
    table = {"none": nn.Identity, "relu": nn.ReLU, "leaky_relu": lambda: nn.LeakyReLU(LEAKY_SLOPE), "tanh": nn.Tanh}
    if name not in table:
        raise ValueError(f"unknown activation {name!r}; choose one of {sorted(table)}")
    return table[name]()


def mlp(sizes: Sequence[int], act: str, out_act: str = "none") -> nn.Sequential:
    """Linear layers ``sizes[0] -> ... -> sizes[-1]`` with ``act`` between them."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        layers.append(activation(act if i < len(sizes) - 2 else out_act))
    return nn.Sequential(*layers)


class SameConv1d(nn.Conv1d):
    """Stride-1 Conv1d whose output keeps the input length by padding ``kernel − 1`` zeros on the
    RIGHT (for kernel 2: one zero), i.e. ``y[i] = Σ_j w[j]·x[i + j]``.

    This is what ``padding="same"`` does for even kernels in PyTorch, written out so the side is
    explicit and no per-call warning is raised (seed 000 F.1: "feature map size unchanged").
    """

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int = 2, bias: bool = True) -> None:
        super().__init__(in_channels, out_channels, kernel_size, stride=1, padding=0, bias=bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(F.pad(x, (0, self.kernel_size[0] - 1)))


def conv_out(n: int, kernel: int, stride: int = 1, padding: int = 0) -> int:
    """Output length of a convolution along one axis."""
    return (n + 2 * padding - kernel) // stride + 1


def output_padding(n_in: int, kernel: int, stride: int) -> int:
    """``output_padding`` that makes ConvTranspose(kernel, stride) invert conv_out(n_in) exactly."""
    return (n_in - kernel) % stride


def xavier_init(module: nn.Module) -> None:
    """Xavier-uniform weights and zero biases for every conv/linear (GIRIL ``models/cnn.py``)."""
    for m in module.modules():
        if isinstance(m, (nn.Conv1d, nn.Conv2d, nn.ConvTranspose1d, nn.ConvTranspose2d, nn.Linear)):
            nn.init.xavier_uniform_(m.weight)
            if m.bias is not None:
                nn.init.zeros_(m.bias)


# Small-map stems (VPERL-NOTES §2, §10.4): both take 84 -> 20; a 3×3 valid conv then gives 18.
#   conv8s4: one 8×8 stride-4 conv, 32 channels, ReLU (default, proposal)
#   giril:   two 3×3 stride-2 convs, 32 channels, LeakyReLU (closer to GIRIL's own encoder)
STEMS = {"conv8s4": [(8, 4)], "giril": [(3, 2), (3, 2)]}
STEM_ACT = {"conv8s4": "relu", "giril": "leaky_relu"}
STEM_CHANNELS = 32


def stem_sizes(kind: str, hw: tuple[int, int]) -> list[tuple[int, int]]:
    """Spatial sizes [input, after conv 1, ...] through a stem."""
    sizes = [hw]
    for k, s in STEMS[kind]:
        h, w = sizes[-1]
        sizes.append((conv_out(h, k, s), conv_out(w, k, s)))
    return sizes


def make_stem(kind: str, in_channels: int) -> nn.Sequential:
    """The Small stem: frames (B, in_channels, H, W) -> (B, 32, h, w)."""
    layers: list[nn.Module] = []
    ch = in_channels
    for k, s in STEMS[kind]:
        layers += [nn.Conv2d(ch, STEM_CHANNELS, k, stride=s), activation(STEM_ACT[kind])]
        ch = STEM_CHANNELS
    return nn.Sequential(*layers)


def make_stem_transpose(kind: str, hw: tuple[int, int]) -> nn.Sequential:
    """Mirror of :func:`make_stem` (32 -> 32 channels) that restores the input size ``hw`` exactly."""
    sizes = stem_sizes(kind, hw)
    layers: list[nn.Module] = []
    for i, (k, s) in reversed(list(enumerate(STEMS[kind]))):
        (h_in, w_in) = sizes[i]
        op = (output_padding(h_in, k, s), output_padding(w_in, k, s))
        layers += [nn.ConvTranspose2d(STEM_CHANNELS, STEM_CHANNELS, k, stride=s, output_padding=op), nn.LeakyReLU(LEAKY_SLOPE)]
    return nn.Sequential(*layers)


class ConvEncoder(nn.Module):
    """GIRIL's frame encoder (``models/cnn.py`` Encoder): 4 × [conv 3×3 stride 2, BatchNorm, LeakyReLU].

    Channels 32, 32, 64, 64; 84×84 -> 41 -> 20 -> 9 -> 4, flattened to 1,024 features.

    Shapes:
        forward(x): (B, in_channels, H, W) -> (B, out_features).
    """

    CHANNELS = (32, 32, 64, 64)

    @classmethod
    def sizes_for(cls, hw: tuple[int, int]) -> list[tuple[int, int]]:
        """Spatial sizes [input, after conv 1, ..., after conv 4]."""
        sizes = [hw]
        for _ in cls.CHANNELS:
            h, w = sizes[-1]
            sizes.append((conv_out(h, 3, 2), conv_out(w, 3, 2)))
        if min(sizes[-1]) < 1:
            raise ValueError(f"frames of {hw[0]}×{hw[1]} are too small for 4 stride-2 convs (need at least 31×31)")
        return sizes

    def __init__(self, in_channels: int, hw: tuple[int, int]) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        ch, self.sizes = in_channels, self.sizes_for(hw)
        for out in self.CHANNELS:
            layers += [nn.Conv2d(ch, out, 3, stride=2), nn.BatchNorm2d(out), nn.LeakyReLU(LEAKY_SLOPE)]
            ch = out
        self.body = nn.Sequential(*layers)
        self.out_features = ch * self.sizes[-1][0] * self.sizes[-1][1]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x).flatten(1)


class GaussianHeads(nn.Module):
    """μ and logvar linear heads (GIRIL ``vae.py``); ``stochastic=False`` builds μ only."""

    def __init__(self, in_features: int, out_features: int, stochastic: bool = True) -> None:
        super().__init__()
        self.mu = nn.Linear(in_features, out_features)
        self.logvar = nn.Linear(in_features, out_features) if stochastic else None

    def forward(self, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        return self.mu(h), (self.logvar(h) if self.logvar is not None else None)
