"""Policy files: weights as safetensors plus a JSON descriptor, loadable without pickles.

A policy artefact directory holds::

    policy.json            descriptor (format, task, generator, policy spec, obs_rms file, checkpoints)
    policy.safetensors     the SB3 ActorCriticPolicy state_dict (actor and critic)
    obs_rms.json           frozen observation statistics, only when the run normalised observations
    model.zip              SB3's own save of the whole algorithm (to continue training in SB3)
    checkpoints/<name>/    policy.safetensors (+ obs_rms.json) at set env steps
    curves.csv, rollouts.csv, finetune.json, bc.json, discriminator/   (see demoflow.rl.train)

:func:`load_policy` rebuilds the network from the policy spec and the task's spaces and loads
the safetensors; ``model.zip`` is never unpickled by demoflow itself.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.errors import DataError
from demoflow.experts.base import ObsNormaliser
from demoflow.rl.hyperparams import build_policy

FORMAT_VERSION = 1
DESCRIPTOR = "policy.json"
WEIGHTS = "policy.safetensors"
OBS_RMS = "obs_rms.json"
CHECKPOINTS_DIR = "checkpoints"


def save_weights(directory: Path, policy: Any, obs_norm: ObsNormaliser | None = None) -> None:
    """Write ``policy.safetensors`` (and ``obs_rms.json``) into ``directory``."""
    from safetensors.torch import save_model

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    # save_model, not save_file: SB3's CNN policy shares one features extractor between actor and
    # critic (the same tensors under three names), which save_model stores once.
    save_model(policy, str(directory / WEIGHTS))
    if obs_norm is not None:
        obs_norm.save(directory / OBS_RMS)


def write_descriptor(directory: Path, descriptor: dict[str, Any]) -> None:
    (Path(directory) / DESCRIPTOR).write_text(json.dumps({"format": FORMAT_VERSION, **descriptor}, indent=2) + "\n")


def read_descriptor(directory: Path) -> dict[str, Any]:
    path = Path(directory) / DESCRIPTOR
    if not path.is_file():
        raise DataError("no policy descriptor here", str(path), "pass a policy artefact written by the finetune stage")
    descriptor = json.loads(path.read_text())
    if descriptor.get("format") != FORMAT_VERSION:
        raise DataError(f"policy format {descriptor.get('format')!r} is not {FORMAT_VERSION}", str(path), "re-run finetune")
    return descriptor


def read_curves(directory: Path) -> list[dict[str, Any]]:
    """The per-episode learning curve of a policy artefact (``curves.csv``) as typed rows.

    Returns:
        Rows with ``phase`` (str), ``env_steps``, ``length``, ``true_length`` (int) and
        ``true_return``, ``learned_return`` (float; NaN where the phase used the true reward).
    """
    import csv
    import math

    rows = []
    with open(Path(directory) / "curves.csv", newline="") as handle:
        for row in csv.DictReader(handle):
            rows.append({
                "phase": row["phase"],
                "env_steps": int(row["env_steps"]),
                "true_return": float(row["true_return"]),
                "learned_return": float(row["learned_return"]) if row["learned_return"] != "" else math.nan,
                "length": int(row["length"]),
                "true_length": int(row["true_length"]),
            })
    return rows


@dataclass
class LoadedPolicy:
    """A policy ready to act on raw learner observations.

    Attributes:
        policy: the SB3 ``ActorCriticPolicy`` (CPU, eval mode).
        obs_norm: frozen observation normalisation applied before the network, or None.
        descriptor: the parsed ``policy.json``.
    """

    policy: Any
    obs_norm: ObsNormaliser | None
    descriptor: dict[str, Any]

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray:
        """Actions for a batch of RAW learner observations.

        Args:
            obs: (B, *obs_shape) observations as the env returns them.
            deterministic: the distribution's mode instead of a sample.

        Returns:
            (B,) int actions or (B, action_dim) float actions clipped to the action bounds.
        """
        if self.obs_norm is not None:
            obs = self.obs_norm(obs)
        actions, _ = self.policy.predict(obs, deterministic=deterministic)
        return actions


def load_policy(directory: Path, task: Any, checkpoint: str | None = None) -> LoadedPolicy:
    """Load a policy artefact's final weights, or one checkpoint's.

    Args:
        directory: the policy artefact directory.
        task: its :class:`demoflow.tasks.base.Task` (gives the observation and action spaces).
        checkpoint: a checkpoint name from ``policy.json`` (``"step-000050000"``, ``"bc"``), or None.
    """
    from safetensors.torch import load_model

    directory = Path(directory)
    descriptor = read_descriptor(directory)
    where = directory
    if checkpoint is not None:
        names = [c["name"] for c in descriptor.get("checkpoints", [])]
        if checkpoint not in names:
            raise DataError(f"policy has no checkpoint {checkpoint!r}", str(directory), f"choose one of: {', '.join(names) or 'none'}")
        where = directory / CHECKPOINTS_DIR / checkpoint
    policy = build_policy(descriptor["policy"], task.observation_space, task.action_space)
    try:
        load_model(policy, str(where / WEIGHTS), device="cpu")
    except (RuntimeError, OSError) as exc:
        raise DataError(f"policy weights do not fit task {task.name}: {exc}", str(where / WEIGHTS), "evaluate on the task it was trained on") from None
    policy.set_training_mode(False)
    obs_norm = ObsNormaliser.load(where / OBS_RMS) if (where / OBS_RMS).is_file() else None
    return LoadedPolicy(policy, obs_norm, descriptor)
