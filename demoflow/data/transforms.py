"""Clean and truncate: pure functions from episodes to episodes (the RNG is passed in).

Nothing here reads or writes a dataset: the ``clean`` and ``truncate`` stages load episodes,
call these, and write the result as a NEW dataset. Each function returns a :class:`Result` with
the kept episodes and one :class:`Dropped` record per episode it removed, saying why.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from demoflow.data.episode import Episode
from demoflow.data.layout import ACTION, IMAGE, LIVES, SUCCESS
from demoflow.errors import ConfigError, DataError


@dataclass(frozen=True)
class Dropped:
    """One removed episode.

    Attributes:
        episode: its index in the input dataset.
        reason: why, e.g. ``"shorter than min_length=50 (31 frames)"``.
    """

    episode: int
    reason: str

    def to_json(self, stage: str) -> dict[str, Any]:
        return {"stage": stage, "episode": self.episode, "reason": self.reason}


@dataclass(frozen=True)
class Result:
    """Kept episodes (input order) and the dropped ones."""

    kept: list[Episode]
    dropped: list[Dropped] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def reasons(self) -> dict[str, int]:
        """Dropped counts per reason kind (the text before the first space-separated detail)."""
        counts: dict[str, int] = {}
        for d in self.dropped:
            kind = d.reason.split(" (")[0].split(":")[0]
            counts[kind] = counts.get(kind, 0) + 1
        return counts


def _require_input(episodes: Sequence[Episode], what: str) -> None:
    if not episodes:
        raise DataError(f"{what}: the input dataset has no episodes", what, "pass a dataset with at least one episode")


def rebase(episodes: Sequence[Episode], dataset_id: str) -> list[Episode]:
    """Point each episode's ``meta["source"]`` at itself in ``dataset_id`` (lineage for the child)."""
    out = []
    for ep in episodes:
        meta = dict(ep.meta)
        meta["source"] = {"dataset": dataset_id, "episode": ep.index, "start": 0, "stop": ep.length}
        meta.pop("cut", None)
        out.append(replace(ep, meta=meta))
    return out


# ---------------------------------------------------------------------------- clean
def validate_episode(
    ep: Episode,
    features: dict[str, dict[str, Any]],
    action_low: np.ndarray | None = None,
    action_high: np.ndarray | None = None,
    n_actions: int | None = None,
) -> list[str]:
    """What is wrong with ``ep`` against the dataset's features and the task's action space.

    Checks every feature's presence, dtype and per-frame shape (shape-(1,) features are (T,)),
    finite values in float features, and actions within bounds (continuous) or in
    ``[0, n_actions)`` (discrete). Video features are not decoded and not checked.

    Returns:
        One message per problem (empty: valid).
    """
    problems = []
    for key, ft in features.items():
        if ft["dtype"] == "video":
            continue
        if key not in ep.frames:
            problems.append(f"missing feature {key}")
            continue
        value = ep.frames[key]
        want_shape = tuple(ft["shape"])
        frame_shape = tuple(value.shape[1:])
        if ft["dtype"] == "image":
            ok_dtype, expected = value.dtype == np.uint8, "uint8"
        else:
            ok_dtype, expected = value.dtype == np.dtype(ft["dtype"]), ft["dtype"]
        if not ok_dtype:
            problems.append(f"{key} has dtype {value.dtype}, expected {expected}")
        if frame_shape != want_shape and not (want_shape == (1,) and frame_shape == ()):
            problems.append(f"{key} has frame shape {frame_shape}, expected {want_shape}")
        if np.issubdtype(value.dtype, np.floating) and not np.all(np.isfinite(value)):
            problems.append(f"non-finite values in {key}")
    for key, value in ep.terminal.items():
        if np.issubdtype(np.asarray(value).dtype, np.floating) and not np.all(np.isfinite(value)):
            problems.append(f"non-finite values in terminal {key}")
    actions = ep.frames.get(ACTION)
    if actions is not None and not problems:
        if n_actions is not None:
            bad = (actions < 0) | (actions >= n_actions)
            if np.any(bad):
                problems.append(f"actions outside [0, {n_actions}) at {int(np.argmax(bad))}")
        elif action_low is not None and action_high is not None:
            a = actions.reshape(len(actions), -1)
            tol = 1e-6
            if np.any(a < np.asarray(action_low).reshape(-1) - tol) or np.any(a > np.asarray(action_high).reshape(-1) + tol):
                problems.append("actions outside the action bounds")
    return problems


