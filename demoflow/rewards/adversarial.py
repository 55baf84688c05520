"""Shared machinery of the adversarial learners (GAIL, VAIL).

Their discriminator is trained *during* policy optimisation (seed 000 F.2: "the discriminator was
updated at each policy step"), so:

* ``fit(transitions)`` only checks and records the demonstrations (saved in ``demos.safetensors``
  beside the weights) and builds a freshly initialised discriminator; no pre-training;
* the finetune stage calls ``update(agent_obs, agent_actions, agent_next_obs)`` once per rollout
  (``adversarial = True`` tells it to): ``updates_per_round`` Adam steps, each on ``batch_size``
  agent pairs drawn from the rollout and ``demo_batch_size`` expert pairs drawn from the demos;
* ``reward(obs, actions, next_obs)`` scores (s, a) pairs with the current discriminator.

Sign convention (Ho & Ermon 2016): **D(s, a) is the probability that (s, a) came from the AGENT**.
The discriminator minimises BCE with label 1 for agent pairs and 0 for expert pairs, and the
reward is ``−log D(s, a) = softplus(−logit)`` (seed 000 F.2), which is positive and large for
expert-like pairs (D -> 0) and near 0 for pairs the discriminator recognises as the agent's.

Inputs: state vectors are normalised with the expert's frozen statistics and concatenated with
the action (one-hot for discrete; for continuous, clipped to the action bounds and scaled to
[−1, 1] when the bounds are known). Frames (seed 000 F.2, after Brown et al. 2019b): the 4-frame
stack /255 concatenated with |A| one-hot action planes, an (4 + |A|)×84×84 input; frames need a
discrete action space.
"""

from __future__ import annotations

import abc
from typing import Any, Literal

import numpy as np
import torch
import torch.nn.functional as F
from pydantic import Field
from torch import nn

from demoflow.data.types import Transitions
from demoflow.errors import DataError
from demoflow.rewards.base import BaseRewardLearner, DataSpec, LearnerConfig, ProgressFn
from demoflow.rewards.nets import LEAKY_SLOPE, conv_out


class AdversarialConfig(LearnerConfig):
    """Discriminator training (defaults: seed 001 Table 3.1 and seed 000 F.2).

    Seed 002's setting is ``hidden=(32, 32), demo_batch_size=256, updates_per_round=16``.
    """

    hidden: tuple[int, ...] = Field((100, 100), min_length=1, description="state MLP hidden sizes (seed 001: [100, 100])")
    activation: Literal["tanh", "relu", "leaky_relu"] = Field("tanh", description="state MLP activation (seed 001: tanh)")
    lr: float = Field(1e-3, gt=0, description="discriminator Adam learning rate (seed 000 F.2, seed 001: 1e-3)")
    batch_size: int = Field(64, ge=1, description="agent pairs per discriminator step (seed 001: 64)")
    demo_batch_size: int = Field(64, ge=1, description="expert pairs per step, drawn with replacement (seed 002: 256)")
    updates_per_round: int = Field(1, ge=1, description="discriminator steps per update() call (seed 002: 16)")


def frame_trunk(in_channels: int) -> tuple[nn.Sequential, list[tuple[int, int]]]:
    """Discriminator conv trunk for frames (T-REX/D-REX network of Brown et al. 2019a/b; proposal).

    conv 7×7/3, 5×5/2, 3×3/1, 3×3/1, 16 channels each, LeakyReLU: 84 -> 26 -> 11 -> 9 -> 7.
    Returns the trunk and its layer (kernel, stride) list, for computing sizes.
    """
    spec = [(7, 3), (5, 2), (3, 1), (3, 1)]
    layers: list[nn.Module] = []
    ch = in_channels
    for k, s in spec:
        layers += [nn.Conv2d(ch, 16, k, stride=s), nn.LeakyReLU(LEAKY_SLOPE)]
        ch = 16
    return nn.Sequential(*layers), spec


