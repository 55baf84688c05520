"""The VecEnv wrapper that puts a learned reward into SB3 (VPERL-NOTES §6).

:class:`LearnedRewardVecEnv` sits directly on the vectorised training envs. After each step it
builds the transitions (s_t, a_t, s_{t+1}) of all envs, scores them with the reward model in ONE
batched call under ``torch.no_grad()``, and returns the learned reward instead of the env's. For
an env whose episode just ended, s_{t+1} is ``info["terminal_observation"]`` (the VecEnv has
already reset it, so the returned observation is the next episode's first one), never the reset
frame. The true reward stays in ``info["true_reward"]``; at each episode end the wrapper puts the
episode's true and learned returns into the info (``episode_true_return``,
``episode_learned_return``, ``episode_length``, ``episode_true_length``).

Reward standardisation (GIRIL ``standardize=True``) is SB3's ``VecNormalize(norm_obs=False,
norm_reward=True, gamma=0.99, clip_reward=1e6)`` put ON TOP of this wrapper
(:func:`standardize_reward`): it divides by the running std of the discounted return, subtracts no
mean and in effect clips nothing. The returns logged here are always the raw, unstandardised ones.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

INFO_TRUE_REWARD = "true_reward"
INFO_TRUE_RETURN = "episode_true_return"
INFO_LEARNED_RETURN = "episode_learned_return"
INFO_LENGTH = "episode_length"
INFO_TRUE_LENGTH = "episode_true_length"


class RewardModel(Protocol):
    """What the wrapper needs of a reward model (the rewards package's protocol has more)."""

    def reward(self, obs: np.ndarray, actions: np.ndarray, next_obs: np.ndarray) -> Any:
        """(B, *obs_shape), (B,) or (B, action_dim), (B, *obs_shape) -> (B,) rewards."""


def score(model: RewardModel, obs: np.ndarray, actions: np.ndarray, next_obs: np.ndarray) -> np.ndarray:
    """Score a batch with ``model`` without gradients; returns (B,) float32.

    Accepts a model returning a numpy array or a torch tensor of shape (B,) or (B, 1).
    """
    import torch

    with torch.no_grad():
        out = model.reward(obs, actions, next_obs)
    if isinstance(out, torch.Tensor):
        out = out.detach().cpu().numpy()
    out = np.asarray(out, dtype=np.float32).reshape(-1)
    if out.shape[0] != len(obs):
        raise ValueError(f"reward model returned {out.shape[0]} rewards for {len(obs)} transitions")
    return out


class LearnedRewardVecEnv(VecEnvWrapper):
    """Replaces the env reward with a reward model's, batched over all envs.

    Args:
        venv: the vectorised training envs (raw observations: the reward model sees what the
            demonstrations hold).
        reward_model: an object with ``reward(obs, actions, next_obs) -> (B,)``; None passes the
            true reward through (PPO on the true reward with identical bookkeeping, which is what
            ``demoflow bench finetune`` compares against).
        record_transitions: keep every step's (obs, action, next_obs) until
            :meth:`pop_transitions`, for adversarial learners that update on the agent's data.
    """

    def __init__(self, venv: VecEnv, reward_model: RewardModel | None = None, record_transitions: bool = False) -> None:
        super().__init__(venv)
        self.reward_model = reward_model
        self.record_transitions = record_transitions
        n = self.num_envs
        self._last_obs: np.ndarray | None = None
        self._actions: np.ndarray | None = None
        self._true_return = np.zeros(n, dtype=np.float64)
        self._learned_return = np.zeros(n, dtype=np.float64)
        self._length = np.zeros(n, dtype=np.int64)
        self._true_length = np.zeros(n, dtype=np.int64)
        self._recorded: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def reset(self) -> np.ndarray:
        obs = self.venv.reset()
        self._check_obs(obs)
        self._last_obs = np.array(obs, copy=True)
        for acc in (self._true_return, self._learned_return, self._length, self._true_length):
            acc[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        # The actions the envs execute (SB3 has already clipped continuous ones to the bounds),
        # which is what demonstrations record.
        self._actions = np.array(actions, copy=True)
        self.venv.step_async(actions)

    def step_wait(self):
        obs, true_rewards, dones, infos = self.venv.step_wait()
        if self._last_obs is None or self._actions is None:
            raise RuntimeError("LearnedRewardVecEnv.step_wait called before reset/step_async")
        next_obs = np.array(obs, copy=True)
        for i in np.flatnonzero(dones):
            next_obs[i] = infos[i]["terminal_observation"]
        true_rewards = np.asarray(true_rewards, dtype=np.float32)
        if self.reward_model is None:
            rewards = true_rewards.copy()
        else:
            rewards = score(self.reward_model, self._last_obs, self._actions, next_obs)
        if self.record_transitions:
            self._recorded.append((self._last_obs, self._actions, next_obs, np.asarray(dones, dtype=bool)))
        self._true_return += true_rewards
        self._learned_return += rewards
        self._length += 1
        for i, info in enumerate(infos):
            info[INFO_TRUE_REWARD] = float(true_rewards[i])
            if not info.get("absorbing", False):
                self._true_length[i] += 1
            if dones[i]:
                info[INFO_TRUE_RETURN] = float(self._true_return[i])
                info[INFO_LEARNED_RETURN] = float(self._learned_return[i])
                info[INFO_LENGTH] = int(self._length[i])
                info[INFO_TRUE_LENGTH] = int(self._true_length[i])
                self._true_return[i] = self._learned_return[i] = 0.0
                self._length[i] = self._true_length[i] = 0
        self._last_obs = np.array(obs, copy=True)
        return obs, rewards, dones, infos

    def pop_transitions(self) -> dict[str, np.ndarray]:
        """The recorded agent transitions since the last call, time-major and flattened.

        Returns:
            ``{"obs": (N, *obs_shape), "actions": (N, ...), "next_obs": (N, *obs_shape),
            "dones": (N,)}`` with N = steps × n_envs (empty arrays if nothing was recorded).
        """
        if not self._recorded:
            return {}
        obs, actions, next_obs, dones = (np.concatenate(part) for part in zip(*self._recorded))
        self._recorded = []
        return {"obs": obs, "actions": actions, "next_obs": next_obs, "dones": dones}

    @staticmethod
    def _check_obs(obs: Any) -> None:
        if not isinstance(obs, np.ndarray):
            raise TypeError(f"LearnedRewardVecEnv needs array observations, got {type(obs).__name__} (Dict spaces are not supported)")


def standardize_reward(venv: VecEnv, gamma: float = 0.99) -> VecNormalize:
    """Divide rewards by the running std of the discounted return (VPERL-NOTES §6, §10.13).

    SB3's VecNormalize keeps a per-env discounted return, updates a RunningMeanStd (mean 0, var 1,
    count 1e-4 at start, as baselines') and divides; unlike RND it resets the return at ``done``.
    """
    return VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=gamma, clip_reward=1e6)


def find_wrapper(venv: Any, cls: type) -> Any:
    """The first wrapper of type ``cls`` in a VecEnv stack, or None."""
    while venv is not None:
        if isinstance(venv, cls):
            return venv
        venv = getattr(venv, "venv", None)
    return None