def clean(
    episodes: Sequence[Episode],
    features: dict[str, dict[str, Any]],
    *,
    min_length: int = 1,
    min_return: float | None = None,
    require_success: bool = False,
    drop_duplicates: bool = True,
    action_low: np.ndarray | None = None,
    action_high: np.ndarray | None = None,
    n_actions: int | None = None,
) -> Result:
    """Drop invalid, non-finite, short, low-return, unsuccessful and duplicate episodes.

    Rules are applied in that order; an episode is dropped for the first rule it breaks.

    Args:
        episodes: input episodes.
        features: the dataset's LeRobot features (what every episode must match).
        min_length: drop episodes with fewer frames.
        min_return: drop episodes whose return is below this (None: no rule).
        require_success: drop episodes without any ``next.success`` (needs that feature).
        drop_duplicates: drop an episode whose frames equal an earlier kept one's, bit for bit.
        action_low, action_high: continuous action bounds; n_actions: discrete action count.

    Returns:
        :class:`Result`; ``kept`` may be empty (the stage turns that into an error).
    """
    _require_input(episodes, "clean")
    if require_success and SUCCESS not in features:
        raise DataError(
            "require_success needs a next.success feature", "clean", "this task defines no success; drop require_success"
        )
    kept, dropped, seen = [], [], {}
    for ep in episodes:
        problems = validate_episode(ep, features, action_low, action_high, n_actions)
        reason = None
        if problems:
            nonfinite = [p for p in problems if p.startswith("non-finite")]
            reason = f"non-finite values: {'; '.join(nonfinite)}" if nonfinite else f"invalid: {'; '.join(problems)}"
        elif ep.length < min_length:
            reason = f"shorter than min_length={min_length} ({ep.length} frames)"
        elif min_return is not None and ep.ret < min_return:
            reason = f"return below min_return={min_return:g} ({ep.ret:.4g})"
        elif require_success and not ep.success:
            reason = "no success"
        elif drop_duplicates:
            digest = ep.digest()
            if digest in seen:
                reason = f"duplicate of episode {seen[digest]}"
            else:
                seen[digest] = ep.index
        if reason is None:
            kept.append(ep)
        else:
            dropped.append(Dropped(ep.index, reason))
    return Result(kept, dropped)


# ---------------------------------------------------------------------------- truncate
def first_life_lost(ep: Episode) -> int | None:
    """Number of frames up to and including the step that first loses a life (None: never).

    ``lives[t]`` is the count observed with frame t; the life is lost by the action of step t
    when the next count (frame t+1's, or the terminal one) is lower.
    """
    after = ep.next_lives()
    if after is None:
        raise DataError("one-life truncation needs a per-frame 'lives' feature", "truncate", "use an Atari dataset collected by demoflow")
    drops = np.flatnonzero(after < ep.frames[LIVES])
    return int(drops[0]) + 1 if drops.size else None


def truncate_one_life(episodes: Sequence[Episode]) -> Result:
    """Cut each episode at the first step where ``lives`` decreases (seed 000's one-life demos).

    The cut episode keeps the step that lost the life, ends there (``next.done``, terminated),
    and its terminal observation is the frame right after it. Episodes that never lose a life
    (they hit a time limit first) are kept whole, with a note.
    """
    _require_input(episodes, "truncate one-life")
    if LIVES not in episodes[0].frames:
        raise DataError(
            "one-life truncation needs a per-frame 'lives' feature, and this dataset has none",
            "truncate --mode one-life",
            "use it on Atari datasets (task.has_lives); use --mode horizon for other tasks",
        )
    kept, notes = [], []
    for ep in episodes:
        stop = first_life_lost(ep)
        if stop is None:
            notes.append(f"episode {ep.index} never loses a life: kept whole ({ep.length} frames)")
            kept.append(ep)
        else:
            cut = ep.cut(stop, reason="one-life")
            meta = dict(cut.meta, terminated=True, truncated=False, cut="one-life")
            kept.append(replace(cut, meta=meta))
    return Result(kept, [], notes)


def truncate_horizon(episodes: Sequence[Episode], horizon: int) -> Result:
    """Cut every episode at ``horizon`` steps (seed 001 fixes 400 for the UAV task).

    Shorter episodes are kept as they are; cut ones end truncated, their terminal observation
    being frame ``horizon`` of the original.
    """
    _require_input(episodes, "truncate horizon")
    if horizon < 1:
        raise ConfigError(f"horizon must be >= 1, got {horizon}", "truncate --horizon", "pass a positive number of steps")
    return Result([ep.cut(horizon, reason="horizon") if ep.length > horizon else ep for ep in episodes])