def trunk_size(hw: tuple[int, int], spec: list[tuple[int, int]]) -> tuple[int, int]:
    h, w = hw
    for k, s in spec:
        h, w = conv_out(h, k, s), conv_out(w, k, s)
    if min(h, w) < 1:
        raise ValueError(f"frames of {hw[0]}×{hw[1]} are too small for the discriminator trunk")
    return h, w


class AdversarialLearner(BaseRewardLearner):
    """Base of GAIL and VAIL: demo storage, input encoding, the update loop, −log D reward."""

    adversarial = True
    uses_actions = True
    config: AdversarialConfig

    def __init__(self, config: Any = None) -> None:
        super().__init__(config)
        self.demos: dict[str, torch.Tensor] = {}
        self._opt: torch.optim.Optimizer | None = None
        self._gen: torch.Generator | None = None

    # -- subclass hooks -------------------------------------------------------------------------

    @abc.abstractmethod
    def _logits(self, x: torch.Tensor, sample: bool) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(B,) discriminator logits of encoded inputs, plus a (B,) per-sample KL (VAIL) or None."""

    def _after_step(self, kl: torch.Tensor | None) -> dict[str, float]:
        """Called after every discriminator step (VAIL's dual ascent on β)."""
        return {}

    def _extra_loss(self, kl: torch.Tensor | None) -> torch.Tensor | float:
        return 0.0

    # -- data -----------------------------------------------------------------------------------

    def input_width(self, spec: DataSpec) -> int:
        """Width of the state-vector discriminator input: d + |A| (or + action_dim)."""
        return spec.obs_shape[0] + spec.action_dim

    def input_channels(self, spec: DataSpec) -> int:
        """Channels of the frame discriminator input: C + |A| one-hot planes."""
        return spec.obs_shape[0] + spec.action_dim

    def encode(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Discriminator input from *scaled* observations and raw actions.

        Shapes: frames (B, C, H, W) + (B,) -> (B, C + |A|, H, W); vectors (B, d) + actions ->
        (B, d + |A|) or (B, d + action_dim).
        """
        spec = self.spec
        if spec.image:
            planes = F.one_hot(actions, spec.n_actions).to(obs.dtype)[:, :, None, None]
            return torch.cat([obs, planes.expand(-1, -1, *obs.shape[2:])], dim=1)
        if spec.discrete:
            return torch.cat([obs, F.one_hot(actions, spec.n_actions).to(obs.dtype)], dim=1)
        if spec.action_low is not None and spec.action_high is not None:
            low = torch.as_tensor(spec.action_low, dtype=obs.dtype, device=obs.device)
            high = torch.as_tensor(spec.action_high, dtype=obs.dtype, device=obs.device)
            if torch.isfinite(low).all() and torch.isfinite(high).all() and (high > low).all():
                actions = 2.0 * (torch.minimum(torch.maximum(actions, low), high) - low) / (high - low) - 1.0
        return torch.cat([obs, actions], dim=1)

    def _check_spec(self, spec: DataSpec) -> None:
        if spec.image and not spec.discrete:
            raise DataError(f"learner {self.name!r} on frames needs a discrete action space (one-hot action planes)",
                            f"reward learner {self.name!r}", "use a discrete-action task or state observations")

    def _fit(self, t: Transitions, seed: int, progress: ProgressFn | None) -> dict[str, Any]:
        # kept on the CPU in their stored dtype (uint8 frames); each batch is moved on demand
        self.demos = {"obs": torch.as_tensor(np.asarray(t.obs)).clone(),
                      "actions": torch.as_tensor(np.asarray(t.actions)).clone()}
        self._gen = torch.Generator().manual_seed(seed)
        self._opt = None
        self.extra["updates"] = 0
        return {"demo_pairs": len(t), "pretrained": False}

    def _save_extra_tensors(self) -> dict[str, torch.Tensor]:
        return {f"demo.{k}": v for k, v in self.demos.items()}

    def _load_extra_tensors(self, tensors: dict[str, torch.Tensor]) -> None:
        self.demos = {k.removeprefix("demo."): v for k, v in tensors.items() if k.startswith("demo.")}

    def _demo_batch(self, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        idx = torch.randint(len(self.demos["obs"]), (n,), generator=self._generator())
        obs, act = self.demos["obs"][idx].to(self.device), self.demos["actions"][idx].to(self.device)
        return self.scale(obs), (act.long() if self.spec.discrete else act.float())

    def _generator(self) -> torch.Generator:
        if self._gen is None:  # after load(): continue deterministically from the saved seed
            self._gen = torch.Generator().manual_seed(int(self.extra.get("seed", 0)) + 1 + int(self.extra.get("updates", 0)))
        return self._gen

    # -- the update called by the finetune stage ------------------------------------------------

    def update(self, agent_obs: Any, agent_actions: Any, agent_next_obs: Any = None) -> dict[str, float]:
        """Train the discriminator against stored demos for ``updates_per_round`` Adam steps.

        Args:
            agent_obs: (N, *obs_shape) the rollout's observations as stored (uint8 frames / raw vectors).
            agent_actions: (N,) int or (N, action_dim) float actions the agent took.
            agent_next_obs: (N, *obs_shape) next observations; unused by the (s, a) discriminator,
                accepted for a uniform call (None allowed).

        Returns:
            Mean over the steps of: loss, agent_acc / expert_acc (fraction classified correctly),
            agent_reward / expert_reward (mean −log D), and learner-specific terms; plus updates.
        """
        o, a, _ = self._inputs(agent_obs, agent_actions, agent_obs if agent_next_obs is None else agent_next_obs)
        if len(self.demos.get("obs", ())) == 0:
            raise DataError(f"learner {self.name!r} has no demonstrations", f"reward learner {self.name!r}",
                            "call fit() on the demonstrations (or load a saved model) first")
        cfg = self.config
        if self._opt is None:
            self._opt = torch.optim.Adam([p for p in self.net.parameters() if p.requires_grad], lr=cfg.lr)
        self.net.train()
        sums: dict[str, float] = {}
        for _ in range(cfg.updates_per_round):
            pick = torch.randperm(o.shape[0], generator=self._generator())[: cfg.batch_size].to(self.device)
            x_agent = self.encode(self.scale(o[pick]), a[pick])
            x_expert = self.encode(*self._demo_batch(cfg.demo_batch_size))
            logit_a, kl_a = self._logits(x_agent, sample=True)
            logit_e, kl_e = self._logits(x_expert, sample=True)
            bce = (F.binary_cross_entropy_with_logits(logit_a, torch.ones_like(logit_a))
                   + F.binary_cross_entropy_with_logits(logit_e, torch.zeros_like(logit_e)))
            kl = None if kl_a is None else torch.cat([kl_a, kl_e]).mean()
            loss = bce + self._extra_loss(kl)
            self._opt.zero_grad(set_to_none=True)
            loss.backward()
            self._opt.step()
            terms = {"loss": float(loss.detach()), "bce": float(bce.detach()),
                     "agent_acc": float((logit_a > 0).float().mean()), "expert_acc": float((logit_e < 0).float().mean()),
                     "agent_reward": float(F.softplus(-logit_a.detach()).mean()),
                     "expert_reward": float(F.softplus(-logit_e.detach()).mean()), **self._after_step(kl)}
            for key, value in terms.items():
                sums[key] = sums.get(key, 0.0) + value
            self.extra["updates"] = int(self.extra.get("updates", 0)) + 1
        self.net.eval()
        out = {key: value / cfg.updates_per_round for key, value in sums.items()}
        out["updates"] = float(self.extra["updates"])
        return out

    def _reward(self, obs: torch.Tensor, actions: torch.Tensor | None, next_obs: torch.Tensor) -> torch.Tensor:
        logits, _ = self._logits(self.encode(obs, actions), sample=False)
        return F.softplus(-logits)  # = −log D(s, a), D = sigmoid(logit) = P(agent)
