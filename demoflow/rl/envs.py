"""Training environments: the task's learner env, optionally with its termination hidden.

Why hide termination. A survival task (InvertedPendulum: +1 per step until the pole falls) is
solved by ANY reward that is positive everywhere when the learner sees the env's early
termination: a longer episode simply collects more of it. A learned reward then looks good
without carrying any information about the task (measured in issue 4: GAIL from one demo reaches
1000 on InvertedPendulum with early termination and stays below 100 with a fixed horizon at the
same 300k steps). Every learned-reward row therefore runs twice, ``termination="env"`` and
``termination="hidden"``.

Semantics of ``termination="hidden"`` (:class:`AbsorbingTermination`, fixed horizon T):

* every training episode lasts exactly T learner steps (T = the env's own time limit unless
  given), so the episode length - and with it the sum of any constant reward - is the same for
  every policy;
* when the wrapped env terminates at step t < T, the wrapper reports ``terminated=False`` and
  the episode goes on in an **absorbing state**: the env is not stepped again, every further
  observation is the terminal observation s_T, the true reward is 0, and the learned reward is
  computed on (s_T, a, s_T) like any other transition - so whether falling is good or bad is
  decided by the learned reward alone, never by the episode's length;
* at step T the wrapper reports ``truncated=True`` (SB3 bootstraps the value there, as for any
  time limit); a truncation of the wrapped env before T (its own time limit) passes through;
* ``info["absorbing"]`` is True on absorbing steps and ``info["true_terminated"]`` is True on the
  step where the wrapped env terminated, so curves and the true return stay exact.

A frozen terminal observation (rather than DAC's extra indicator dimension) keeps the
observation space of the reward model and of the policy unchanged, so reward models trained on
demonstrations score absorbing transitions without any change; a demonstration never contains
(s_T, a, s_T), which adversarial learners thereby learn to tell apart (the discriminator sees
the agent's absorbing transitions too). Evaluation never uses this wrapper: policies are scored
with the env's own early termination.
"""

from __future__ import annotations

from typing import Any, Callable, Literal

import gymnasium as gym
import numpy as np

from demoflow.errors import ConfigError

Termination = Literal["env", "hidden"]
TERMINATIONS = ("env", "hidden")


class AbsorbingTermination(gym.Wrapper):
    """Turns early termination into an absorbing state until a fixed horizon (see module doc).

    Args:
        env: the learner env.
        horizon: episode length T in steps (each episode lasts exactly T steps unless the
            wrapped env truncates earlier).
    """

    def __init__(self, env: gym.Env, horizon: int) -> None:
        super().__init__(env)
        if horizon < 1:
            raise ConfigError(f"horizon must be >= 1, got {horizon}", "finetune params 'horizon'", "give the episode length")
        self.horizon = int(horizon)
        self._t = 0
        self._absorbing_obs: Any = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._t, self._absorbing_obs = 0, None
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self._t += 1
        at_horizon = self._t >= self.horizon
        if self._absorbing_obs is not None:
            obs = np.array(self._absorbing_obs, copy=True)
            return obs, 0.0, False, at_horizon, {"absorbing": True}
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated:
            self._absorbing_obs = np.array(obs, copy=True)
            info = {**info, "true_terminated": True}
        return obs, reward, False, bool(truncated or at_horizon), info


def default_horizon(env: gym.Env) -> int | None:
    """The env's own time limit (``spec.max_episode_steps``), or None."""
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    return getattr(spec, "max_episode_steps", None)


def env_factory(
    task: Any,
    termination: Termination = "env",
    horizon: int | None = None,
) -> Callable[[], gym.Env]:
    """A zero-argument factory of one training env of ``task``.

    Args:
        task: a :class:`demoflow.tasks.base.Task`.
        termination: "env" (the env's early termination) or "hidden" (absorbing state until
            ``horizon``).
        horizon: fixed episode length for "hidden" (None: the env's own time limit).
    """
    if termination not in TERMINATIONS:
        raise ConfigError(f"unknown termination {termination!r}", "finetune params 'termination'", "use env or hidden")

    def make() -> gym.Env:
        from stable_baselines3.common.monitor import Monitor

        # Monitor sits below the absorbing wrapper, so SB3's ep_rew_mean is the TRUE return of the
        # true episode (it ends at the real termination).
        env = Monitor(task.make(learning=True, record_info=False))
        if termination == "hidden":
            limit = horizon or default_horizon(env)
            if limit is None:
                raise ConfigError(
                    f"task {task.name} has no time limit to use as the fixed horizon",
                    "finetune params 'horizon'",
                    "set horizon explicitly",
                )
            env = AbsorbingTermination(env, limit)
        return env

    return make


def make_vec_env(
    task: Any,
    n_envs: int,
    seed: int,
    termination: Termination = "env",
    horizon: int | None = None,
) -> Any:
    """A seeded SB3 ``DummyVecEnv`` of ``n_envs`` training envs (env i is seeded ``seed + i``).

    DummyVecEnv, not SubprocVecEnv: these machines have two cores, the learned reward is
    computed in one batch in this process anyway, and one process keeps runs reproducible.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([env_factory(task, termination, horizon) for _ in range(n_envs)])
    venv.seed(seed)
    return venv
