"""Stage ``evaluate``: score a policy on the TRUE reward over fixed evaluation seeds.

    demoflow evaluate --policy <id>                  # task.eval.episodes (200) from task.eval.seed

Episode k is reset with seed ``seed + k`` and ends as the task's env defines it (early
termination included, whatever the policy was trained with). Records per-episode return, length
and success, their mean / std (population) / median / min / max, the success rate, and the mean
return as % of the demonstration's return (the nearest dataset: the ``dataset`` input, else up
the policy's lineage) and % of the expert's (``eval_return_mean`` of the ``expert`` input, else
the nearest expert up the lineage), as seed 000's Table 2 rows do.

Files: ``episodes.csv`` (episode, seed, return, length, success) and ``evaluation.json`` (the
summary plus the references used).
"""

from __future__ import annotations

import csv
import json
from typing import Any

from pydantic import Field

from demoflow.stages.base import InputSlot, StageContext, StageParams, register_stage


class EvaluateParams(StageParams):
    """Parameters of the ``evaluate`` stage."""

    episodes: int | None = Field(None, ge=1, description="Evaluation episodes (default: the task's protocol, 200).")
    seed: int | None = Field(None, description="First evaluation seed; episode k uses seed + k (default: the task's).")
    deterministic: bool = Field(True, description="Act with the mode of the policy's distribution (False: sample).")
    horizon: int | None = Field(None, ge=1, description="Cut episodes at this many steps (default: the task's protocol).")
    checkpoint: str | None = Field(None, description="Evaluate a saved checkpoint (e.g. step-000050000, bc) instead of the final policy.")
    n_envs: int = Field(16, ge=1, description="Episodes played side by side (results do not depend on it when deterministic).")
    task: str | None = Field(None, description="Task name (default: the policy's).")


@register_stage(
    name="evaluate",
    kind="evaluation",
    version="1",
    params=EvaluateParams,
    inputs={
        "policy": InputSlot("policy"),
        "dataset": InputSlot("dataset", required=False),
        "expert": InputSlot("expert", required=False),
    },
    help="Score a policy on the true reward with fixed seeds (mean/std/median, % of demo and expert).",
)
def run(ctx: StageContext) -> dict[str, Any]:
    import torch

    from demoflow.rl.evaluation import run_episodes, summarise
    from demoflow.rl.lineage import demo_return, expert_return, find_ancestor, task_name_of
    from demoflow.rl.policy_io import load_policy, read_descriptor
    from demoflow.tasks import get_task

    p: EvaluateParams = ctx.params
    policy_art = ctx.input("policy")
    descriptor = read_descriptor(policy_art.path)
    task = get_task(p.task or descriptor.get("task") or task_name_of(ctx.store, [policy_art], None, "evaluate"))
    loaded = load_policy(policy_art.path, task, p.checkpoint)
    dataset = ctx.optional_input("dataset") or find_ancestor(ctx.store, [policy_art], "dataset")
    expert = ctx.optional_input("expert") or find_ancestor(ctx.store, [policy_art], "expert")
    demo_ret = demo_return(dataset) if dataset is not None else None
    expert_ret = expert_return(expert) if expert is not None else None

    episodes = p.episodes or task.eval.episodes
    first = task.eval.seed if p.seed is None else p.seed
    seeds = [first + k for k in range(episodes)]
    horizon = p.horizon or task.eval.horizon
    ctx.log.info("evaluating policy %s on %s: %d episodes from seed %d (%s)", policy_art.id, task.name, episodes, first,
                 "deterministic" if p.deterministic else "stochastic")
    threads = torch.get_num_threads()
    if task.modality == "state":
        torch.set_num_threads(1)
    try:
        with ctx.progress(episodes, f"evaluate {task.name}", unit="ep") as bar:
            results = run_episodes(
                lambda obs: loaded.act(obs, deterministic=p.deterministic), task, seeds, horizon, p.n_envs,
                on_episode=lambda r: bar.advance(1, ret=r.ret),
            )
    finally:
        torch.set_num_threads(threads)
    summary = summarise(results, demo_ret, expert_ret)
    with open(ctx.out / "episodes.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["episode", "seed", "return", "length", "success"])
        writer.writeheader()
        writer.writerows(r.row() for r in results)
    references = {"dataset": dataset.id if dataset else None, "expert": expert.id if expert else None}
    (ctx.out / "evaluation.json").write_text(json.dumps({**summary, "references": references}, indent=2) + "\n")
    ctx.log.info("return %.2f ± %.2f (median %.2f) over %d episodes", summary["return_mean"], summary["return_std"] or 0.0,
                 summary["return_median"] or 0.0, len(results))
    return {
        "task": task.name,
        "policy_algo": descriptor.get("algo"),
        "checkpoint": p.checkpoint,
        "seed": first,
        "deterministic": p.deterministic,
        "dataset": references["dataset"],
        "expert": references["expert"],
        **summary,
    }
