"""Per-task SB3 hyper-parameters, kept in YAML (``hyperparams/<algo>.yaml``, RL-Zoo style).

Each top-level key is a task name. Besides the algorithm's own constructor arguments an entry
may hold these demoflow keys:

==============  =====================================================================
n_timesteps     default training budget (``--steps`` overrides it)
n_envs          parallel envs (``--n-envs`` overrides it)
policy          SB3 policy name (MlpPolicy, CnnPolicy)
normalize       true, or VecNormalize arguments (norm_obs, norm_reward, clip_obs, ...)
vec_env         "dummy" (default, in-process) or "subproc"
clip_reward     clip training rewards to their sign (Atari); returns are logged unclipped
==============  =====================================================================

Values like ``lin_2.5e-4`` are linear schedules (RL Zoo's notation: the value times the
remaining progress); ``policy_kwargs.activation_fn`` is a name (tanh, relu, elu, leaky_relu).
"""

from __future__ import annotations

import inspect
from copy import deepcopy
from importlib import resources
from typing import Any

import yaml

from demoflow.errors import ConfigError

META_KEYS = ("n_timesteps", "n_envs", "policy", "normalize", "vec_env", "clip_reward")
_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "gelu": "GELU"}


def hyperparams_file(algo: str) -> str:
    return f"demoflow/experts/hyperparams/{algo}.yaml"


def load_table(algo: str) -> dict[str, dict[str, Any]]:
    """The whole YAML table of an algorithm: task name -> entry."""
    try:
        text = resources.files("demoflow.experts").joinpath("hyperparams", f"{algo}.yaml").read_text()
    except FileNotFoundError:
        raise ConfigError(f"no hyper-parameter file for {algo!r}", hyperparams_file(algo), "use ppo or sac") from None
    table = yaml.safe_load(text) or {}
    return {name: entry for name, entry in table.items() if not str(name).startswith(".")}


def resolve(algo: str, task_name: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The task's YAML entry with ``overrides`` applied (``policy_kwargs`` merged key by key).

    Returns:
        A JSON-able dict (schedules still as strings); written as ``hyperparams.json``.
    """
    table = load_table(algo)
    if task_name not in table:
        raise ConfigError(
            f"no {algo.upper()} hyper-parameters for task {task_name!r}",
            hyperparams_file(algo),
            f"add an entry (tasks there: {', '.join(sorted(table))}) or train with another --algo",
        )
    entry = deepcopy(table[task_name])
    for key, value in (overrides or {}).items():
        if key == "policy_kwargs" and isinstance(value, dict):
            entry["policy_kwargs"] = {**entry.get("policy_kwargs", {}), **value}
        else:
            entry[key] = value
    return entry


def _schedule(value: Any) -> Any:
    if isinstance(value, str) and value.startswith("lin_"):
        from stable_baselines3.common.utils import LinearSchedule

        try:
            start = float(value.removeprefix("lin_"))
        except ValueError:
            raise ConfigError(f"bad schedule {value!r}", "hyper-parameters", "write lin_<number>, e.g. lin_3e-4") from None
        # RL Zoo's linear_schedule: value * progress_remaining, i.e. start -> 0 over training
        return LinearSchedule(start=start, end=0.0, end_fraction=1.0)
    if isinstance(value, str):
        try:  # PyYAML reads "1e-3" (no dot) as a string
            return float(value)
        except ValueError:
            pass
    return value


def _policy_kwargs(raw: dict[str, Any]) -> dict[str, Any]:
    import torch.nn as nn

    kwargs = dict(raw)
    if "activation_fn" in kwargs:
        name = str(kwargs["activation_fn"]).lower()
        if name not in _ACTIVATIONS:
            raise ConfigError(
                f"unknown activation_fn {kwargs['activation_fn']!r}", "policy_kwargs", f"choose one of: {', '.join(_ACTIVATIONS)}"
            )
        kwargs["activation_fn"] = getattr(nn, _ACTIVATIONS[name])
    return kwargs


def algo_kwargs(algo: str, entry: dict[str, Any]) -> dict[str, Any]:
    """Constructor keyword arguments for the SB3 class (schedules and activations built).

    Raises:
        ConfigError: a key is neither a demoflow key nor an argument of the algorithm.
    """
    from demoflow.experts.sb3 import algo_class

    cls = algo_class(algo)
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    kwargs: dict[str, Any] = {}
    for key, value in entry.items():
        if key in META_KEYS:
            continue
        if key not in accepted:
            raise ConfigError(
                f"{algo.upper()} has no hyper-parameter {key!r}",
                hyperparams_file(algo),
                f"use one of: {', '.join(sorted(accepted))} (or {', '.join(META_KEYS)})",
            )
        kwargs[key] = _policy_kwargs(value) if key == "policy_kwargs" else _schedule(value)
    return kwargs


def normalize_kwargs(entry: dict[str, Any]) -> dict[str, Any] | None:
    """VecNormalize arguments, or None when the entry does not normalise."""
    value = entry.get("normalize", False)
    if value is False or value is None:
        return None
    kwargs = {"norm_obs": True, "norm_reward": True}
    if isinstance(value, dict):
        kwargs.update(value)
    if "gamma" not in kwargs and "gamma" in entry:
        kwargs["gamma"] = float(entry["gamma"])
    return kwargs
