"""Stage ``collect``: roll an expert out into a LeRobot v3.0 dataset with a card.

    demoflow collect --expert <expert id> --episodes 20 --seed 0 --mode deterministic

Episode k resets the env with seed ``seed + k`` (and seeds its noise with it). The dataset root
is the artefact directory ``datasets/<task>-collect-<id>``; see :mod:`demoflow.data.layout` for
its files and :mod:`demoflow.data.collection` for how a killed collect resumes at its last
finished episode (never leaving half an episode).

Metrics: ``episodes``, ``frames``, ``return_mean/std/min/max``, ``length_mean``,
``success_rate`` (tasks with success), ``frames_per_s``, ``resumed_from``.
"""

from __future__ import annotations

import os
import time
from typing import Any, Literal

from pydantic import Field

from demoflow.stages.base import ADDED_LATER, InputSlot, StageContext, StageParams, register_stage


class CollectParams(StageParams):
    """Parameters of the ``collect`` stage."""

    episodes: int = Field(20, ge=1, description="Episodes to record.")
    seed: int = Field(0, description="Env seed of episode 0; episode k uses seed + k.")
    mode: Literal["deterministic", "stochastic", "noise"] = Field(
        "deterministic",
        description="deterministic: the expert's mode action; stochastic: sample its distribution; "
        "noise: deterministic plus epsilon / noise_std (suboptimal demonstrations).",
    )
    epsilon: float = Field(0.0, ge=0.0, le=1.0, description="mode=noise: probability of a uniformly random action.")
    noise_std: float = Field(
        0.0, ge=0.0, description="mode=noise, continuous actions: Gaussian noise std as a fraction of half the action range."
    )
    max_steps: int | None = Field(None, ge=1, description="Cut episodes after this many steps (default: the env's limit).")
    checkpoint: str | None = Field(
        None,
        description="Roll out an earlier checkpoint of a trained expert: '10%', '50%' or '100%' "
        "(the demo-optimality ablation of seed 000); default: the final model.",
        json_schema_extra=ADDED_LATER,
    )
    video: bool = Field(False, description="Also store rendered frames as video (MuJoCo uses MUJOCO_GL=egl).")
    video_size: int = Field(240, ge=16, le=1024, description="Render width and height in pixels (MuJoCo tasks).")


@register_stage(
    name="collect",
    kind="dataset",
    version="1",
    params=CollectParams,
    inputs={"expert": InputSlot("expert")},
    resumable=True,
    help="Roll out an expert into a LeRobot dataset (with a card); resumes after a kill.",
)
def run(ctx: StageContext) -> dict[str, Any]:
    from demoflow.data.cards import write_card
    from demoflow.data.collection import collect_dataset
    from demoflow.data.collector import RolloutSpec
    from demoflow.data.layout import repo_id_for, task_label
    from demoflow.data.lerobot_io import return_stats, write_dataset_meta
    from demoflow.data.provenance import LICENSE, expert_meta, lineage_entry, task_meta
    from demoflow.experts import load_expert
    from demoflow.tasks import get_task

    p: CollectParams = ctx.params
    source = ctx.input("expert")
    task = get_task(source.manifest.params["task"])
    ctx.label = task_label(task.name, "collect")
    repo_id = repo_id_for(ctx.label, ctx.artefact_id)
    expert = load_expert(source, checkpoint=p.checkpoint)
    spec = RolloutSpec(mode=p.mode, epsilon=p.epsilon, noise_std=p.noise_std, max_steps=p.max_steps, render=p.video)
    env_kwargs: dict[str, Any] = {}
    if p.video:
        os.environ.setdefault("MUJOCO_GL", "egl")
        if task.family == "mujoco":
            env_kwargs = {"width": p.video_size, "height": p.video_size}
    meta = {
        "stage": "collect",
        "artefact_id": ctx.artefact_id,
        "task": task_meta(task),
        "task_text": task.name,
        "expert": {**expert_meta(source, expert), "checkpoint": p.checkpoint or "final"},
        "collect": p.model_dump(mode="json"),
        "license": LICENSE,
    }
    if ctx.out.exists():
        ctx.log.info("resuming from the partial output in %s", ctx.out)
    started = time.perf_counter()
    with ctx.progress(p.episodes, f"collect {task.name}", unit="ep") as bar:

        def on_episode(ep, result) -> None:  # noqa: ANN001
            if bar.done == 0 and result.resumed_from:
                bar.advance(result.resumed_from)
            rate = result.new_frames / max(time.perf_counter() - started, 1e-9)
            bar.advance(1, frames_per_s=round(rate), mean_return=float(result.returns.mean()))

        result = collect_dataset(
            ctx.out,
            task,
            expert,
            episodes=p.episodes,
            seed=p.seed,
            spec=spec,
            repo_id=repo_id,
            task_text=task.name,
            dataset_meta=meta,
            on_episode=on_episode,
            make_env_kwargs=env_kwargs,
        )
    meta["repo_id"] = repo_id
    meta["lineage"] = [lineage_entry("collect", ctx.artefact_id, meta["collect"], result.episodes, input_id=source.id)]
    write_dataset_meta(ctx.out, meta)
    write_card(ctx.out)
    if result.resumed_from and not result.complete_before:
        ctx.log.info("resumed at episode %d of %d", result.resumed_from, p.episodes)
    rate = result.new_frames / max(result.seconds, 1e-9)
    ctx.log.info("collected %d episodes, %d frames (%.0f new frames/s, writer %s)", len(result.episodes), result.frames, rate, result.extra.get("writer"))
    successes = [e.success for e in result.episodes if e.success is not None]
    return {
        "task": task.name,
        "episodes": len(result.episodes),
        "frames": result.frames,
        **return_stats(result.returns),
        "length_mean": result.frames / max(len(result.episodes), 1),
        "success_rate": (sum(successes) / len(successes)) if successes else None,
        "frames_per_s": round(rate, 1),
        "resumed_from": result.resumed_from,
        "expert": source.id,
    }
