"""Stage ``truncate``: cut, subsample or mask episodes into a NEW dataset.

    demoflow truncate --dataset <id> --mode one-life
    demoflow truncate --dataset <id> --mode horizon --horizon 400
    demoflow truncate --dataset <id> --mode subset --n 5 --sample --sample-from 100 --seed 0
    demoflow truncate --dataset <id> --mode mask-score

Modes (pure functions in :mod:`demoflow.data.transforms`):

- ``one-life``: cut each Atari episode at the first step where ``lives`` drops (seed 000's
  one-life demonstrations); needs the ``lives`` feature.
- ``horizon``: cut at ``horizon`` steps (seed 001 fixes 400 on the UAV task).
- ``subset``: the first ``n`` episodes, or ``n`` sampled with ``seed`` from the first
  ``sample_from`` (seed 001: 5/10/20 of 100).
- ``mask-score``: black out the score and lives area of every Atari frame (seed 000's no-score
  demos); the region defaults per game, ``mask`` overrides it.
"""

from __future__ import annotations

from typing import Any, Callable, Literal

from pydantic import Field

from demoflow.errors import ConfigError
from demoflow.stages.base import InputSlot, StageContext, StageParams, register_stage


class TruncateParams(StageParams):
    """Parameters of the ``truncate`` stage."""

    mode: Literal["one-life", "horizon", "subset", "mask-score"] = Field(
        description="one-life: cut at the first life lost (Atari); horizon: cut at `horizon` steps; "
        "subset: the first `n` episodes (or `n` sampled); mask-score: black out the Atari score and lives."
    )
    horizon: int | None = Field(None, ge=1, description="mode=horizon: steps to keep per episode.")
    n: int | None = Field(None, ge=1, description="mode=subset: number of episodes to keep.")
    sample: bool = Field(False, description="mode=subset: sample n episodes with `seed` instead of taking the first n.")
    sample_from: int | None = Field(None, ge=1, description="mode=subset with sample: sample from the first M episodes (default all).")
    seed: int = Field(0, description="mode=subset with sample: seed of the sampling.")
    mask: list[tuple[int, int, int, int]] | None = Field(
        None, description="mode=mask-score: (top, left, bottom, right) rectangles; default: the game's score and lives area."
    )
    task: str | None = Field(None, description="Task of the dataset (default: the one it records).")


def _needs(p: TruncateParams, field: str) -> Any:
    value = getattr(p, field)
    if value is None:
        raise ConfigError(f"truncate mode {p.mode!r} needs {field}", "truncate", f"pass --{field.replace('_', '-')} ...")
    return value


def _one_life(p: TruncateParams, source: Any) -> Any:
    from demoflow.data.transforms import truncate_one_life

    return truncate_one_life(source.episodes)


def _horizon(p: TruncateParams, source: Any) -> Any:
    from demoflow.data.transforms import truncate_horizon

    return truncate_horizon(source.episodes, _needs(p, "horizon"))


def _subset(p: TruncateParams, source: Any) -> Any:
    import numpy as np

    from demoflow.data.transforms import subset

    return subset(source.episodes, _needs(p, "n"), sample=p.sample, pool=p.sample_from, rng=np.random.default_rng(p.seed))


def _mask_score(p: TruncateParams, source: Any) -> Any:
    from demoflow.data.transforms import mask_regions_for, mask_score

    return mask_score(source.episodes, p.mask if p.mask is not None else mask_regions_for(source.task.name))


_MODES: dict[str, Callable[[TruncateParams, Any], Any]] = {
    "one-life": _one_life,
    "horizon": _horizon,
    "subset": _subset,
    "mask-score": _mask_score,
}

_REQUIRED = {"horizon": "horizon", "subset": "n"}


@register_stage(
    name="truncate",
    kind="dataset",
    version="1",
    params=TruncateParams,
    inputs={"dataset": InputSlot("dataset")},
    help="Cut episodes (one-life, horizon), take a subset, or mask the Atari score (new dataset).",
)
def run(ctx: StageContext) -> dict[str, Any]:
    from demoflow.data.derive import load_source, write_result

    p: TruncateParams = ctx.params
    if p.mode in _REQUIRED:  # fail before any frame is loaded
        _needs(p, _REQUIRED[p.mode])
    source = load_source(ctx.input("dataset"), p.task)
    return write_result(ctx, source, _MODES[p.mode](p, source), "truncate", p.mode)
