"""The error family the CLI turns into one clean line.

Every user-facing failure is a :class:`DemoflowError` that names *what* went wrong, *where*
(a file, stage, key or artefact id) and *how to fix* it. The CLI prints
``error: <what> (<where>): <fix>`` and exits with code 2; ``--debug`` shows the traceback.
"""

from __future__ import annotations


class DemoflowError(Exception):
    """Base class: a user-facing error with a location and a remedy."""

    exit_code = 2

    def __init__(self, what: str, where: str = "", fix: str = "") -> None:
        self.what, self.where, self.fix = what, where, fix
        super().__init__(self.line())

    def line(self) -> str:
        """The one-line form, ``<what> (<where>): <fix>``."""
        text = self.what
        if self.where:
            text += f" ({self.where})"
        if self.fix:
            text += f": {self.fix}"
        return text


class ConfigError(DemoflowError):
    """A pipeline file, stage parameter or CLI option is invalid."""


class NotFoundError(DemoflowError):
    """A named thing (task, stage type, artefact, learner) does not exist."""


class StoreError(DemoflowError):
    """The artefact store is inconsistent, locked or unwritable."""


class DataError(DemoflowError):
    """A dataset does not fit what a stage needs (modality, features, emptiness)."""


def unknown_name(kind: str, name: str, known: list[str] | tuple[str, ...], where: str = "") -> NotFoundError:
    """Build the standard 'unknown X' error that lists the known names."""
    return NotFoundError(f"unknown {kind} {name!r}", where, f"choose one of: {', '.join(sorted(known))}")
