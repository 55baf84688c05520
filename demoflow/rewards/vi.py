"""Value iteration (VIN) and inverse value iteration blocks, 2-D (Atari) and 1-D (state vectors).

Isolated in one module so the recurrence can be swapped (VPERL-NOTES §10.6) without touching the
learners. Both blocks keep the spatial size of their input.

Value iteration, VI_K (Tamar et al. 2016; seed 000 §3, Fig. 2; VPERL-NOTES §2)::

    Q_1 = W_r ⋆ R                       V_1 = max_c Q_1
    Q_k = W_r ⋆ R + W_v ⋆ V_{k-1}       V_k = max_c Q_k          k = 2..K

i.e. one convolution over the two-channel map [R, V] to ``l_q`` channels, *tied* across the K
iterations, then a max over the channel axis. Exactly K Q convolutions are applied (the VIN
references run K+1 because they read a final Q at the agent's position; vPERL reads V* = V_K).
``W_r ⋆ R`` does not change between iterations, so it is computed once.

Inverse value iteration, invVI_K (seed 000 §3 "recurrently apply a deconvolutional layer Q' for K
times on the value to obtain the reward map R'"; our reading, VPERL-NOTES §3)::

    R'_1 = max_c (U_v ⊛ V')             R'_k = max_c (U_v ⊛ V' + U_r ⊛ R'_{k-1})

with ⊛ a stride-1 transposed convolution: VIN with the roles swapped, V' fixed and R' iterating.

Kernels: 2-D, 3×3 with padding 1. 1-D, kernel 2 with 'same' padding, which PyTorch (and we) put
as one zero on the *right*: ``y[i] = w[0]·x[i] + w[1]·x[i+1]``. The 1-D transposed conv has no
padding and its output (length d+1) is cropped to the first d entries, which makes it exactly the
adjoint of the 'same' convolution: ``x̂[j] = w[0]·y[j] + w[1]·y[j-1]``.

Initialisation (VPERL-NOTES §2, proposal): Xavier-uniform for the weights acting on the fixed
input (W_r, U_v); N(0, 0.01²) for the ones acting on the iterate (W_v, U_r), as VIN does, so the
iterate cannot blow up over 10 iterations. No biases (VIN's q has none).
"""

from __future__ import annotations

import torch
from torch import nn

from demoflow.rewards.nets import SameConv1d


def _conv(dims: int, out_channels: int) -> nn.Module:
    if dims == 2:
        return nn.Conv2d(1, out_channels, kernel_size=3, padding=1, bias=False)
    return SameConv1d(1, out_channels, kernel_size=2, bias=False)


def _deconv(dims: int, out_channels: int) -> nn.Module:
    if dims == 2:
        return nn.ConvTranspose2d(1, out_channels, kernel_size=3, stride=1, padding=1, bias=False)
    return nn.ConvTranspose1d(1, out_channels, kernel_size=2, stride=1, padding=0, bias=False)


def _check_dims(dims: int, k: int, l_q: int) -> None:
    if dims not in (1, 2):
        raise ValueError(f"dims must be 1 or 2, got {dims}")
    if k < 1 or l_q < 1:
        raise ValueError(f"need k >= 1 and l_q >= 1, got k={k}, l_q={l_q}")


class ValueIteration(nn.Module):
    """VI_K: K tied-weight Q convolutions over [R, V], V = max over channels.

    Args:
        dims: 2 for (B, 1, H, W) maps (3×3 kernels), 1 for (B, 1, d) maps (kernel 2, 'same').
        k: number of iterations K (= number of Q convolutions).
        l_q: Q channels (VIN default 10).

    Shapes:
        forward(R): R (B, 1, *S) -> V_K (B, 1, *S).
    """

    def __init__(self, dims: int, k: int, l_q: int = 10) -> None:
        super().__init__()
        _check_dims(dims, k, l_q)
        self.dims, self.k = dims, k
        self.q_r = _conv(dims, l_q)  # W_r: acts on the reward map R
        self.q_v = _conv(dims, l_q)  # W_v: acts on the previous value map V_{k-1}
        self.reset_parameters()

    def reset_parameters(self) -> None:
        nn.init.xavier_uniform_(self.q_r.weight)
        nn.init.normal_(self.q_v.weight, mean=0.0, std=0.01)

    def forward(self, r: torch.Tensor) -> torch.Tensor:
        return self.iterate(r)[-1]

    def iterate(self, r: torch.Tensor) -> list[torch.Tensor]:
        """All value maps [V_1, ..., V_K], each (B, 1, *S)."""
        qr = self.q_r(r)
        v = qr.amax(dim=1, keepdim=True)
        values = [v]
        for _ in range(self.k - 1):
            v = (qr + self.q_v(v)).amax(dim=1, keepdim=True)
            values.append(v)
        return values


class InverseValueIteration(nn.Module):
    """invVI_K: K tied-weight transposed convolutions; V' is fixed, R' iterates.

    Args:
        dims: 2 for (B, 1, H, W) maps (3×3, padding 1), 1 for (B, 1, d) maps (kernel 2, cropped).
        k: number of iterations K.
        l_q: channels of each transposed convolution before the max.

    Shapes:
        forward(V'): V' (B, 1, *S) -> R'_K (B, 1, *S).
    """

    def __init__(self, dims: int, k: int, l_q: int = 10) -> None:
        super().__init__()
        _check_dims(dims, k, l_q)
        self.dims, self.k = dims, k
        self.u_v = _deconv(dims, l_q)  # U_v: acts on the fixed value map V'
        self.u_r = _deconv(dims, l_q)  # U_r: acts on the previous reward map R'_{k-1}
        self.reset_parameters()

    def reset_parameters(self) -> None:
        nn.init.xavier_uniform_(self.u_v.weight)
        nn.init.normal_(self.u_r.weight, mean=0.0, std=0.01)

    def _transposed(self, layer: nn.Module, x: torch.Tensor) -> torch.Tensor:
        # (not `_apply`: that name is nn.Module's own hook for .to()/.cuda())
        y = layer(x)
        return y[..., : x.shape[-1]] if self.dims == 1 else y

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        return self.iterate(v)[-1]

    def iterate(self, v: torch.Tensor) -> list[torch.Tensor]:
        """All reward maps [R'_1, ..., R'_K], each (B, 1, *S)."""
        uv = self._transposed(self.u_v, v)
        r = uv.amax(dim=1, keepdim=True)
        rewards = [r]
        for _ in range(self.k - 1):
            r = (uv + self._transposed(self.u_r, r)).amax(dim=1, keepdim=True)
            rewards.append(r)
        return rewards
