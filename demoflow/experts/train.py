"""Train an SB3 expert on the task's TRUE reward, with checkpoints for the optimality ablation.

Seed 000 (App. B.2, Tables 9-10) builds demonstrations of different optimality from PPO agents
stopped at 10% and 50% of the expert's budget; :func:`train_sb3` therefore saves the model at
10%, 50% and 100% of ``steps``, each with its own frozen normalisation statistics.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import numpy as np

from demoflow.experts.base import OBS_RMS_FILE, ObsNormaliser
from demoflow.experts.hyperparams import algo_kwargs, normalize_kwargs

CHECKPOINT_FRACTIONS = (0.1, 0.5, 1.0)
MODEL_FILE = "model.zip"
THREADS_ENV = "DEMOFLOW_TORCH_THREADS"


@contextmanager
def torch_threads(default: int = 1) -> Iterator[int]:
    """Run with ``$DEMOFLOW_TORCH_THREADS`` (default 1) torch intra-op threads, then restore.

    Why 1: on a busy 2-core machine a 2-thread NatureCNN forward pass measured ~100 ms against
    ~1 ms with one thread (OpenMP workers spin while the other core is taken), and tiny MLPs are
    faster on one thread anyway. Raise it on a dedicated many-core machine.
    """
    import torch

    wanted = int(os.environ.get(THREADS_ENV, default))
    before = torch.get_num_threads()
    torch.set_num_threads(max(wanted, 1))
    try:
        yield wanted
    finally:
        torch.set_num_threads(before)


@dataclass
class Checkpoint:
    """One saved model: its step, fraction of the budget, and files relative to the artefact."""

    fraction: float
    step: int
    model: str
    obs_rms: str | None


@dataclass
class TrainResult:
    """What :func:`train_sb3` produced.

    Attributes:
        model: the trained SB3 algorithm.
        normaliser: frozen VecNormalize statistics at the end of training, or None.
        steps: env steps actually taken (PPO finishes its last rollout, so ≥ the budget).
        checkpoints: 10/50/100 % checkpoints.
        seconds: wall-clock training time.
        train_return_mean: mean return of the last 100 training episodes (Monitor), or None.
    """

    model: Any
    normaliser: ObsNormaliser | None
    steps: int
    checkpoints: list[Checkpoint] = field(default_factory=list)
    seconds: float = 0.0
    train_return_mean: float | None = None


def _make_env_fn(task, clip_reward: bool) -> Callable:
    def make():
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(task.make(learning=True, record_info=False))  # Monitor logs the TRUE return
        if clip_reward:
            env = gym.wrappers.TransformReward(env, lambda r: float(np.sign(r)))
        return env

    return make


def make_vec_env(task, n_envs: int, entry: dict[str, Any]):
    """The learner VecEnv: ``n_envs`` learner envs (+ VecNormalize when the entry says so)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    # seeds: the algorithm's set_random_seed seeds env i with seed + i at the first reset
    fns = [_make_env_fn(task, bool(entry.get("clip_reward", False))) for _ in range(n_envs)]
    kind = entry.get("vec_env", "dummy")
    venv = SubprocVecEnv(fns) if kind == "subproc" and n_envs > 1 else DummyVecEnv(fns)
    norm = normalize_kwargs(entry)
    return VecNormalize(venv, **norm) if norm is not None else venv


