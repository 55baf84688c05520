"""Tiny envs, reward models and datasets for the RL tests (no network, seconds to build)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np


class CounterEnv(gym.Env):
    """obs = [t, 10 + t]; reward 1 per step; terminates when t reaches ``fall_at`` (unless
    action 1 "balances" at that step), truncated by TimeLimit at ``limit``.

    Deterministic, so wrapper semantics can be checked step by step.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, fall_at: int = 3) -> None:
        self.observation_space = gym.spaces.Box(-1e6, 1e6, (2,), np.float32)
        self.action_space = gym.spaces.Discrete(2)
        self.fall_at = fall_at
        self.t = 0

    def _obs(self) -> np.ndarray:
        return np.array([self.t, 10 + self.t], dtype=np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        self.t += 1
        terminated = self.t >= self.fall_at and int(action) == 0
        return self._obs(), 1.0, terminated, False, {}


def counter_env(fall_at: int = 3, limit: int = 10) -> gym.Env:
    return gym.wrappers.TimeLimit(CounterEnv(fall_at), max_episode_steps=limit)


class NextObsReward:
    """A deterministic 'reward model': r(s, a, s') = s'[0] (so the terminal obs is visible), and
    it counts its calls and batch sizes."""

    adversarial = False

    def __init__(self) -> None:
        self.calls: list[int] = []

    def reward(self, obs, actions, next_obs):
        import torch

        self.calls.append(len(obs))
        return torch.as_tensor(np.asarray(next_obs)[:, 0], dtype=torch.float32)


class ConstantReward:
    """r = c everywhere: the 'positive everywhere' reward of the survival-bias argument."""

    adversarial = False

    def __init__(self, c: float = 1.0) -> None:
        self.c = c

    def reward(self, obs, actions, next_obs):
        return np.full(len(obs), self.c, dtype=np.float32)


def pd_action(obs: np.ndarray, noise: float, rng: np.random.Generator) -> np.ndarray:
    """A stabilising linear controller for InvertedPendulum-v5 (obs: x, theta, x_dot, theta_dot)."""
    a = np.array([0.5, 10.0, 0.5, 1.0]) @ np.asarray(obs, dtype=np.float64) + noise * rng.normal()
    return np.clip(np.array([a], dtype=np.float32), -3.0, 3.0)


def make_pendulum_dataset(store: Any, steps: int = 200, episodes: int = 1, seed: int = 0, root: Path | None = None,
                          expert: Any = None):
    """A LeRobot dataset of ``episodes`` PD-controller episodes of InvertedPendulum-v5, cut at
    ``steps``, written with the data plane's writer and imported into ``store`` (or, with
    ``expert``, committed as a dataset artefact whose parent is that expert artefact).

    Returns:
        The dataset :class:`Artefact`.
    """
    from demoflow.data.episode import Episode
    from demoflow.data.layout import ACTION, DONE, REWARD, STATE
    from demoflow.data.lerobot_io import write_dataset
    from demoflow.store.external import import_dataset
    from demoflow.tasks import get_task

    task = get_task("InvertedPendulum-v5")
    env = task.make(learning=True, record_info=False)
    rng = np.random.default_rng(seed)
    eps = []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        states, actions, rewards, dones = [], [], [], []
        for t in range(steps):
            action = pd_action(obs, 0.3, rng)
            states.append(obs)
            obs, reward, terminated, truncated, _ = env.step(action)
            actions.append(action)
            rewards.append(reward)
            dones.append(bool(terminated or truncated or t == steps - 1))
            if terminated or truncated:
                break
        frames = {
            STATE: np.stack(states).astype(np.float32),
            ACTION: np.stack(actions).astype(np.float32),
            REWARD: np.asarray(rewards, dtype=np.float32),
            DONE: np.asarray(dones, dtype=bool),
        }
        eps.append(Episode(frames=frames, terminal={STATE: np.asarray(obs, dtype=np.float32)}, meta={"seed": seed + k}, index=k))
    env.close()
    features = {k: dict(v) for k, v in task.features().items()}
    features[REWARD] = {"dtype": "float32", "shape": (1,), "names": None}
    features[DONE] = {"dtype": "bool", "shape": (1,), "names": None}
    root = Path(root or (store.datasets_root / f"pendulum-demo-{seed}-{steps}"))
    write_dataset(
        root, eps, repo_id=f"demoflow/{root.name}", fps=task.fps, features=features,
        task_text="balance the pole", dataset_meta={"task": {"name": task.name}},
    )
    if expert is None:
        return import_dataset(store, root)
    import shutil

    def copy(directory: Path) -> None:
        shutil.copytree(root, directory, dirs_exist_ok=True)

    return commit_artefact(store, "dataset", copy, params={"root": str(root)}, parents={"expert": [expert.id]}, stage="collect")


def commit_artefact(store: Any, kind: str, write: Any, params: dict | None = None, metrics: dict | None = None,
                    parents: dict[str, list[str]] | None = None, stage: str = "test") -> Any:
    """Commit a hand-made artefact: ``write(directory)`` fills it, the store indexes it."""
    from demoflow.store import Manifest, artefact_id
    from demoflow.store.manifest import list_files, make_provenance

    params, parents = params or {}, parents or {}
    new_id = artefact_id(stage, "1", params, parents)
    tmp = store.tmp_path(kind, new_id)
    tmp.mkdir(parents=True, exist_ok=True)
    write(tmp)
    manifest = Manifest(
        kind=kind, id=new_id, parents=sorted({i for ids in parents.values() for i in ids}), inputs=parents, stage=stage,
        stage_version="1", params=params, files=list_files(tmp), metrics=metrics or {}, provenance=make_provenance(0.0),
    )
    return store.commit(tmp, manifest)


def constant_policy_artefact(store: Any, task_name: str, action: float, parents: dict[str, list[str]] | None = None) -> Any:
    """A policy artefact whose deterministic action is ``action`` whatever the observation."""
    import torch

    from demoflow.rl.hyperparams import build_policy, resolve_rl_config
    from demoflow.rl.policy_io import save_weights, write_descriptor
    from demoflow.tasks import get_task

    task = get_task(task_name)
    spec = resolve_rl_config(task.family).policy
    policy = build_policy(spec, task.observation_space, task.action_space)
    with torch.no_grad():
        policy.action_net.weight.zero_()
        policy.action_net.bias.fill_(action)

    def write(directory: Path) -> None:
        save_weights(directory, policy)
        write_descriptor(directory, {"task": task.name, "algo": "constant", "generator": "ppo", "policy": spec,
                                     "obs_rms": None, "checkpoints": []})

    return commit_artefact(store, "policy", write, params={"task": task_name, "action": action}, parents=parents)