def subset(episodes: Sequence[Episode], n: int, *, sample: bool = False, pool: int | None = None, rng: np.random.Generator | None = None) -> Result:
    """The first ``n`` episodes, or ``n`` sampled without replacement from the first ``pool``.

    Seed 001 samples 5/10/20 demonstrations from 100 expert rollouts: ``subset(eps, 5,
    sample=True, pool=100, rng=np.random.default_rng(seed))``. Sampled episodes keep their
    dataset order.

    Args:
        episodes: input episodes.
        n: how many to keep.
        sample: sample (True) or take the first n (False).
        pool: sample from the first ``pool`` episodes (default: all).
        rng: the generator to sample with (required when ``sample``).
    """
    _require_input(episodes, "truncate subset")
    pool = len(episodes) if pool is None else pool
    if n < 1:
        raise ConfigError(f"subset size must be >= 1, got {n}", "truncate --n", "pass a positive count")
    if pool > len(episodes):
        raise DataError(f"cannot sample from the first {pool} episodes of a dataset of {len(episodes)}", "truncate --sample-from", f"use at most {len(episodes)}")
    if n > pool:
        raise DataError(f"asked for {n} episodes out of {pool}", "truncate --n", f"ask for at most {pool}")
    if sample:
        if rng is None:
            raise ConfigError("sampling a subset needs an rng", "truncate", "pass rng=np.random.default_rng(seed)")
        chosen = sorted(rng.choice(pool, size=n, replace=False).tolist())
    else:
        chosen = list(range(n))
    keep = set(chosen)
    kept = [episodes[i] for i in chosen]
    dropped = [Dropped(ep.index, f"not in the subset of {n}") for i, ep in enumerate(episodes) if i not in keep]
    return Result(kept, dropped)


# Score and lives areas of the 84×84 frames, (top, left, bottom, right) half-open, measured by eye
# on ALE v5 frames after AtariPreprocessing (area resize of 210×160): seed 000's "no-score"
# demonstrations black these out so a reward learner cannot read the score.
MASK_REGIONS: dict[str, tuple[tuple[int, int, int, int], ...]] = {
    "Breakout": ((0, 0, 6, 84),),
    "Seaquest": ((0, 0, 12, 84),),
    "Qbert": ((0, 0, 11, 84),),
    "SpaceInvaders": ((0, 0, 9, 84),),
    "BeamRider": ((0, 0, 11, 84), (72, 0, 78, 30)),
    "KungFuMaster": ((0, 0, 14, 84),),
    "BattleZone": ((70, 0, 80, 84),),
    "Centipede": ((73, 0, 79, 84),),
    "Krull": ((70, 0, 79, 84),),
    "TimePilot": ((0, 0, 13, 84), (70, 0, 78, 84)),
}


def game_of(task_name: str) -> str:
    """``Breakout-v5`` / ``ALE/Breakout-v5`` -> ``Breakout``."""
    return task_name.removeprefix("ALE/").split("-")[0]


def mask_regions_for(task_name: str) -> tuple[tuple[int, int, int, int], ...]:
    game = game_of(task_name)
    if game not in MASK_REGIONS:
        raise ConfigError(
            f"no default score/lives region for {task_name}",
            "truncate --mode mask-score",
            f"pass --mask TOP,LEFT,BOTTOM,RIGHT; defaults exist for: {', '.join(sorted(MASK_REGIONS))}",
        )
    return MASK_REGIONS[game]


def mask_score(episodes: Sequence[Episode], regions: Sequence[Sequence[int]], value: int = 0) -> Result:
    """Black out ``regions`` of every ``observation.image`` frame, terminal frames included.

    Args:
        episodes: input episodes (an image dataset).
        regions: (top, left, bottom, right) rectangles, half-open, in frame pixels.
        value: the fill value (0: black).
    """
    _require_input(episodes, "truncate mask-score")
    if IMAGE not in episodes[0].frames:
        raise DataError("mask-score needs an observation.image feature", "truncate --mode mask-score", "use it on Atari datasets")
    height, width = episodes[0].frames[IMAGE].shape[1:3]
    for region in regions:
        top, left, bottom, right = (int(v) for v in region)
        if not (0 <= top < bottom <= height and 0 <= left < right <= width):
            raise ConfigError(f"mask region {tuple(region)} is outside a {height}x{width} frame", "truncate --mask", "give TOP,LEFT,BOTTOM,RIGHT inside the frame")
    kept = []
    for ep in episodes:
        frames = dict(ep.frames)
        images = frames[IMAGE].copy()
        terminal = dict(ep.terminal)
        term = terminal[IMAGE].copy() if IMAGE in terminal else None
        for top, left, bottom, right in regions:
            images[:, top:bottom, left:right] = value
            if term is not None:
                term[top:bottom, left:right] = value
        frames[IMAGE] = images
        if term is not None:
            terminal[IMAGE] = term
        kept.append(replace(ep, frames=frames, terminal=terminal, meta=dict(ep.meta, masked=[list(r) for r in regions])))
    return Result(kept)


__all__ = [
    "MASK_REGIONS",
    "Dropped",
    "Result",
    "clean",
    "first_life_lost",
    "game_of",
    "mask_regions_for",
    "mask_score",
    "rebase",
    "subset",
    "truncate_horizon",
    "truncate_one_life",
    "validate_episode",
]
