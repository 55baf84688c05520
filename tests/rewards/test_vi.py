"""Exact tests of the value-iteration and inverse value-iteration recurrences (hand-computed)."""

from __future__ import annotations

import pytest
import torch
from torch import nn

from demoflow.rewards.nets import SameConv1d
from demoflow.rewards.vi import InverseValueIteration, ValueIteration


def _set(conv: nn.Module, *kernels: list) -> None:
    """Set a 1-input-channel (transposed) conv's kernels, one per output channel."""
    with torch.no_grad():
        w = torch.tensor(kernels, dtype=torch.float32)
        if isinstance(conv, (nn.ConvTranspose1d, nn.ConvTranspose2d)):
            conv.weight.copy_(w.unsqueeze(0))  # (in=1, out, *k)
        else:
            conv.weight.copy_(w.unsqueeze(1))  # (out, in=1, *k)


def test_same_conv1d_pads_one_zero_on_the_right():
    conv = SameConv1d(1, 1, 2, bias=False)
    _set(conv, [2.0, 10.0])
    y = conv(torch.tensor([[[1.0, 2.0, 3.0]]]))
    # y[i] = 2·x[i] + 10·x[i+1], x[3] = 0
    assert y.tolist() == [[[22.0, 34.0, 6.0]]]


def test_vi_1d_hand_computed():
    vi = ValueIteration(dims=1, k=3, l_q=2)
    _set(vi.q_r, [1.0, 0.0], [0.0, 1.0])   # ch0 = R[i], ch1 = R[i+1] (zero past the end)
    _set(vi.q_v, [0.5, 0.0], [0.0, 0.0])   # ch0 += 0.5·V[i]
    r = torch.tensor([[[-1.0, 2.0, -3.0]]])
    values = [v.squeeze().tolist() for v in vi.iterate(r)]
    # V1 = max([-1, 2, -3], [2, -3, 0]) = [2, 2, 0]
    # V2 = max([-1+1, 2+1, -3+0], [2, -3, 0]) = [2, 3, 0]
    # V3 = max([-1+1, 2+1.5, -3+0], [2, -3, 0]) = [2, 3.5, 0]
    assert values == [[2.0, 2.0, 0.0], [2.0, 3.0, 0.0], [2.0, 3.5, 0.0]]
    assert vi(r).squeeze().tolist() == [2.0, 3.5, 0.0]


def test_vi_2d_hand_computed():
    vi = ValueIteration(dims=2, k=2, l_q=2)
    centre = [[0, 0, 0], [0, 1.0, 0], [0, 0, 0]]
    down_right = [[0, 0, 0], [0, 0, 0], [0, 0, 1.0]]  # y[i, j] = x[i+1, j+1]
    _set(vi.q_r, centre, down_right)
    _set(vi.q_v, [[0, 0, 0], [0, 0.5, 0], [0, 0, 0]], [[0, 0, 0]] * 3)
    r = torch.arange(1.0, 10.0).reshape(1, 1, 3, 3)
    v1, v2 = (v.squeeze().tolist() for v in vi.iterate(r))
    assert v1 == [[5, 6, 3], [8, 9, 6], [7, 8, 9]]
    # Q2 ch0 = R + 0.5·V1 = [[3.5, 5, 4.5], [8, 9.5, 9], [10.5, 12, 13.5]]; ch1 = [[5, 6, 0], [8, 9, 0], [0, 0, 0]]
    assert v2 == [[5, 6, 4.5], [8, 9.5, 9], [10.5, 12, 13.5]]


