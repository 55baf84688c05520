"""What an expert is to the rest of demoflow: a policy on ONE learner observation."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from demoflow.errors import DataError

OBS_RMS_FILE = "obs_rms.json"


@runtime_checkable
class ExpertPolicy(Protocol):
    """An expert that collect, BC warm starts and evaluation can drive.

    Attributes:
        obs_rms: (mean, var) of the frozen observation normalisation the policy applies itself
            (VecNormalize statistics of a state-task SB3 expert), or None.
    """

    obs_rms: tuple[np.ndarray, np.ndarray] | None

    def act(self, obs: np.ndarray, deterministic: bool = True) -> np.ndarray | int:
        """The action for one LEARNER observation (unnormalised; ``task.make(learning=True)``).

        Args:
            obs: (*learning_shape) observation of one env.
            deterministic: the mode of the action distribution rather than a sample.

        Returns:
            An int for a discrete action space, else a float32 (action_dim,) array in the bounds.
        """
        ...


@dataclass(frozen=True)
class ObsNormaliser:
    """Frozen VecNormalize observation statistics, stored as JSON (never a pickle).

    Applies SB3's rule ``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``.

    Attributes:
        mean: (obs_dim,) running mean of the observations seen in training.
        var: (obs_dim,) running variance.
        clip_obs: clip bound of the normalised observation.
        epsilon: added to the variance.
        count: number of observations the statistics were estimated from.
    """

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float = 10.0
    epsilon: float = 1e-8
    count: float = 0.0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """(…, obs_dim) raw → (…, obs_dim) float32 normalised."""
        out = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(out, -self.clip_obs, self.clip_obs).astype(np.float32)

    @property
    def pair(self) -> tuple[np.ndarray, np.ndarray]:
        return self.mean, self.var

    def to_json(self) -> dict:
        return {
            "mean": self.mean.tolist(),
            "var": self.var.tolist(),
            "clip_obs": self.clip_obs,
            "epsilon": self.epsilon,
            "count": self.count,
        }

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_json(), indent=2) + "\n")

    @classmethod
    def load(cls, path: Path) -> "ObsNormaliser":
        try:
            raw = json.loads(Path(path).read_text())
            return cls(
                mean=np.asarray(raw["mean"], dtype=np.float64),
                var=np.asarray(raw["var"], dtype=np.float64),
                clip_obs=float(raw.get("clip_obs", 10.0)),
                epsilon=float(raw.get("epsilon", 1e-8)),
                count=float(raw.get("count", 0.0)),
            )
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise DataError(
                f"unreadable observation statistics: {exc}", str(path), 'write {"mean": [...], "var": [...]} as JSON'
            ) from None

    @classmethod
    def from_vec_normalize(cls, venv) -> "ObsNormaliser":
        """Freeze the statistics of an SB3 ``VecNormalize``."""
        rms = venv.obs_rms
        return cls(
            mean=np.asarray(rms.mean, dtype=np.float64).copy(),
            var=np.asarray(rms.var, dtype=np.float64).copy(),
            clip_obs=float(venv.clip_obs),
            epsilon=float(venv.epsilon),
            count=float(rms.count),
        )
