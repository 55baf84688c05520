"""Stage ``clean``: validate a dataset against its task and drop bad episodes (a NEW dataset).

    demoflow clean --dataset <id> --min-length 50 --min-return 100

Drops, in this order: episodes that do not match the task's features (dtype, shape) or action
space (bounds, discrete range), with NaN/inf values, shorter than ``min_length``, with a return
below ``min_return``, without success (``require_success``), and exact duplicates of an earlier
episode. Every drop and its reason goes to the manifest (``dropped_episodes``), the lineage in
``meta/demoflow/dataset.json`` and the card. The input is never modified.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field

from demoflow.stages.base import InputSlot, StageContext, StageParams, register_stage


class CleanParams(StageParams):
    """Parameters of the ``clean`` stage."""

    min_length: int = Field(1, ge=1, description="Drop episodes with fewer frames.")
    min_return: float | None = Field(None, description="Drop episodes whose return is below this.")
    require_success: bool = Field(False, description="Drop episodes that never report success (tasks with next.success).")
    drop_duplicates: bool = Field(True, description="Drop episodes identical, frame for frame, to an earlier one.")
    task: str | None = Field(None, description="Task to validate against (default: the one the dataset records).")


@register_stage(
    name="clean",
    kind="dataset",
    version="1",
    params=CleanParams,
    inputs={"dataset": InputSlot("dataset")},
    help="Validate a dataset and drop invalid, short, low-return or duplicate episodes (new dataset).",
)
def run(ctx: StageContext) -> dict[str, Any]:
    from demoflow.data.derive import action_bounds, load_source, write_result
    from demoflow.data.transforms import clean

    p: CleanParams = ctx.params
    source = load_source(ctx.input("dataset"), p.task)
    result = clean(
        source.episodes,
        source.handle.features,
        min_length=p.min_length,
        min_return=p.min_return,
        require_success=p.require_success,
        drop_duplicates=p.drop_duplicates,
        **action_bounds(source.task),
    )
    return write_result(ctx, source, result, "clean", "clean")
