"""SB3 experts: a policy wrapper with frozen normalisation, and checked loading of zips.

An SB3 ``.zip`` holds cloudpickled Python objects (the policy class, schedules, spaces) in its
``data`` file: loading one can execute code chosen by whoever wrote it. demoflow therefore

* loads its OWN zips only after checking their sha256 against the artefact manifest
  (:func:`demoflow.experts.loading.load_expert`), and
* accepts a user-supplied zip (:func:`load_sb3_zip`) only after reading its spaces from the
  plain-JSON part of ``data`` (no unpickling) and comparing them with the task's, and it logs a
  warning before the real load.
"""

from __future__ import annotations

import json
import logging
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.errors import ConfigError, DataError
from demoflow.experts.base import ObsNormaliser

log = logging.getLogger("demoflow.experts")

# algorithm name -> (module, class); contrib algorithms can be added here
ALGOS: dict[str, tuple[str, str]] = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "a2c": ("stable_baselines3", "A2C"),
    "dqn": ("stable_baselines3", "DQN"),
    "td3": ("stable_baselines3", "TD3"),
}

UNSAFE_ZIP_WARNING = (
    "SB3 zips contain pickled Python objects: loading {path} can execute code written by its author. "
    "Only load zips you trust."
)


def algo_class(name: str) -> type:
    """The SB3 class for an algorithm name ("ppo", "sac", ...)."""
    import importlib

    if name not in ALGOS:
        raise ConfigError(f"unknown SB3 algorithm {name!r}", "experts", f"choose one of: {', '.join(sorted(ALGOS))}")
    module, cls = ALGOS[name]
    return getattr(importlib.import_module(module), cls)


