"""The training protocol shared by the demo-trained learners (vPERL family, GIRIL, VIN).

Seed 000 §4.1 / F.1 and GIRIL's code (VPERL-NOTES §1):

* **pairs** (s_t, a_t, s_{t+1}) are kept every ``stride`` states (4 for Atari, 20 for state
  vectors), from one offset o ~ U{0..stride−1} drawn once with the seed ("we sampled a mini-batch
  of data every four states"); the stride picks *which* t are used, the transition stays one step.
  Positions count from each episode's first sample, so several episodes share the offset.
* **one epoch** is one shuffled pass over the kept pairs in batches of 32 with ``drop_last``, one
  Adam step per batch; 50,000 epochs by default.
"""

from __future__ import annotations

import abc
import time
from typing import Any, NamedTuple

import numpy as np
import torch
from pydantic import Field

from demoflow.data.types import Transitions
from demoflow.errors import DataError
from demoflow.rewards.base import BaseRewardLearner, LearnerConfig, ProgressFn


class TrainConfig(LearnerConfig):
    """Optimisation settings shared by demo-trained learners (seed 000 §4.1, F.1)."""

    epochs: int = Field(50_000, ge=1, description="passes over the kept pairs (seed 000: 50,000)")
    batch_size: int = Field(32, ge=1, description="mini-batch size, shuffled, drop_last (seed 000: 32)")
    lr: float = Field(3e-5, gt=0, description="Adam learning rate, default betas/eps, no decay (seed 000: 3e-5)")
    stride: int | None = Field(
        None, ge=1, description="keep every stride-th pair; None = 4 for frames, 20 for state vectors (seed 000 §4.1, F.1)"
    )
    resample_offset: bool = Field(
        False, description="draw a new subsample offset every epoch (uses all pairs; VPERL-NOTES §10.11) instead of once"
    )


class Batch(NamedTuple):
    """One training mini-batch, already scaled.

    Attributes:
        obs: (B, C, H, W) frames in [0, 1] or (B, d) normalised vectors (s_t).
        actions: (B,) int64 or (B, action_dim) float32 expert actions a_t.
        next_obs: like ``obs``, for s_{t+1}.
    """

    obs: torch.Tensor
    actions: torch.Tensor
    next_obs: torch.Tensor


def episode_positions(episode_index: np.ndarray) -> np.ndarray:
    """Position of every sample inside its episode (samples of an episode are in time order)."""
    episode_index = np.asarray(episode_index)
    pos = np.zeros(len(episode_index), dtype=np.int64)
    counts: dict[int, int] = {}
    for i, ep in enumerate(episode_index.tolist()):
        pos[i] = counts.get(ep, 0)
        counts[ep] = pos[i] + 1
    return pos


def subsample_pairs(episode_index: np.ndarray, stride: int, offset: int) -> np.ndarray:
    """Indices of the kept pairs: positions t ≡ offset (mod stride), t ≥ offset, in every episode."""
    pos = episode_positions(episode_index)
    return np.flatnonzero((pos >= offset) & ((pos - offset) % stride == 0))


def epoch_batches(n: int, batch_size: int, generator: torch.Generator) -> list[torch.Tensor]:
    """One epoch of shuffled index batches with ``drop_last``.

    ``⌊n / batch_size⌋`` full batches, as GIRIL's DataLoader does: Centipede's 41 pairs give one
    batch of 32 per epoch (a different 9 left out each time), a 1,000-step pendulum demo at
    stride 20 (50 pairs) likewise. A demo with fewer pairs than a batch (a short truncation, a
    smoke test) would train on nothing under ``drop_last``, so one batch of all pairs is used.
    """
    perm = torch.randperm(n, generator=generator)
    if n < batch_size:
        return [perm]
    return [perm[i * batch_size:(i + 1) * batch_size] for i in range(n // batch_size)]


class DemoRewardLearner(BaseRewardLearner):
    """A learner trained once on demonstrations with the protocol above.

    Subclasses implement :meth:`_loss`, returning a dict of scalar tensors with a ``"loss"``
    entry to minimise; the other entries are logged (per-epoch means) in ``history``.
    """

    config: TrainConfig

    @abc.abstractmethod
    def _loss(self, batch: Batch) -> dict[str, torch.Tensor]:
        """Loss terms of one batch (``"loss"`` is minimised; the rest are logged)."""

    def resolved_stride(self) -> int:
        if self.config.stride is not None:
            return self.config.stride
        return 4 if self.spec.image else 20

    def _fit(self, t: Transitions, seed: int, progress: ProgressFn | None) -> dict[str, Any]:
        cfg = self.config
        gen = torch.Generator().manual_seed(seed)
        stride = self.resolved_stride()
        offset = int(torch.randint(stride, (1,), generator=gen))
        index = subsample_pairs(t.episode_index, stride, offset)
        if len(index) == 0:
            raise DataError(f"no pairs left after keeping every {stride}th state (offset {offset}) of {len(t)} samples",
                            f"reward learner {self.name!r}", "use more demonstration data or a smaller stride")
        # Keep the stored dtype (uint8 frames) on the device and scale per batch: 4x less memory.
        obs = torch.as_tensor(np.asarray(t.obs)).to(self.device)
        nxt = torch.as_tensor(np.asarray(t.next_obs)).to(self.device)
        act = torch.as_tensor(np.asarray(t.actions)).to(self.device)
        act = act.long() if self.spec.discrete else act.float()
        params = [p for p in self.net.parameters() if p.requires_grad]
        opt = torch.optim.Adam(params, lr=cfg.lr)
        history: list[dict[str, float]] = []
        steps, started = 0, time.perf_counter()
        self.extra.update(subsample_stride=stride, subsample_offset=offset)
        for epoch in range(1, cfg.epochs + 1):
            if cfg.resample_offset and epoch > 1:
                index = subsample_pairs(t.episode_index, stride, int(torch.randint(stride, (1,), generator=gen)))
            kept = torch.as_tensor(index, device=self.device)
            self.net.train()
            sums: dict[str, float] = {}
            batches = epoch_batches(len(index), cfg.batch_size, gen)
            for b in batches:
                rows = kept[b.to(self.device)]
                terms = self._loss(Batch(self.scale(obs[rows]), act[rows], self.scale(nxt[rows])))
                opt.zero_grad(set_to_none=True)
                terms["loss"].backward()
                opt.step()
                steps += 1
                for key, value in terms.items():
                    sums[key] = sums.get(key, 0.0) + float(value.detach())
            row = {key: value / len(batches) for key, value in sums.items()}
            history.append({"epoch": epoch, **row})
            if progress is not None:
                progress(epoch, row)
        self.net.eval()
        final = {k: v for k, v in history[-1].items() if k != "epoch"}
        return {
            **final,
            "epochs": cfg.epochs,
            "steps": steps,
            "pairs": int(len(index)),
            "batches_per_epoch": 1 if len(index) < cfg.batch_size else len(index) // cfg.batch_size,
            "subsample_stride": stride,
            "subsample_offset": offset,
            "seconds": time.perf_counter() - started,
            "history": history,
        }
