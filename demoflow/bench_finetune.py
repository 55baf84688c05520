"""``demoflow bench finetune``: PPO env-steps/s on a learned reward beside PPO on the true reward.

Both runs use the same task, seed, hyper-parameter profile, envs and VecEnv stack
(:func:`demoflow.rl.train.run_finetune`); the only difference is the reward model inside
:class:`~demoflow.rl.reward_wrapper.LearnedRewardVecEnv` (None passes the true reward through),
so the ratio is the cost of scoring (s, a, s') in one batch per step, plus, for GAIL/VAIL, the
discriminator update after every rollout. The reward model is either a saved one
(``reward_model=<dir>``) or ``learner`` fitted for a few epochs on random-action transitions of
the task: throughput does not depend on how good the reward is.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np


class _TimedReward:
    """Forwards to a reward model and adds up the seconds spent scoring."""

    def __init__(self, model: Any) -> None:
        self.model, self.seconds, self.calls = model, 0.0, 0
        self.adversarial = bool(getattr(model, "adversarial", False))

    def reward(self, obs, actions, next_obs):
        t0 = time.perf_counter()
        out = self.model.reward(obs, actions, next_obs)
        self.seconds += time.perf_counter() - t0
        self.calls += 1
        return out

    def update(self, *args, **kwargs):
        return self.model.update(*args, **kwargs)

    def save(self, directory: Path) -> None:
        self.model.save(directory)


def random_transitions(task: Any, n: int, seed: int = 0) -> Any:
    """``n`` (s, a, s') samples of uniformly random actions in the task's learner env."""
    from demoflow.data.types import Transitions

    env = task.make(learning=True, record_info=False)
    env.action_space.seed(seed)
    obs_l, act_l, next_l, done_l = [], [], [], []
    obs, _ = env.reset(seed=seed)
    while len(obs_l) < n:
        action = env.action_space.sample()
        nxt, _, terminated, truncated, _ = env.step(action)
        obs_l.append(obs)
        act_l.append(action)
        next_l.append(nxt)
        done_l.append(terminated or truncated)
        obs = env.reset()[0] if (terminated or truncated) else nxt
    env.close()
    actions = np.asarray(act_l, dtype=np.int64) if task.discrete else np.asarray(act_l, dtype=np.float32).reshape(n, -1)
    dones = np.asarray(done_l, dtype=bool)
    return Transitions(
        obs=np.stack(obs_l), actions=actions, next_obs=np.stack(next_l), dones=dones,
        episode_index=np.cumsum(np.concatenate([[0], dones[:-1]])).astype(np.int64),
        n_actions=task.n_actions,
        action_low=None if task.discrete else np.asarray(task.action_space.low, np.float32),
        action_high=None if task.discrete else np.asarray(task.action_space.high, np.float32),
    )


def bench_finetune(
    task: str = "InvertedPendulum-v5",
    steps: int = 20_480,
    learner: str = "vperl",
    reward_model: str | Path | None = None,
    n_envs: int | None = None,
    seed: int = 0,
    termination: str = "env",
    fit_epochs: int = 20,
    threads: int = 1,
    print_table: bool = True,
) -> dict[str, Any]:
    """Time PPO on the true reward and on a learned reward, same settings, one process.

    Args:
        task: task name.
        steps: PPO env steps per run (rounded up to whole rollouts by SB3).
        learner: registered reward learner to fit when ``reward_model`` is not given.
        reward_model: directory of a saved reward model (a ``reward_model`` artefact) to use instead.
        n_envs: parallel envs (None: the task family's profile, 16 for MuJoCo).
        seed: training seed of both runs.
        termination: "env" or "hidden".
        fit_epochs: epochs of the quick fit on random transitions.
        threads: torch threads during the runs.
        print_table: print a rich table to stderr.

    Returns:
        ``{"task", "learner", "steps", "n_envs", "termination", "true": {...}, "learned": {...},
        "ratio"}`` where each run has ``env_steps``, ``wall_s``, ``steps_per_s`` and the learned
        run also ``reward_s`` (seconds inside the reward model) and ``reward_calls``; ``ratio`` is
        learned steps/s over true steps/s.
    """
    import torch

    from demoflow.rewards import load_reward_model, make_learner
    from demoflow.rl.train import FinetuneConfig, run_finetune
    from demoflow.tasks import get_task

    the_task = get_task(task)
    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        if reward_model is not None:
            model = load_reward_model(Path(reward_model))
            learner = getattr(model, "name", learner)
        else:
            model = make_learner(learner, {"epochs": fit_epochs} if "epochs" in _config_fields(learner) else {})
            model.fit(random_transitions(the_task, 1000, seed), seed=seed)
        timed = _TimedReward(model)
        cfg = FinetuneConfig(algo="ppo", steps=steps, seed=seed, n_envs=n_envs, termination=termination)
        runs: dict[str, dict[str, Any]] = {}
        for name, reward in (("true", None), ("learned", timed)):
            with tempfile.TemporaryDirectory(prefix="demoflow-bench-") as out:
                t0 = time.perf_counter()
                result = run_finetune(the_task, cfg, Path(out), reward)
                wall = time.perf_counter() - t0
            env_steps = int(result.metrics["env_steps"])
            runs[name] = {"env_steps": env_steps, "wall_s": round(wall, 2), "steps_per_s": round(env_steps / wall, 1),
                          "n_envs": result.metrics["n_envs"]}
        runs["learned"].update(reward_s=round(timed.seconds, 2), reward_calls=timed.calls)
    finally:
        torch.set_num_threads(previous)
    report = {
        "task": task, "learner": learner, "steps": steps, "n_envs": runs["true"]["n_envs"], "termination": termination,
        "true": runs["true"], "learned": runs["learned"],
        "ratio": round(runs["learned"]["steps_per_s"] / runs["true"]["steps_per_s"], 3),
    }
    if print_table:
        _print(report)
    return report


def _config_fields(learner: str) -> set[str]:
    from demoflow.rewards import REWARD_LEARNERS

    return set(REWARD_LEARNERS.get(learner, "bench finetune --learner").Config.model_fields)


def _print(report: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"PPO on {report['task']}: learned reward ({report['learner']}) vs true reward, "
                        f"{report['n_envs']} envs, termination={report['termination']}")
    for col in ("reward", "env steps", "wall s", "env steps/s", "in reward model s"):
        table.add_column(col, justify="right")
    t, l = report["true"], report["learned"]
    table.add_row("true", f"{t['env_steps']:,}", f"{t['wall_s']:.1f}", f"{t['steps_per_s']:,.0f}", "-")
    table.add_row(report["learner"], f"{l['env_steps']:,}", f"{l['wall_s']:.1f}", f"{l['steps_per_s']:,.0f}", f"{l['reward_s']:.1f}")
    table.caption = f"learned / true = {report['ratio']:.2f}"
    Console(stderr=True).print(table)