class SB3Policy:
    """An :class:`~demoflow.experts.base.ExpertPolicy` around a loaded SB3 model.

    Args:
        model: the SB3 algorithm (PPO, SAC, ...), loaded on CPU.
        normaliser: frozen VecNormalize statistics applied before ``predict``, or None.
        discrete: whether the action space is discrete (actions are returned as int).
    """

    def __init__(self, model: Any, normaliser: ObsNormaliser | None, discrete: bool) -> None:
        self.model = model
        self.normaliser = normaliser
        self.discrete = discrete

    @property
    def obs_rms(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None if self.normaliser is None else self.normaliser.pair

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray | int:
        """Action for one learner observation (a batch also works and returns a batch)."""
        x = self.normaliser(obs) if self.normaliser is not None else obs
        action, _ = self.model.predict(x, deterministic=deterministic)
        if self.discrete:
            return int(action) if np.ndim(action) == 0 else np.asarray(action, dtype=np.int64)
        return np.asarray(action, dtype=np.float32)


def load_model(path: Path, algo: str, task, device: str = "cpu") -> Any:
    """Load an SB3 zip with the TASK's spaces substituted (they are not unpickled from the zip)."""
    cls = algo_class(algo)
    custom = {"observation_space": task.observation_space, "action_space": task.action_space}
    try:
        return cls.load(str(path), device=device, custom_objects=custom)
    except (OSError, ValueError, KeyError, RuntimeError, zipfile.BadZipFile) as exc:
        raise DataError(f"cannot load the SB3 zip: {exc}", str(path), f"check it is a {algo.upper()} model") from None


# ---------------------------------------------------------------------- reading a zip safely
def read_zip_data(path: Path) -> dict[str, Any]:
    """The ``data`` JSON of an SB3 zip, parsed as plain JSON (nothing is unpickled)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"no SB3 zip at {path}", str(path), "give the path of a model saved with model.save()")
    try:
        with zipfile.ZipFile(path) as archive:
            return json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, ValueError) as exc:
        raise DataError(f"not an SB3 zip ({exc})", str(path), "give a file written by SB3's model.save()") from None


def _type_name(entry: dict[str, Any]) -> str:
    # ":type:" reads like "<class 'gymnasium.spaces.box.Box'>"
    return str(entry.get(":type:", "?")).rsplit(".", 1)[-1].strip("'>")


def _parse_array(text: Any) -> np.ndarray | None:
    if not isinstance(text, str):
        return None
    try:
        return np.array(text.replace("[", " ").replace("]", " ").split(), dtype=np.float64)
    except ValueError:
        return None


def zip_space(entry: dict[str, Any] | None) -> dict[str, Any]:
    """Describe a space from its JSON entry in ``data`` (type, shape, n, dtype, bounds)."""
    if not isinstance(entry, dict):
        return {"type": "unknown"}
    desc: dict[str, Any] = {"type": _type_name(entry)}
    if "_shape" in entry and entry["_shape"] is not None:
        desc["shape"] = [int(d) for d in entry["_shape"]]
    if "n" in entry:
        desc["n"] = int(entry["n"])
    if "dtype" in entry:
        desc["dtype"] = str(entry["dtype"])
    for bound in ("low", "high"):
        if (values := _parse_array(entry.get(bound))) is not None:
            desc[bound] = values.tolist()
    return desc


def space_description(space) -> dict[str, Any]:
    """The same description for a live gymnasium space."""
    import gymnasium as gym

    desc: dict[str, Any] = {"type": type(space).__name__, "shape": [int(d) for d in (space.shape or ())]}
    if isinstance(space, gym.spaces.Discrete):
        desc["n"] = int(space.n)
    if space.dtype is not None:
        desc["dtype"] = str(space.dtype)
    if isinstance(space, gym.spaces.Box):
        desc["low"] = np.asarray(space.low, dtype=np.float64).ravel().tolist()
        desc["high"] = np.asarray(space.high, dtype=np.float64).ravel().tolist()
    return desc


def _spaces_match(theirs: dict[str, Any], ours: dict[str, Any], bounds: bool) -> bool:
    if theirs.get("type") != ours["type"] or theirs.get("shape", []) != ours["shape"]:
        return False
    if "n" in ours and theirs.get("n") != ours["n"]:
        return False
    if bounds and ours["type"] == "Box":
        for key in ("low", "high"):
            if key in theirs and (len(theirs[key]) != len(ours[key]) or not np.allclose(theirs[key], ours[key])):
                return False
    return True


def _brief(desc: dict[str, Any], bounds: bool) -> str:
    text = f"{desc.get('type')}"
    if "n" in desc:
        text += f"({desc['n']})"
    elif "shape" in desc:
        text += f"{tuple(desc['shape'])} {desc.get('dtype', '')}".rstrip()
    if bounds and desc.get("type") == "Box" and "low" in desc and len(desc["low"]) <= 6:
        low = ", ".join(f"{v:g}" for v in desc["low"])
        high = ", ".join(f"{v:g}" for v in desc["high"])
        text += f" in [{low}]..[{high}]"
    return text


def check_zip_spaces(data: dict[str, Any], task, where: str) -> None:
    """Refuse a zip whose observation or action space differs from the task's (both listed).

    Observation bounds and dtype are not compared (a float64-trained MuJoCo policy runs on our
    float32 observations); action bounds are, since SAC and PPO map actions through them.
    """
    pairs = [
        ("observation", zip_space(data.get("observation_space")), space_description(task.observation_space), False),
        ("action", zip_space(data.get("action_space")), space_description(task.action_space), True),
    ]
    wrong = [(kind, theirs, ours, b) for kind, theirs, ours, b in pairs if not _spaces_match(theirs, ours, b)]
    if wrong:
        detail = "; ".join(
            f"{kind} space: zip {_brief(theirs, b)} vs task {_brief(ours, b)}" for kind, theirs, ours, b in wrong
        )
        raise DataError(
            f"the SB3 zip does not fit task {task.name} ({detail})",
            where,
            f"train the model on {task.name}'s learner env (task.make(learning=True)) or pick the matching task",
        )


def detect_algo(data: dict[str, Any]) -> str:
    """Guess the SB3 algorithm of a zip from its plain-JSON ``data`` (policy module and keys)."""
    module = str((data.get("policy_class") or {}).get("__module__", ""))
    for name in ("sac", "td3", "dqn"):
        if f"stable_baselines3.{name}." in module:
            return name
    if "clip_range" in data and "n_epochs" in data:
        return "ppo"
    if "n_steps" in data and "gae_lambda" in data:
        return "a2c"
    raise DataError(
        "cannot tell which SB3 algorithm wrote this zip", "load_sb3_zip", f"pass algo= one of {', '.join(ALGOS)}"
    )


def load_sb3_zip(path: str | Path, task, obs_rms: str | Path | None = None, algo: str | None = None) -> SB3Policy:
    """Accept a user-supplied SB3 zip as an expert for ``task``.

    Args:
        path: the ``.zip`` written by SB3's ``model.save``.
        task: the :class:`~demoflow.tasks.Task` it must act in (learner observations).
        obs_rms: optional JSON file with ``{"mean": [...], "var": [...]}`` if the model was
            trained behind VecNormalize (demoflow never reads VecNormalize pickles).
        algo: "ppo", "sac", ...; detected from the zip when None.

    Returns:
        The expert policy.

    Raises:
        DataError: the file is not an SB3 zip, or its spaces differ from the task's.
    """
    path = Path(path)
    data = read_zip_data(path)
    check_zip_spaces(data, task, str(path))
    algo = algo or detect_algo(data)
    log.warning(UNSAFE_ZIP_WARNING.format(path=path))
    normaliser = ObsNormaliser.load(Path(obs_rms)) if obs_rms is not None else None
    if normaliser is not None and normaliser.mean.shape != tuple(task.observation_space.shape):
        raise DataError(
            f"observation statistics of shape {normaliser.mean.shape} do not fit {task.name}",
            str(obs_rms),
            f"give mean/var of shape {tuple(task.observation_space.shape)}",
        )
    return SB3Policy(load_model(path, algo, task), normaliser, task.discrete)
