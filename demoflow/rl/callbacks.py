"""SB3 callbacks of the finetune loop: curves, checkpoints, discriminator updates, progress.

One :class:`FinetuneCallback` per RL phase does everything that happens on SB3's hooks, in this
order at each rollout end (inside ``collect_rollouts``, before the policy update):

1. adversarial learners (GAIL, VAIL) get the rollout's agent transitions (s, a, s') through
   ``learner.update(...)`` (seed 000 F.2; the rewards of this rollout were computed with the
   discriminator as it was before this update);
2. one row is added to the per-rollout log (env steps, fps, mean returns, discriminator terms);
3. checkpoints whose step has been reached are written;
4. the progress bar advances by the rollout's env steps.

Episode ends (read on every step from the infos of :class:`LearnedRewardVecEnv`) become rows of
the per-episode learning curve.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from demoflow.rl.reward_wrapper import (
    INFO_LEARNED_RETURN,
    INFO_LENGTH,
    INFO_TRUE_LENGTH,
    INFO_TRUE_RETURN,
    LearnedRewardVecEnv,
)

#: Columns of ``curves.csv`` (one row per finished training episode).
CURVE_COLUMNS = ("phase", "env_steps", "true_return", "learned_return", "length", "true_length")


@dataclass
class StepCounter:
    """Env steps done so far over the whole run (all RL phases), shared with the LR schedule."""

    total: int
    done: int = 0


class LinearDecay:
    """Learning rate decaying linearly to 0 over the run's WHOLE RL budget.

    SB3's own ``progress_remaining`` restarts with every ``learn()`` call, so in a sequence
    (GAIL then PPO) it would decay twice; this schedule reads the shared :class:`StepCounter`.
    A plain class (not a closure) so that ``model.zip`` can store it.
    """

    def __init__(self, initial: float, counter: StepCounter) -> None:
        self.initial, self.counter = float(initial), counter

    def __call__(self, progress_remaining: float) -> float:
        return self.initial * max(0.0, 1.0 - self.counter.done / max(self.counter.total, 1))


@dataclass
class RunLog:
    """What the callbacks record over a whole run (all phases)."""

    episodes: list[dict[str, Any]] = field(default_factory=list)
    rollouts: list[dict[str, Any]] = field(default_factory=list)
    checkpoints: list[dict[str, Any]] = field(default_factory=list)


class FinetuneCallback(BaseCallback):
    """Records curves, updates adversarial learners, saves checkpoints, drives the progress bar.

    Args:
        phase: name of the RL phase ("ppo", "gail", ...), written in every row.
        wrapper: the run's :class:`LearnedRewardVecEnv` (episode returns, agent transitions).
        log: the :class:`RunLog` shared by all phases.
        counter: the shared :class:`StepCounter`.
        learned: whether this phase optimises a learned reward (else learned returns are NaN).
        adversarial: the learner to ``update`` after every rollout, or None.
        checkpoint_steps: env steps (whole run) at which to call ``save_checkpoint``.
        save_checkpoint: ``save_checkpoint(requested_step, actual_step)``.
        progress: ``progress(n_env_steps, info)`` after every rollout.
    """

    def __init__(
        self,
        phase: str,
        wrapper: LearnedRewardVecEnv,
        log: RunLog,
        counter: StepCounter,
        learned: bool,
        adversarial: Any = None,
        checkpoint_steps: list[int] | None = None,
        save_checkpoint: Callable[[int, int], None] | None = None,
        progress: Callable[[int, dict[str, Any]], None] | None = None,
    ) -> None:
        super().__init__(verbose=0)
        self.phase, self.wrapper, self.run_log, self.counter = phase, wrapper, log, counter
        self.learned, self.adversarial = learned, adversarial
        done = {c["requested"] for c in log.checkpoints}
        self.pending = sorted(s for s in (checkpoint_steps or []) if s not in done)
        self.save_checkpoint, self.progress = save_checkpoint, progress
        self._reported = 0
        self._window: list[dict[str, Any]] = []
        self._t_rollout = time.perf_counter()
        self._steps_rollout = 0

    def _on_training_start(self) -> None:
        self._reported = self.model.num_timesteps
        self._t_rollout, self._steps_rollout = time.perf_counter(), self.model.num_timesteps

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", ()):
            if INFO_TRUE_RETURN in info:
                row = {
                    "phase": self.phase,
                    "env_steps": int(self.model.num_timesteps),
                    "true_return": info[INFO_TRUE_RETURN],
                    "learned_return": info[INFO_LEARNED_RETURN] if self.learned else math.nan,
                    "length": info[INFO_LENGTH],
                    "true_length": info[INFO_TRUE_LENGTH],
                }
                self.run_log.episodes.append(row)
                self._window.append(row)
        return True

    def _on_rollout_end(self) -> None:
        steps = int(self.model.num_timesteps)
        self.counter.done = steps
        row: dict[str, Any] = {"phase": self.phase, "env_steps": steps}
        if self.adversarial is not None:
            batch = self.wrapper.pop_transitions()
            stats = self.adversarial.update(batch["obs"], batch["actions"], batch["next_obs"]) or {}
            row.update({f"disc_{k}": float(v) for k, v in stats.items()})
        now = time.perf_counter()
        row["fps"] = (steps - self._steps_rollout) / max(now - self._t_rollout, 1e-9)
        self._t_rollout, self._steps_rollout = now, steps
        recent = self._window[-100:] if self._window else []
        row["episodes"] = len(self._window)
        row["true_return_mean"] = float(np.mean([r["true_return"] for r in recent])) if recent else math.nan
        row["learned_return_mean"] = float(np.mean([r["learned_return"] for r in recent])) if recent and self.learned else math.nan
        self.run_log.rollouts.append(row)
        while self.pending and steps >= self.pending[0]:
            requested = self.pending.pop(0)
            if self.save_checkpoint is not None:
                self.save_checkpoint(requested, steps)
        if self.progress is not None:
            info = {"true_return": row["true_return_mean"]}
            if self.learned:
                info["learned_return"] = row["learned_return_mean"]
            self.progress(steps - self._reported, info)
        self._reported = steps
