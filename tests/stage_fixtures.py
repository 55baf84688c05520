"""Tiny stages used only by the foundation tests (registered on import)."""

from __future__ import annotations

import time

from pydantic import Field

from demoflow.stages.base import STAGES, InputSlot, StageContext, StageParams, register_stage


class WriteParams(StageParams):
    """Parameters of the ``tiny-write`` test stage."""

    text: str = Field("hello", description="Text to write.")
    seed: int = Field(0, description="A matrix-able number.")
    chunks: int = Field(1, ge=1, description="Files to write.")
    delay_s: float = Field(0.0, ge=0, description="Sleep between files (to be killed mid-write).")


def _write(ctx: StageContext) -> dict:
    upstream = [a.id for items in ctx.inputs.values() for a in items]
    with ctx.progress(ctx.params.chunks, "write", unit="file") as bar:
        for k in range(ctx.params.chunks):
            (ctx.out / f"part-{k:03d}.txt").write_text(f"{ctx.params.text} {ctx.params.seed} {upstream}\n")
            time.sleep(ctx.params.delay_s)
            bar.advance(1)
    return {"chunks": ctx.params.chunks, "seed": ctx.params.seed}


if "tiny-write" not in STAGES:
    register_stage(name="tiny-write", kind="report", version="1", params=WriteParams, help="test stage")(_write)
    register_stage(
        name="tiny-follow",
        kind="report",
        version="1",
        params=WriteParams,
        inputs={"source": InputSlot("report"), "extra": InputSlot("report", required=False, many=True)},
        help="test stage with inputs",
    )(_write)
