"""Scoring a policy on the TRUE task reward over fixed evaluation seeds (SPEC "Evaluation protocol").

Episode k is played in an env reset with ``seeds[k]`` and always ends the way the task's env
defines it (its early termination, its time limit, or the protocol's ``horizon`` if shorter): no
absorbing states here, whatever the policy was trained with. Several episodes run side by side
so the policy acts on a batch, but each episode's env is seeded on its own, so with a
deterministic policy the per-episode numbers do not depend on how many run at once.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Callable

import numpy as np


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode.

    Attributes:
        episode: index k in the evaluation (0-based).
        seed: the env seed it was reset with.
        ret: undiscounted sum of the TRUE env reward.
        length: steps played.
        success: whether it succeeded (the task's success key at the last step, else return >=
            the protocol's success threshold), or None when the task defines no success.
    """

    episode: int
    seed: int
    ret: float
    length: int
    success: bool | None

    def row(self) -> dict[str, Any]:
        d = asdict(self)
        d["return"] = d.pop("ret")
        return d


def _success(task: Any, ret: float, info: dict[str, Any]) -> bool | None:
    key = getattr(task, "success_key", None)
    if key is not None and key in info:
        return bool(info[key])
    threshold = task.eval.success_threshold
    return None if threshold is None else bool(ret >= threshold)


def run_episodes(
    act: Callable[[np.ndarray], np.ndarray],
    task: Any,
    seeds: list[int],
    horizon: int | None = None,
    n_envs: int = 16,
    on_episode: Callable[[EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Play one episode per seed with ``act`` on the task's learner env.

    Args:
        act: (B, *obs_shape) raw observations -> (B,) or (B, action_dim) actions.
        task: a :class:`demoflow.tasks.base.Task`.
        seeds: one env seed per episode.
        horizon: cut episodes at this many steps (None: the env's own limit).
        n_envs: episodes played at once.
        on_episode: called as each episode ends.

    Returns:
        The results in seed order.
    """
    results: list[EpisodeResult | None] = [None] * len(seeds)
    envs = [task.make(learning=True, record_info=False) for _ in range(min(n_envs, len(seeds)))]
    slot_episode: list[int | None] = [None] * len(envs)
    obs: list[Any] = [None] * len(envs)
    ret = np.zeros(len(envs))
    length = np.zeros(len(envs), dtype=np.int64)
    next_episode = 0

    def start(slot: int) -> None:
        nonlocal next_episode
        if next_episode >= len(seeds):
            slot_episode[slot] = None
            return
        slot_episode[slot] = next_episode
        obs[slot], _ = envs[slot].reset(seed=int(seeds[next_episode]))
        ret[slot], length[slot] = 0.0, 0
        next_episode += 1

    try:
        for slot in range(len(envs)):
            start(slot)
        while any(e is not None for e in slot_episode):
            active = [s for s, e in enumerate(slot_episode) if e is not None]
            actions = act(np.stack([obs[s] for s in active]))
            for s, action in zip(active, actions):
                step_action = int(action) if task.discrete else np.asarray(action, dtype=np.float32)
                obs[s], reward, terminated, truncated, info = envs[s].step(step_action)
                ret[s] += float(reward)
                length[s] += 1
                if terminated or truncated or (horizon is not None and length[s] >= horizon):
                    k = slot_episode[s]
                    result = EpisodeResult(k, int(seeds[k]), float(ret[s]), int(length[s]), _success(task, float(ret[s]), info))
                    results[k] = result
                    if on_episode is not None:
                        on_episode(result)
                    start(s)
    finally:
        for env in envs:
            env.close()
    return [r for r in results if r is not None]


def summarise(results: list[EpisodeResult], demo_return: float | None = None, expert_return: float | None = None) -> dict[str, Any]:
    """Mean / std (population, ddof=0) / median / min / max of returns and lengths, success rate,
    and the mean return as % of the demonstration's and of the expert's (seed 000 Table 2 rows)."""
    r = np.array([x.ret for x in results], dtype=np.float64)
    n = np.array([x.length for x in results], dtype=np.float64)
    flags = [x.success for x in results if x.success is not None]
    mean = float(r.mean()) if r.size else float("nan")

    def pct(ref: float | None) -> float | None:
        return None if ref is None or ref == 0 or not np.isfinite(mean) else 100.0 * mean / ref

    return {
        "episodes": len(results),
        "return_mean": mean,
        "return_std": float(r.std()) if r.size else None,
        "return_median": float(np.median(r)) if r.size else None,
        "return_min": float(r.min()) if r.size else None,
        "return_max": float(r.max()) if r.size else None,
        "length_mean": float(n.mean()) if n.size else None,
        "length_std": float(n.std()) if n.size else None,
        "length_median": float(np.median(n)) if n.size else None,
        "success_rate": float(np.mean(flags)) if flags else None,
        "demo_return": demo_return,
        "expert_return": expert_return,
        "pct_demo": pct(demo_return),
        "pct_expert": pct(expert_return),
    }
