"""What ``meta/demoflow/dataset.json`` records, and how a derived dataset inherits it.

``dataset.json`` of a collected dataset::

    {"schema_version": 1, "repo_id": ..., "stage": "collect", "artefact_id": ...,
     "task": {name, env_id, family, modality, fps, discrete, has_lives, card},
     "task_text": "<LeRobot per-frame task string>",
     "expert": {artefact, algo, scripted, train_steps, seed, eval_return_mean, eval_return_std, eval_episodes},
     "collect": {episodes, seed, mode, epsilon, noise_std, max_steps, video},
     "license": "apache-2.0",
     "lineage": [{"stage", "artefact", "input", "params", "episodes", "frames", "dropped": [...]}, ...]}

Clean and truncate copy their input's record and append one ``lineage`` entry (with the
episodes they dropped and why), so a card can show the whole chain of stages.
"""

from __future__ import annotations

import copy
from typing import Any, Sequence

from demoflow.data.episode import Episode

LICENSE = "apache-2.0"


def task_meta(task: Any) -> dict[str, Any]:
    return {
        "name": task.name,
        "env_id": task.env_id,
        "family": task.family,
        "modality": task.modality,
        "fps": task.fps,
        "discrete": bool(task.discrete),
        "has_lives": bool(task.has_lives),
        "success_key": task.success_key,
        "card": task.card,
    }


def expert_meta(artefact: Any, policy: Any = None) -> dict[str, Any]:
    """Provenance of an expert artefact (id, algorithm, training steps and seed, its score).

    With the loaded ``policy``, its frozen observation normalisation (``obs_rms``: VecNormalize
    mean and variance of a state expert) is recorded too, for ``Transitions.obs_mean/obs_std``.
    """
    params, metrics = artefact.manifest.params, artefact.manifest.metrics
    rms = getattr(policy, "obs_rms", None)
    return {
        "artefact": artefact.id,
        "algo": params.get("algo") or metrics.get("algo"),
        "scripted": params.get("scripted") or metrics.get("scripted"),
        "train_steps": metrics.get("train_steps", params.get("steps")),
        "seed": params.get("seed"),
        "eval_return_mean": metrics.get("eval_return_mean"),
        "eval_return_std": metrics.get("eval_return_std"),
        "eval_episodes": metrics.get("eval_episodes"),
        "obs_rms": None if rms is None else {"mean": [float(v) for v in rms[0]], "var": [float(v) for v in rms[1]]},
    }


def lineage_entry(
    stage: str,
    artefact_id: str,
    params: dict[str, Any],
    episodes: Sequence[Episode],
    input_id: str | None = None,
    dropped: list[dict[str, Any]] | None = None,
    notes: list[str] | None = None,
) -> dict[str, Any]:
    return {
        "stage": stage,
        "artefact": artefact_id,
        "input": input_id,
        "params": params,
        "episodes": len(episodes),
        "frames": int(sum(e.length for e in episodes)),
        "dropped": dropped or [],
        "notes": notes or [],
    }


def derived_meta(parent: dict[str, Any], stage: str, artefact_id: str, entry: dict[str, Any]) -> dict[str, Any]:
    """The child's ``dataset.json``: the parent's, re-pointed at the child, one lineage entry longer."""
    meta = copy.deepcopy(parent)
    meta.pop("schema_version", None)
    meta.update(stage=stage, artefact_id=artefact_id)
    meta["lineage"] = [*(meta.get("lineage") or []), entry]
    return meta
