"""Turn an ``expert`` artefact back into an :class:`~demoflow.experts.base.ExpertPolicy`.

Every expert artefact holds ``expert.json``, a plain-JSON descriptor written by the expert stage::

    {"task": "CartPole-v1", "source": "sb3" | "scripted", "algo": "ppo", "scripted": null,
     "model": "model.zip", "obs_rms": "obs_rms.json" | null,
     "checkpoints": [{"fraction": 0.1, "step": 6144, "model": "checkpoints/step_6144.zip",
                      "obs_rms": null}, ...]}

Before a zip is opened its bytes (and those of every file read with it) are checked against the
sha256 in the manifest: an SB3 zip runs pickled code when loaded, so only the exact bytes our own
stage wrote are accepted.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from demoflow.errors import DataError
from demoflow.experts.base import ExpertPolicy, ObsNormaliser
from demoflow.store.manifest import sha256_file

DESCRIPTOR_FILE = "expert.json"


def verify_files(artefact, relpaths: list[str]) -> None:
    """Check that each file exists and matches the sha256 its manifest recorded.

    Raises:
        DataError: a file is missing, unlisted, or its bytes changed since the stage wrote it.
    """
    recorded = {entry.path: entry.sha256 for entry in artefact.manifest.files}
    for rel in relpaths:
        path = Path(artefact.path) / rel
        fix = f"restore it or rebuild the expert (`demoflow expert {artefact.manifest.params.get('task', 'TASK')} ... --force`)"
        if rel not in recorded:
            raise DataError(f"{rel} is not listed in the manifest of expert {artefact.id}", str(path), fix)
        if not path.is_file():
            raise DataError(f"{rel} of expert {artefact.id} is missing", str(path), fix)
        if sha256_file(path) != recorded[rel]:
            raise DataError(f"{rel} of expert {artefact.id} was modified (sha256 mismatch)", str(path), fix)


def read_descriptor(artefact, verify: bool = True) -> dict[str, Any]:
    """The artefact's ``expert.json`` (hash-checked when ``verify``)."""
    if artefact.kind != "expert":
        raise DataError(
            f"artefact {artefact.id} is a {artefact.kind}, not an expert", str(artefact.path), "pass an expert artefact"
        )
    if verify:
        verify_files(artefact, [DESCRIPTOR_FILE])
    try:
        return json.loads((Path(artefact.path) / DESCRIPTOR_FILE).read_text())
    except (OSError, ValueError) as exc:
        raise DataError(f"unreadable {DESCRIPTOR_FILE}: {exc}", str(artefact.path), "rebuild the expert") from None


def _pick_checkpoint(descriptor: dict[str, Any], checkpoint: str | int | float | None) -> tuple[str, str | None]:
    if checkpoint in (None, "final", "100%"):
        return descriptor["model"], descriptor.get("obs_rms")
    points = descriptor.get("checkpoints") or []
    for point in points:
        if (
            (isinstance(checkpoint, str) and checkpoint.endswith("%") and abs(point["fraction"] * 100 - float(checkpoint[:-1])) < 1e-6)
            or (isinstance(checkpoint, float) and abs(point["fraction"] - checkpoint) < 1e-9)
            or (isinstance(checkpoint, int) and not isinstance(checkpoint, bool) and point["step"] == checkpoint)
        ):
            return point["model"], point.get("obs_rms")
    known = ", ".join([f"{round(p['fraction'] * 100)}%" for p in points] + [str(p["step"]) for p in points]) or "none"
    raise DataError(f"expert has no checkpoint {checkpoint!r}", "load_expert", f"choose one of: final, {known}")


def load_expert(artefact, verify: bool = True, checkpoint: str | int | float | None = None) -> ExpertPolicy:
    """Load an expert artefact as a policy on learner observations.

    Args:
        artefact: a committed ``expert`` :class:`demoflow.store.Artefact`.
        verify: check the sha256 of every file read against the manifest first.
        checkpoint: None/"final" for the trained model; "10%", "50%", "100%" (or 0.1, 0.5, 1.0,
            or an exact step) for the checkpoints of the demo-optimality ablation.

    Returns:
        The policy; ``policy.obs_rms`` holds its frozen normalisation (None without one).

    Raises:
        DataError: not an expert, a file missing or modified, or an unknown checkpoint.
    """
    descriptor = read_descriptor(artefact, verify)
    if verify and descriptor["source"] != "scripted":
        model_rel, rms_rel = _pick_checkpoint(descriptor, checkpoint)
        verify_files(artefact, [model_rel] + ([rms_rel] if rms_rel else []))
    return build_policy(descriptor, Path(artefact.path), checkpoint)


def build_policy(descriptor: dict[str, Any], root: Path, checkpoint: str | int | float | None = None) -> ExpertPolicy:
    """The policy an ``expert.json`` descriptor describes, with its files under ``root``.

    No verification: :func:`load_expert` checks hashes first; the expert stage calls this on
    the directory it is still writing.
    """
    from demoflow.tasks import get_task

    task = get_task(descriptor["task"])
    if descriptor["source"] == "scripted":
        from demoflow.experts.scripted import SCRIPTED_EXPERTS

        return SCRIPTED_EXPERTS.get(descriptor["scripted"], "expert artefact")(task)
    model_rel, rms_rel = _pick_checkpoint(descriptor, checkpoint)
    from demoflow.experts.sb3 import SB3Policy, load_model

    normaliser = ObsNormaliser.load(Path(root) / rms_rel) if rms_rel else None
    model = load_model(Path(root) / model_rel, descriptor["algo"], task)
    return SB3Policy(model, normaliser, task.discrete)
