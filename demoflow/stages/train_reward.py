"""Stage ``train_reward``: fit a registered reward learner on a demonstration dataset.

    demoflow train_reward --dataset <dataset id> --learner vperl --epochs 50000

The dataset is read as learner transitions (s_t, a_t, s_{t+1}) with
:func:`demoflow.data.lerobot_io.load_transitions`; for state tasks whose expert normalised its
observations, the expert's frozen statistics (``obs_rms.json`` up the lineage) are attached, so
the reward model scores normalised inputs in training and at PPO time alike (VPERL-NOTES §7).

Adversarial learners (``gail``, ``vail``) only record the demonstrations here: their
discriminator is trained alongside the policy, in ``finetune``. Behavioural cloning is not a
reward learner: it is ``finetune algo=bc`` (and ``bc+ppo``, ``bc+gail``, ...), which clones into
the very policy network PPO then optimises.

Files: the learner's own (``model.safetensors``, ``config.json``, ``demos.safetensors`` for
adversarial ones), ``history.csv`` (one row of mean losses per epoch) and ``fit.json`` (the
learner's full fit metrics). Metrics: the learner, its final losses, and statistics of its
reward on the demonstration itself (``demo_reward_mean/std/min/max``).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

from pydantic import Field

from demoflow.stages.base import InputSlot, StageContext, StageParams, register_stage


class TrainRewardParams(StageParams):
    """Parameters of the ``train_reward`` stage."""

    learner: str = Field(description="Registered reward learner: vperl, vperl-abt, vperl-transition, perl, supervised-perl, giril, vin, gail, vail.")
    config: dict[str, Any] = Field(default_factory=dict, description="Learner hyper-parameter overrides (its Config fields).")
    epochs: int | None = Field(None, ge=1, description="Training epochs (overrides config.epochs; learners without epochs ignore it).")
    seed: int = Field(0, description="Seeds initialisation, subsampling and shuffling (seed 000: one reward model, seed 0).")
    task: str | None = Field(None, description="Task the dataset was recorded on (default: found up the lineage).")
    obs_stats: bool = Field(True, description="Attach the expert's frozen observation statistics (state tasks) when found.")


def _attach_expert_stats(ctx: StageContext, transitions: Any) -> tuple[Any, str | None]:
    """Transitions with the nearest expert's ``obs_rms`` as obs_mean / obs_std, if it has one."""
    import numpy as np

    from demoflow.rl.lineage import find_ancestor

    if transitions.is_image or transitions.obs_mean is not None:
        return transitions, None
    expert = find_ancestor(ctx.store, [ctx.input("dataset")], "expert")
    if expert is None or not (Path(expert.path) / "obs_rms.json").is_file():
        return transitions, None
    from demoflow.experts.base import ObsNormaliser

    rms = ObsNormaliser.load(Path(expert.path) / "obs_rms.json")
    if rms.mean.shape != transitions.obs.shape[1:]:
        return transitions, None
    std = np.sqrt(rms.var + rms.epsilon).astype(np.float32)
    return replace(transitions, obs_mean=rms.mean.astype(np.float32), obs_std=std), expert.id


def _config(learner_cls: Any, params: TrainRewardParams) -> dict[str, Any]:
    config = dict(params.config)
    if params.epochs is not None and "epochs" in learner_cls.Config.model_fields:
        config["epochs"] = params.epochs
    return config


def _write_history(path: Path, history: list[dict[str, Any]]) -> None:
    keys = list(dict.fromkeys(k for row in history for k in row))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, restval="")
        writer.writeheader()
        writer.writerows(history)


def _finite(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@register_stage(
    name="train_reward",
    kind="reward_model",
    version="1",
    params=TrainRewardParams,
    inputs={"dataset": InputSlot("dataset")},
    help="Fit a reward learner (vPERL, GIRIL, VIN, GAIL, VAIL, ...) on a demonstration dataset.",
)
def run(ctx: StageContext) -> dict[str, Any]:
    import numpy as np
    import torch

    from demoflow.data.lerobot_io import load_transitions
    from demoflow.rewards import REWARD_LEARNERS, make_learner
    from demoflow.rl.lineage import task_name_of
    from demoflow.rl.reward_wrapper import score
    from demoflow.tasks import get_task

    p: TrainRewardParams = ctx.params
    learner_cls = REWARD_LEARNERS.get(p.learner, "train_reward params 'learner'")
    dataset = ctx.input("dataset")
    task = get_task(task_name_of(ctx.store, [dataset], p.task, "train_reward"))
    transitions = load_transitions(dataset.path, task)
    expert_id = None
    if p.obs_stats:
        transitions, expert_id = _attach_expert_stats(ctx, transitions)
    learner = make_learner(p.learner, _config(learner_cls, p))
    ctx.log.info(
        "fitting %s on %d transitions of %s (dataset %s%s)", p.learner, len(transitions), task.name, dataset.id,
        f", obs stats of expert {expert_id}" if expert_id else "",
    )
    epochs = int(getattr(learner.config, "epochs", 0) or 0)
    threads = torch.get_num_threads()
    if not transitions.is_image:
        torch.set_num_threads(1)  # small MLP/1-D conv nets: one thread is fastest and fair to parallel runs
    try:
        with ctx.progress(max(epochs, 1), f"{p.learner} {task.name}", unit="epoch") as bar:
            def progress(epoch: int, row: dict[str, float]) -> None:
                shown = {k: v for k, v in row.items() if k in ("loss", "recon", "kl", "action", "accuracy")}
                bar.advance(1, **shown)

            fit = learner.fit(transitions, seed=p.seed, progress=progress)
        learner.save(ctx.out)
        demo_r = score(learner, transitions.obs, transitions.actions, transitions.next_obs)
    finally:
        torch.set_num_threads(threads)
    history = fit.get("history") or []
    if history:
        _write_history(ctx.out / "history.csv", history)
    (ctx.out / "fit.json").write_text(json.dumps({k: v for k, v in fit.items() if k != "history"}, indent=2, default=str) + "\n")
    metrics: dict[str, Any] = {
        "learner": p.learner,
        "task": task.name,
        "adversarial": bool(learner_cls.adversarial),
        "transitions": len(transitions),
        "epochs": epochs or None,
        "obs_stats_from": expert_id,
        "demo_reward_mean": float(np.mean(demo_r)),
        "demo_reward_std": float(np.std(demo_r)),
        "demo_reward_min": float(np.min(demo_r)),
        "demo_reward_max": float(np.max(demo_r)),
    }
    for key, value in fit.items():
        if key != "history" and isinstance(value, (int, float, str, bool)) and key not in metrics:
            metrics[key] = _finite(value)
    return metrics
