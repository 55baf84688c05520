"""RL settings per task family, read from ``hyperparams.yaml`` beside this module.

A *profile* gives the SB3 constructor arguments of PPO and TRPO, the number of parallel envs,
the learning-rate schedule and the policy network; a task's ``family`` picks the default profile.
The policy network is described by a small JSON-able *policy spec* (``{"type": "mlp",
"net_arch": {...}, "activation": "tanh"}``) rather than by SB3 classes, so that a policy artefact
can record it in JSON and :func:`build_policy` can rebuild the network from it without
unpickling anything.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import yaml

from demoflow.errors import ConfigError, unknown_name

HYPERPARAMS_FILE = Path(__file__).with_name("hyperparams.yaml")
GENERATORS = ("ppo", "trpo")
_TOP_LEVEL_KEYS = ("n_envs", "lr_schedule", "policy", "normalize_obs")
_ACTIVATIONS = ("tanh", "relu", "leaky_relu", "elu")


@lru_cache(maxsize=1)
def load_hyperparams() -> dict[str, Any]:
    """The parsed ``hyperparams.yaml`` (profiles, families, bc)."""
    return yaml.safe_load(HYPERPARAMS_FILE.read_text())


@dataclass(frozen=True)
class RLConfig:
    """Resolved settings of one RL run.

    Attributes:
        profile: name of the profile in ``hyperparams.yaml``.
        generator: "ppo" or "trpo".
        n_envs: parallel environments.
        lr_schedule: "linear" (to 0 over the whole RL budget) or "constant".
        policy: the policy spec (see :func:`policy_kwargs`).
        kwargs: SB3 constructor arguments of the generator (``n_steps`` per env), without the
            learning-rate schedule, policy kwargs and seed, which the trainer adds.
        normalize_obs: whether the profile normalises the policy's observations (VecNormalize).
    """

    profile: str
    generator: str
    n_envs: int
    lr_schedule: str
    policy: dict[str, Any]
    kwargs: dict[str, Any] = field(default_factory=dict)
    normalize_obs: bool = False

    @property
    def learning_rate(self) -> float:
        return float(self.kwargs.get("learning_rate", 3e-4))

    @property
    def rollout_steps(self) -> int:
        """Env steps per policy update (all envs together)."""
        return int(self.kwargs.get("n_steps", 2048)) * self.n_envs

    def as_json(self) -> dict[str, Any]:
        return {
            "profile": self.profile,
            "generator": self.generator,
            "n_envs": self.n_envs,
            "lr_schedule": self.lr_schedule,
            "policy": self.policy,
            "kwargs": self.kwargs,
            "normalize_obs": self.normalize_obs,
        }


def profile_for_family(family: str) -> str:
    """Default profile of a task family (``families:`` in the YAML; unknown families: continuous)."""
    return load_hyperparams()["families"].get(family, "continuous")


def _generator_class(generator: str) -> type:
    if generator == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if generator == "trpo":
        from sb3_contrib import TRPO

        return TRPO
    raise unknown_name("RL generator", generator, GENERATORS, "finetune params 'generator'")


def generator_class(generator: str) -> type:
    """The SB3 class of ``generator`` ("ppo" -> PPO, "trpo" -> sb3-contrib TRPO)."""
    return _generator_class(generator)


def resolve_rl_config(
    family: str,
    generator: str = "ppo",
    profile: str | None = None,
    overrides: dict[str, Any] | None = None,
    n_envs: int | None = None,
) -> RLConfig:
    """Merge a profile with a stage's overrides.

    Args:
        family: the task family ("mujoco", "atari", ...), which picks the default profile.
        generator: "ppo" or "trpo".
        profile: a profile name to use instead of the family's.
        overrides: ``n_envs`` / ``lr_schedule`` / ``normalize_obs`` / ``policy`` (a dict merged into the spec) or any
            constructor argument of the generator (``learning_rate``, ``n_steps`` per env, ...).
        n_envs: parallel envs (None: the profile's).

    Raises:
        ConfigError: an unknown profile or an argument the generator does not take.
    """
    profiles = load_hyperparams()["profiles"]
    name = profile or profile_for_family(family)
    if name not in profiles:
        raise unknown_name("hyper-parameter profile", name, list(profiles), str(HYPERPARAMS_FILE))
    base = profiles[name]
    cls = _generator_class(generator)
    kwargs = dict(base.get(generator) or {})
    overrides = dict(overrides or {})
    policy = {**base["policy"], **(overrides.pop("policy", None) or {})}
    lr_schedule = overrides.pop("lr_schedule", base.get("lr_schedule", "constant"))
    envs = int(n_envs or overrides.pop("n_envs", None) or base.get("n_envs", 1))
    overrides.pop("n_envs", None)
    normalize_obs = bool(overrides.pop("normalize_obs", base.get("normalize_obs", False)))
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env", "policy_kwargs", "seed", "device"}
    for key in overrides:
        if key not in accepted:
            raise ConfigError(
                f"{generator} takes no argument {key!r}",
                "finetune params 'overrides'",
                f"use one of: {', '.join(sorted(accepted | set(_TOP_LEVEL_KEYS)))}",
            )
    kwargs.update(overrides)
    if lr_schedule not in ("linear", "constant"):
        raise ConfigError(f"unknown lr_schedule {lr_schedule!r}", "finetune params 'overrides'", "use linear or constant")
    if policy.get("type") not in ("mlp", "cnn"):
        raise ConfigError(f"unknown policy type {policy.get('type')!r}", str(HYPERPARAMS_FILE), "use mlp or cnn")
    if policy.get("activation", "tanh") not in _ACTIVATIONS:
        raise ConfigError(f"unknown activation {policy['activation']!r}", str(HYPERPARAMS_FILE), f"use one of {_ACTIVATIONS}")
    return RLConfig(name, generator, envs, lr_schedule, policy, kwargs, normalize_obs)


def _activation(name: str) -> type:
    import torch.nn as nn

    return {"tanh": nn.Tanh, "relu": nn.ReLU, "leaky_relu": nn.LeakyReLU, "elu": nn.ELU}[name]


def policy_kwargs(spec: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """SB3 policy name and ``policy_kwargs`` for a policy spec.

    Args:
        spec: ``{"type": "mlp", "net_arch": {"pi": [...], "vf": [...]}, "activation": "tanh",
            "log_std_init": 0.0, "optimizer_eps": 1e-5}`` or ``{"type": "cnn", "features_dim": 512,
            "activation": "relu"}`` (SB3's NatureCNN, shared by actor and critic).

    Returns:
        ("MlpPolicy" | "CnnPolicy", kwargs for the SB3 constructor's ``policy_kwargs``).
    """
    kwargs: dict[str, Any] = {"activation_fn": _activation(spec.get("activation", "tanh"))}
    if "optimizer_eps" in spec:
        kwargs["optimizer_kwargs"] = {"eps": float(spec["optimizer_eps"])}
    if "log_std_init" in spec:
        kwargs["log_std_init"] = float(spec["log_std_init"])
    if spec["type"] == "mlp":
        arch = spec.get("net_arch", {"pi": [64, 64], "vf": [64, 64]})
        kwargs["net_arch"] = {k: list(v) for k, v in arch.items()} if isinstance(arch, dict) else list(arch)
        return "MlpPolicy", kwargs
    kwargs["features_extractor_kwargs"] = {"features_dim": int(spec.get("features_dim", 512))}
    return "CnnPolicy", kwargs


def build_policy(spec: dict[str, Any], observation_space: Any, action_space: Any) -> Any:
    """A fresh SB3 ``ActorCriticPolicy`` (or its CNN form) for ``spec``, on CPU, for loading weights.

    The learning rate is irrelevant here (the policy is only evaluated), so it is 0.
    """
    from stable_baselines3.common.policies import ActorCriticCnnPolicy, ActorCriticPolicy

    name, kwargs = policy_kwargs(spec)
    cls = ActorCriticPolicy if name == "MlpPolicy" else ActorCriticCnnPolicy
    zero: Callable[[float], float] = lambda _progress: 0.0  # noqa: E731
    return cls(observation_space, action_space, zero, **kwargs)


def bc_defaults() -> dict[str, Any]:
    """BC settings from ``hyperparams.yaml`` (batch 32, entropy weight 1e-3, lr 1e-3, L2 0)."""
    return dict(load_hyperparams()["bc"])
