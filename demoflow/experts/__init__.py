"""Experts: SB3 training and loading, scripted controllers, user-supplied zips.

The rest of demoflow sees an expert as an :class:`ExpertPolicy`: ``act(obs)`` on one LEARNER
observation, applying its own frozen normalisation. Get one from an artefact with
:func:`load_expert`, from a registered controller with ``SCRIPTED_EXPERTS.get(name)(task)``,
or from a user's SB3 zip with :func:`load_sb3_zip`. SB3 and torch are imported only on use.
"""

from __future__ import annotations

from pathlib import Path

from demoflow.experts.base import ExpertPolicy, ObsNormaliser
from demoflow.experts.loading import load_expert, verify_files
from demoflow.experts.scripted import SCRIPTED_EXPERTS, ScriptedFactory, register_scripted, scripted_for


def load_sb3_zip(path: str | Path, task, obs_rms: str | Path | None = None, algo: str | None = None) -> ExpertPolicy:
    """A user-supplied SB3 zip as an expert (spaces checked first; warns it may run code)."""
    from demoflow.experts.sb3 import load_sb3_zip as _load

    return _load(path, task, obs_rms=obs_rms, algo=algo)


__all__ = [
    "SCRIPTED_EXPERTS",
    "ExpertPolicy",
    "ObsNormaliser",
    "ScriptedFactory",
    "load_expert",
    "load_sb3_zip",
    "register_scripted",
    "scripted_for",
    "verify_files",
]