def _callbacks(total: int, n_envs: int, out: Path, on_steps: Callable[[int, dict], None] | None, saved: list):
    from stable_baselines3.common.callbacks import BaseCallback

    class DemoflowCallback(BaseCallback):
        """Advances the progress bar (throttled) and saves the 10 % and 50 % checkpoints."""

        def __init__(self) -> None:
            super().__init__()
            self._pending = [f for f in CHECKPOINT_FRACTIONS if f < 1.0]
            self._reported, self._last_report = 0, time.perf_counter()

        def _on_step(self) -> bool:
            while self._pending and self.num_timesteps >= self._pending[0] * total:
                saved.append(save_checkpoint(self.model, out, self._pending.pop(0), self.num_timesteps))
            now = time.perf_counter()
            if on_steps is not None and (now - self._last_report > 0.25 or self.num_timesteps >= total):
                self._report()
                self._last_report = now
            return True

        def _report(self) -> None:
            info: dict[str, Any] = {}
            if self.model.ep_info_buffer:
                info["ep_return"] = float(np.mean([e["r"] for e in self.model.ep_info_buffer]))
            delta = min(self.num_timesteps, total) - self._reported
            if delta > 0:
                on_steps(delta, info)
                self._reported += delta

        def _on_training_end(self) -> None:
            if on_steps is not None:
                self._report()

    return DemoflowCallback()


def save_checkpoint(model: Any, out: Path, fraction: float, step: int) -> Checkpoint:
    """Save ``checkpoints/step_<N>.zip`` (+ ``step_<N>.obs_rms.json`` under VecNormalize)."""
    from stable_baselines3.common.vec_env import VecNormalize

    directory = Path(out) / "checkpoints"
    directory.mkdir(parents=True, exist_ok=True)
    model_rel = f"checkpoints/step_{step}.zip"
    model.save(str(Path(out) / model_rel))
    rms_rel = None
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        rms_rel = f"checkpoints/step_{step}.{OBS_RMS_FILE}"
        ObsNormaliser.from_vec_normalize(venv).save(Path(out) / rms_rel)
    return Checkpoint(fraction=fraction, step=int(step), model=model_rel, obs_rms=rms_rel)


def train_sb3(
    task,
    algo: str,
    entry: dict[str, Any],
    steps: int,
    seed: int,
    n_envs: int,
    out: Path,
    on_steps: Callable[[int, dict], None] | None = None,
) -> TrainResult:
    """Train ``algo`` on ``task`` for ``steps`` env steps and save model, stats and checkpoints.

    Args:
        task: the task; training uses its learner env with the true reward.
        algo: "ppo" or "sac" (any name in :data:`demoflow.experts.sb3.ALGOS`).
        entry: resolved hyper-parameters (:func:`demoflow.experts.hyperparams.resolve`).
        steps: env-step budget (summed over envs).
        seed: seeds torch, numpy and env i with ``seed + i``.
        n_envs: parallel envs.
        out: artefact directory: receives ``model.zip``, ``obs_rms.json`` and ``checkpoints/``.
        on_steps: progress hook called with (new env steps, {"ep_return": ...}).

    Returns:
        The trained model and where everything was saved.
    """
    from stable_baselines3.common.vec_env import VecNormalize

    from demoflow.experts.sb3 import algo_class

    policy = entry.get("policy", "MlpPolicy")
    kwargs = algo_kwargs(algo, entry)
    mlp = policy == "MlpPolicy"
    started = time.perf_counter()
    venv = make_vec_env(task, n_envs, entry)
    try:
        model = algo_class(algo)(policy, venv, seed=seed, verbose=0, device="cpu" if mlp else "auto", **kwargs)
        checkpoints: list[Checkpoint] = []
        callback = _callbacks(steps, n_envs, Path(out), on_steps, checkpoints)
        model.learn(total_timesteps=steps, callback=callback, progress_bar=False)
        model.save(str(Path(out) / MODEL_FILE))
        normaliser = None
        if isinstance(venv, VecNormalize):
            normaliser = ObsNormaliser.from_vec_normalize(venv)
            normaliser.save(Path(out) / OBS_RMS_FILE)
        checkpoints.append(save_checkpoint(model, Path(out), 1.0, model.num_timesteps))
        buffer = [e["r"] for e in model.ep_info_buffer]
        return TrainResult(
            model=model,
            normaliser=normaliser,
            steps=int(model.num_timesteps),
            checkpoints=checkpoints,
            seconds=time.perf_counter() - started,
            train_return_mean=float(np.mean(buffer)) if buffer else None,
        )
    finally:
        venv.close()
