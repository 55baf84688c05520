"""Behavioural cloning of an SB3 actor-critic policy (SPEC "BC"; seed 002 §4.3.1).

SB3 has no BC, and the ``imitation`` library (which seed 002 used) is not a dependency, so this
is the small piece written by hand. It follows imitation's ``BC`` loss: for a batch of
demonstration pairs (s, a),

    loss = -mean log π(a|s) - ent_weight · mean H(π(·|s)) + l2_weight · ½ Σ‖θ‖²

with batch 32 and ent_weight 1e-3 (seed 002), Adam lr 1e-3 and no L2 (imitation's defaults), one
shuffled pass per epoch. It trains the SAME ``ActorCriticPolicy`` object that PPO/TRPO optimise
(``model.policy``), so BC+PPO is a warm start without any weight conversion: only the actor
(features, policy MLP, action head, log-std) gets gradients; the critic is left to PPO.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from demoflow.data.types import Transitions
from demoflow.errors import DataError


@dataclass(frozen=True)
class BCResult:
    """What a BC run did.

    Attributes:
        epochs: epochs run.
        steps: gradient steps run.
        loss: (epochs,) mean total loss per epoch.
        neglogp: (epochs,) mean negative log-likelihood of the demo actions per epoch (nats).
        entropy: (epochs,) mean policy entropy per epoch (nats).
        metrics: final headline numbers: loss, neglogp, entropy, and action accuracy
            (discrete: share of demo actions that are the policy's argmax) or action MSE
            (continuous: mean squared error of the policy's mean action).
    """

    epochs: int
    steps: int
    loss: list[float] = field(default_factory=list)
    neglogp: list[float] = field(default_factory=list)
    entropy: list[float] = field(default_factory=list)
    metrics: dict[str, float] = field(default_factory=dict)


def _as_tensors(policy: Any, obs: np.ndarray, actions: np.ndarray, discrete: bool) -> tuple[Any, Any]:
    import torch

    obs_t = torch.as_tensor(obs).to(policy.device)
    if discrete:
        act_t = torch.as_tensor(actions.reshape(-1), dtype=torch.long, device=policy.device)
    else:
        act_t = torch.as_tensor(actions, dtype=torch.float32, device=policy.device).reshape(len(actions), -1)
    return obs_t, act_t


def _check(policy: Any, transitions: Transitions) -> None:
    want = tuple(policy.observation_space.shape)
    if tuple(transitions.obs.shape[1:]) != want:
        raise DataError(
            f"demonstration observations {tuple(transitions.obs.shape[1:])} do not fit the policy's {want}",
            "bc",
            "clone from a dataset of the same task (learner observations)",
        )
    if len(transitions) == 0:
        raise DataError("the demonstration holds no transitions", "bc", "give a non-empty dataset")


def train_bc(
    policy: Any,
    transitions: Transitions,
    epochs: int,
    batch_size: int = 32,
    ent_weight: float = 1e-3,
    l2_weight: float = 0.0,
    learning_rate: float = 1e-3,
    seed: int = 0,
    progress: Callable[[int, float], None] | None = None,
) -> BCResult:
    """Clone the demonstrations into ``policy`` in place.

    Args:
        policy: an SB3 ``ActorCriticPolicy`` (e.g. ``PPO(...).policy``).
        transitions: demonstrations; ``obs`` (N, *obs_shape) as the learner sees them, ``actions``
            (N,) int64 or (N, action_dim) float32.
        epochs: shuffled passes over the data.
        batch_size: samples per gradient step (the last short batch is dropped when N > batch).
        ent_weight: weight of the entropy bonus.
        l2_weight: weight of the L2 penalty on all policy parameters.
        learning_rate: Adam step size.
        seed: seeds the shuffling.
        progress: called after each epoch with (epochs done, mean loss).

    Returns:
        A :class:`BCResult`.
    """
    import torch

    _check(policy, transitions)
    discrete = transitions.discrete
    optimiser = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    rng = np.random.default_rng(seed)
    n = len(transitions)
    size = min(batch_size, n)
    result = BCResult(epochs=epochs, steps=0)
    steps = 0
    policy.set_training_mode(True)
    try:
        for epoch in range(epochs):
            order = rng.permutation(n)
            batches = [order[k : k + size] for k in range(0, n - size + 1, size)]
            sums = np.zeros(3)
            for idx in batches:
                obs_t, act_t = _as_tensors(policy, transitions.obs[idx], transitions.actions[idx], discrete)
                _, log_prob, entropy = policy.evaluate_actions(obs_t, act_t)
                neglogp = -log_prob.mean()
                ent = entropy.mean() if entropy is not None else -log_prob.mean()
                loss = neglogp - ent_weight * ent
                if l2_weight:
                    loss = loss + l2_weight * 0.5 * sum(p.pow(2).sum() for p in policy.parameters())
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                steps += 1
                sums += (loss.item(), neglogp.item(), ent.item())
            sums /= max(len(batches), 1)
            result.loss.append(float(sums[0]))
            result.neglogp.append(float(sums[1]))
            result.entropy.append(float(sums[2]))
            if progress is not None:
                progress(epoch + 1, float(sums[0]))
    finally:
        policy.set_training_mode(False)
    metrics = {"bc_loss": result.loss[-1] if result.loss else float("nan"), **bc_fit_metrics(policy, transitions)}
    return BCResult(epochs, steps, result.loss, result.neglogp, result.entropy, metrics)


def bc_fit_metrics(policy: Any, transitions: Transitions, chunk: int = 4096) -> dict[str, float]:
    """How well ``policy`` reproduces the demo actions.

    Returns:
        ``bc_neglogp`` (mean -log π(a|s), nats), ``bc_entropy`` (nats) and ``bc_accuracy``
        (discrete: argmax = demo action) or ``bc_action_mse`` (continuous: policy mean vs demo).
    """
    import torch

    neglogp, entropy, hits, sq = 0.0, 0.0, 0.0, 0.0
    n = len(transitions)
    with torch.no_grad():
        for k in range(0, n, chunk):
            obs_t, act_t = _as_tensors(policy, transitions.obs[k : k + chunk], transitions.actions[k : k + chunk], transitions.discrete)
            _, log_prob, ent = policy.evaluate_actions(obs_t, act_t)
            neglogp -= float(log_prob.sum())
            entropy += float(ent.sum()) if ent is not None else 0.0
            mode = policy.get_distribution(obs_t).mode()
            if transitions.discrete:
                hits += float((mode.reshape(-1) == act_t).float().sum())
            else:
                sq += float(((mode.reshape(act_t.shape) - act_t) ** 2).mean(dim=1).sum())
    out = {"bc_neglogp": neglogp / n, "bc_entropy": entropy / n}
    out["bc_accuracy" if transitions.discrete else "bc_action_mse"] = (hits if transitions.discrete else sq) / n
    return out