@pytest.mark.parametrize("dims", [1, 2])
@pytest.mark.parametrize("k", [1, 3, 10])
def test_vi_is_exactly_k_convolutions_over_r_and_v(dims, k):
    """VI_K equals K applications of ONE conv over the 2-channel map [R, V] (V_0 = 0), then max."""
    torch.manual_seed(0)
    vi = ValueIteration(dims=dims, k=k, l_q=5).double()  # float64: no near-ties flipping the max
    with torch.no_grad():
        vi.q_v.weight.normal_(std=0.3)  # make W_v matter
    shape = (3, 1, 7, 6) if dims == 2 else (3, 1, 9)
    r = torch.randn(shape, dtype=torch.float64)
    joint = torch.cat([vi.q_r.weight, vi.q_v.weight], dim=1)  # (l_q, 2, *k)
    calls = 0

    def conv_rv(x):
        nonlocal calls
        calls += 1
        if dims == 2:
            return nn.functional.conv2d(x, joint, padding=1)
        return nn.functional.conv1d(nn.functional.pad(x, (0, 1)), joint)

    v = torch.zeros_like(r)
    for _ in range(k):
        v = conv_rv(torch.cat([r, v], dim=1)).amax(dim=1, keepdim=True)
    assert calls == k
    torch.testing.assert_close(vi(r), v, rtol=1e-10, atol=1e-10)
    assert vi(r).shape == r.shape


def test_inverse_vi_1d_hand_computed():
    ivi = InverseValueIteration(dims=1, k=2, l_q=2)
    _set(ivi.u_v, [1.0, 0.0], [0.0, 1.0])   # transposed: ch0 = V'[j], ch1 = V'[j-1] (cropped to d)
    _set(ivi.u_r, [0.5, 0.0], [0.0, 0.5])
    v = torch.tensor([[[3.0, -2.0, 1.0]]])
    r1, r2 = (x.squeeze().tolist() for x in ivi.iterate(v))
    # R'1 = max([3, -2, 1], [0, 3, -2]) = [3, 3, 1]
    assert r1 == [3.0, 3.0, 1.0]
    # R'2 = max([3, -2, 1] + 0.5·[3, 3, 1], [0, 3, -2] + 0.5·[0, 3, 3]) = max([4.5, -0.5, 1.5], [0, 4.5, -0.5])
    assert r2 == [4.5, 4.5, 1.5]


def test_inverse_vi_2d_hand_computed():
    ivi = InverseValueIteration(dims=2, k=2, l_q=2)
    centre = [[0, 0, 0], [0, 1.0, 0], [0, 0, 0]]
    # transposed conv, stride 1, padding 1: out[i, j] = Σ w[a, b]·in[i+1-a, j+1-b]; w[0, 0] -> in[i+1, j+1]
    up_left = [[1.0, 0, 0], [0, 0, 0], [0, 0, 0]]
    _set(ivi.u_v, centre, up_left)
    _set(ivi.u_r, [[0, 0, 0], [0, 0.5, 0], [0, 0, 0]], [[0, 0, 0]] * 3)
    v = torch.arange(1.0, 10.0).reshape(1, 1, 3, 3)
    r1, r2 = (x.squeeze().tolist() for x in ivi.iterate(v))
    assert r1 == [[5, 6, 3], [8, 9, 6], [7, 8, 9]]
    assert r2 == [[5, 6, 4.5], [8, 9.5, 9], [10.5, 12, 13.5]]


@pytest.mark.parametrize("dims", [1, 2])
def test_inverse_vi_deconvolution_is_the_adjoint_of_the_vi_convolution(dims):
    """<conv(x), y> = <convT(y), x> with the same kernel: the 1-D crop keeps the right side."""
    torch.manual_seed(1)
    vi, ivi = ValueIteration(dims, 1, l_q=1), InverseValueIteration(dims, 1, l_q=1)
    with torch.no_grad():
        ivi.u_v.weight.copy_(vi.q_r.weight.transpose(0, 1))
    shape = (2, 1, 5, 4) if dims == 2 else (2, 1, 7)
    x, y = torch.randn(shape), torch.randn(shape)
    lhs = (vi.q_r(x) * y).sum()
    rhs = (ivi._transposed(ivi.u_v, y) * x).sum()
    torch.testing.assert_close(lhs, rhs, rtol=1e-5, atol=1e-5)


def test_iterate_weights_start_small():
    torch.manual_seed(0)
    vi, ivi = ValueIteration(2, 10), InverseValueIteration(2, 10)
    assert vi.q_v.weight.std() < 0.02 and ivi.u_r.weight.std() < 0.02
    assert vi.q_r.bias is None and ivi.u_v.bias is None


def test_invalid_arguments():
    with pytest.raises(ValueError):
        ValueIteration(3, 2)
    with pytest.raises(ValueError):
        InverseValueIteration(2, 0)
