"""Where collected episodes go: LeRobot's writer inline, or in a forked writer process.

Measured on the 2-core machine (Breakout, 84×84×3 frames; ``demoflow bench io``): LeRobot 0.4.4's
``save_episode`` costs ~1.7 ms of CPU per frame as shipped (PNG encoding, per-frame image
embedding, episode statistics, parquet), ~1.05 ms with demoflow's batched embedding, against
~1.2 ms per env step (seeded resets included). A writer *thread* makes collection slower (the
GIL serialises it with the env: 146 vs 253 frames/s inline in one measurement); LeRobot's async
PNG threads change little (the PNG part is small). A writer *process* takes the writing off the
env's core: the collector saves each finished episode to the journal (a raw safetensors file,
~0.04 ms per frame) and hands its index to a forked child that replays it through ``add_frame /
save_episode``, so collection runs at the env's pace whenever a second core is free.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import queue
import signal
import time
import traceback
from pathlib import Path
from typing import Any, Protocol

from demoflow.data.episode import Episode
from demoflow.data.journal import EpisodeJournal
from demoflow.errors import DataError


class EpisodeSink(Protocol):
    """Receives finished episodes in order and writes them into a LeRobot root."""

    def put(self, episode: Episode) -> None:
        """Write (or schedule) ``episode``; it is already in the journal."""

    def close(self) -> None:
        """Write everything pending, ``finalize()`` the dataset, re-raise any writer error."""

    def abort(self) -> None:
        """Stop without finalizing (the caller is failing)."""


def _writer_kwargs(root: Path, repo_id: str, fps: int, features: dict, task_text: str, threads: int) -> dict[str, Any]:
    return dict(root=root, repo_id=repo_id, fps=fps, features=features, task_text=task_text, image_writer_threads=threads)


class InlineSink:
    """Writes each episode in the caller (state datasets: a few µs per frame)."""

    def __init__(self, root: Path, repo_id: str, fps: int, features: dict, task_text: str, image_writer_threads: int = 0):
        from demoflow.data.lerobot_io import LeRobotWriter

        self.writer = LeRobotWriter(**_writer_kwargs(root, repo_id, fps, features, task_text, image_writer_threads))
        self.busy_s = 0.0

    def put(self, episode: Episode) -> None:
        started = time.perf_counter()
        self.writer.add_episode(episode)
        self.busy_s += time.perf_counter() - started

    def close(self) -> None:
        self.writer.finalize()

    def abort(self) -> None:
        pass


def _die_with_parent() -> None:
    """Ask Linux to SIGKILL this child when its parent dies (a SIGKILLed collect leaves no orphan)."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _writer_main(kwargs: dict[str, Any], journal_dir: str, parent: int, indices: Any, errors: Any) -> None:
    """Body of the writer process: replay journal episodes by index into one LeRobot root."""
    _die_with_parent()
    code = 0
    try:
        from demoflow.data.lerobot_io import LeRobotWriter

        writer = LeRobotWriter(**kwargs)
        journal = EpisodeJournal(Path(journal_dir))
        while True:
            try:
                index = indices.get(timeout=1.0)
            except queue.Empty:
                if os.getppid() != parent:
                    os._exit(3)  # the collector died: leave the root for the resume to remove
                continue
            if index is None:
                break
            writer.add_episode(journal.load(index))
        writer.finalize()
    except BaseException:  # reported to the parent, which raises it
        errors.put(traceback.format_exc())
        code = 1
    # os._exit: never run the parent's atexit hooks (pytest, logging) in a forked child.
    os._exit(code)


class ProcessSink:
    """Writes episodes in a forked child process that reads them back from the journal.

    The child is forked before the env and the expert exist (no threads to inherit), holds
    the LeRobot root alone, and dies with its parent.

    Args:
        root, repo_id, fps, features, task_text: as for ``LeRobotWriter``.
        journal: the journal the episodes are saved to before :meth:`put`.
        image_writer_threads: LeRobot's PNG writer threads inside the child.
    """

    def __init__(
        self,
        root: Path,
        repo_id: str,
        fps: int,
        features: dict,
        task_text: str,
        journal: EpisodeJournal,
        image_writer_threads: int = 0,
    ) -> None:
        import lerobot.datasets.lerobot_dataset  # noqa: F401  (imported once, before the fork)

        ctx = mp.get_context("fork")
        self._indices, self._errors = ctx.Queue(), ctx.Queue()
        kwargs = _writer_kwargs(root, repo_id, fps, features, task_text, image_writer_threads)
        self._process = ctx.Process(
            target=_writer_main,
            args=(kwargs, str(journal.directory), os.getpid(), self._indices, self._errors),
            name="demoflow-writer",
            daemon=True,
        )
        self._process.start()
        self.busy_s = 0.0

    def put(self, episode: Episode) -> None:
        self._check()
        started = time.perf_counter()
        self._indices.put(episode.index)
        self.busy_s += time.perf_counter() - started

    def close(self) -> None:
        self._indices.put(None)
        self._process.join()
        self._check()
        if self._process.exitcode != 0:
            raise DataError(
                f"the dataset writer process exited with code {self._process.exitcode}",
                "collect",
                "see the stage log; re-run to resume from the journal",
            )

    def abort(self) -> None:
        if self._process.is_alive():
            self._process.kill()
        self._process.join()

    def _check(self) -> None:
        try:
            message = self._errors.get_nowait()
        except queue.Empty:
            if self._process.exitcode not in (None, 0):
                raise DataError(f"the dataset writer process died (exit code {self._process.exitcode})", "collect",
                                "re-run to resume from the journal") from None
            return
        self.abort()
        raise DataError(f"the dataset writer failed:\n{message}", "collect", "fix the cause and re-run (collect resumes)")
