"""Stage ``expert``: make an expert artefact for a task (train SB3, a scripted controller, a zip).

    demoflow expert CartPole-v1 --algo ppo --steps 60000 --seed 0

Files of the artefact:

=============================  ============================================================
``expert.json``                descriptor read by :func:`demoflow.experts.load_expert`
``model.zip``                  the SB3 model (ppo, sac, zip)
``obs_rms.json``               frozen VecNormalize statistics (only when the expert normalises)
``checkpoints/step_<N>.zip``   models at 10 %, 50 % and 100 % of the budget (ppo, sac), each
                               with ``step_<N>.obs_rms.json`` when normalising
``hyperparams.json``           the resolved hyper-parameters (YAML entry + overrides)
``eval.json``                  returns, lengths and seeds of the evaluation episodes
=============================  ============================================================

Metrics: ``eval_return_mean``, ``eval_return_std``, ``train_steps``, ``algo``, ``task`` (plus
success rate, training time and the checkpoint steps).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path
from typing import Any, Callable, Literal

from pydantic import Field, model_validator

from demoflow.errors import ConfigError
from demoflow.stages.base import StageContext, StageParams, register_stage

DESCRIPTOR_FILE = "expert.json"  # = demoflow.experts.loading.DESCRIPTOR_FILE (kept light: no import)
MODEL_FILE = "model.zip"
OBS_RMS_FILE = "obs_rms.json"


class ExpertParams(StageParams):
    """Parameters of the ``expert`` stage."""

    task: str = Field(description="Task name, e.g. CartPole-v1 (see `demoflow tasks`).")
    algo: Literal["ppo", "sac", "scripted", "zip"] = Field(
        "ppo", description="ppo / sac: train SB3 on the true reward; scripted: a registered controller; zip: a user SB3 zip."
    )
    steps: int | None = Field(
        None, ge=1, description="Training budget in env steps (ppo/sac); default: the YAML's n_timesteps."
    )
    seed: int = Field(0, description="Training seed (torch, numpy, env i gets seed + i).")
    n_envs: int | None = Field(None, ge=1, description="Parallel training envs; default: the YAML's n_envs.")
    scripted: str | None = Field(None, description="Scripted expert name (algo=scripted); default: the task's own.")
    zip_path: str | None = Field(None, description="Path of a user-supplied SB3 zip (algo=zip).")
    zip_obs_rms: str | None = Field(
        None, description="JSON {mean, var} of the zip's VecNormalize statistics, if it was trained with them."
    )
    eval_episodes: int = Field(10, ge=0, description="Evaluation episodes on the true reward (task's eval seeds).")
    eval_horizon: int | None = Field(None, ge=1, description="Cap on evaluation episode steps; default: the task's horizon.")
    eval_deterministic: bool | None = Field(
        None, description="Evaluate with the policy's mode; default: the task's protocol (Atari samples)."
    )
    eval_checkpoints: bool = Field(False, description="Also evaluate the 10 % and 50 % checkpoints (ppo/sac).")
    overrides: dict[str, Any] = Field(
        default_factory=dict, description="Hyper-parameter overrides on top of the YAML entry (ppo/sac)."
    )
    zip_sha256: str | None = Field(
        None, description="sha256 of zip_path, filled in when params are resolved so a changed zip is a new artefact."
    )

    @model_validator(mode="before")
    @classmethod
    def _hash_user_zip(cls, values: Any) -> Any:
        # The artefact id hashes the resolved params: hashing the zip's bytes here makes the id
        # follow the file's contents, not only its path (DVC hashes its dependencies the same way).
        if isinstance(values, dict) and values.get("zip_path") and not values.get("zip_sha256"):
            path = Path(values["zip_path"]).expanduser()
            if path.is_file():
                values = {**values, "zip_sha256": hashlib.sha256(path.read_bytes()).hexdigest()}
        return values


def _write_json(path: Path, payload: Any) -> None:
    path.write_text(json.dumps(payload, indent=2, sort_keys=True, default=str) + "\n")


def _descriptor(task, source: str, algo: str, **fields: Any) -> dict[str, Any]:
    """The ``expert.json`` payload (see :mod:`demoflow.experts.loading`)."""
    base = {"task": task.name, "source": source, "algo": algo, "scripted": None, "model": None, "obs_rms": None,
            "checkpoints": []}  # fmt: skip
    return {**base, **fields}


def _train(ctx: StageContext, task) -> dict[str, Any]:
    from demoflow.experts import hyperparams
    from demoflow.experts.train import train_sb3

    p: ExpertParams = ctx.params
    if p.algo == "sac" and task.discrete:
        raise ConfigError(
            f"SAC needs a continuous action space; {task.name} is discrete", "expert --algo sac", "use --algo ppo"
        )
    entry = hyperparams.resolve(p.algo, task.name, p.overrides)
    hyperparams.algo_kwargs(p.algo, entry)  # refuse unknown keys before any work
    steps = int(p.steps or entry.get("n_timesteps", 100_000))
    n_envs = int(p.n_envs or entry.get("n_envs", 1))
    _write_json(ctx.out / "hyperparams.json", {**entry, "n_timesteps": steps, "n_envs": n_envs})
    ctx.log.info("training %s on %s: %d steps, %d envs, seed %d", p.algo.upper(), task.name, steps, n_envs, p.seed)
    with ctx.progress(steps, f"{p.algo} {task.name}", unit="step") as bar:
        result = train_sb3(
            task, p.algo, entry, steps, p.seed, n_envs, ctx.out, on_steps=lambda n, info: bar.advance(n, **info)
        )
    rate = result.steps / max(result.seconds, 1e-9)
    ctx.log.info("trained %d steps in %.1f s (%.0f steps/s)", result.steps, result.seconds, rate)
    descriptor = _descriptor(
        task,
        "sb3",
        p.algo,
        model=MODEL_FILE,
        obs_rms=OBS_RMS_FILE if result.normaliser is not None else None,
        checkpoints=[vars(c) for c in result.checkpoints],
    )
    return {
        "descriptor": descriptor,
        "train_steps": result.steps,
        "train_seconds": round(result.seconds, 2),
        "train_return_mean": result.train_return_mean,
        "checkpoint_steps": [c.step for c in result.checkpoints],
    }


def _scripted(ctx: StageContext, task) -> dict[str, Any]:
    from demoflow.experts.scripted import SCRIPTED_EXPERTS, scripted_for

    name = ctx.params.scripted
    if name is None:
        own = [n for n in scripted_for(task.name) if SCRIPTED_EXPERTS.get(n).tasks]
        if not own:
            raise ConfigError(
                f"task {task.name} has no scripted expert of its own",
                "expert --algo scripted",
                "pass --scripted random, or train one with --algo ppo",
            )
        name = own[0]
    SCRIPTED_EXPERTS.get(name, "expert --scripted")(task)  # unknown name / wrong task fail here
    return {"descriptor": _descriptor(task, "scripted", "scripted", scripted=name), "train_steps": 0, "scripted": name}


def _user_zip(ctx: StageContext, task) -> dict[str, Any]:
    from demoflow.experts.base import ObsNormaliser
    from demoflow.experts.sb3 import UNSAFE_ZIP_WARNING, check_zip_spaces, detect_algo, read_zip_data
    from demoflow.experts.sb3 import log as experts_log

    p: ExpertParams = ctx.params
    if not p.zip_path:
        raise ConfigError("algo=zip needs a zip", "expert --algo zip", "pass --zip-path PATH/TO/model.zip")
    source = Path(p.zip_path).expanduser()
    data = read_zip_data(source)
    check_zip_spaces(data, task, str(source))
    algo = detect_algo(data)
    ctx.log.warning(UNSAFE_ZIP_WARNING.format(path=source))
    experts_log.warning(UNSAFE_ZIP_WARNING.format(path=source))
    shutil.copyfile(source, ctx.out / MODEL_FILE)
    copied = hashlib.sha256((ctx.out / MODEL_FILE).read_bytes()).hexdigest()
    if p.zip_sha256 and copied != p.zip_sha256:
        raise ConfigError("the zip changed while it was being read", str(source), "run the stage again")
    rms = None
    if p.zip_obs_rms:
        ObsNormaliser.load(Path(p.zip_obs_rms).expanduser()).save(ctx.out / OBS_RMS_FILE)
        rms = OBS_RMS_FILE
    return {
        "descriptor": _descriptor(task, "sb3", algo, model=MODEL_FILE, obs_rms=rms),
        "train_steps": int(data.get("num_timesteps", 0) or 0),
        "zip_sha256": copied,
        "zip_algo": algo,
    }


_SOURCES: dict[str, Callable[[StageContext, Any], dict[str, Any]]] = {
    "ppo": _train,
    "sac": _train,
    "scripted": _scripted,
    "zip": _user_zip,
}


def _evaluate(ctx: StageContext, task, descriptor: dict[str, Any], checkpoint=None) -> dict[str, Any]:
    """Score the expert exactly as collect will load it (from the files just written)."""
    from demoflow.experts.evaluation import rollout_returns
    from demoflow.experts.loading import build_policy

    p: ExpertParams = ctx.params
    policy = build_policy(descriptor, ctx.out, checkpoint)
    label = "eval" if checkpoint is None else f"eval step {checkpoint}"
    with ctx.progress(p.eval_episodes, label, unit="ep") as bar:
        rollouts = rollout_returns(
            policy,
            task,
            p.eval_episodes,
            deterministic=_deterministic(p, task),
            horizon=p.eval_horizon,
            on_episode=lambda r, n: bar.advance(1, ep_return=r),
        )
    return rollouts.to_json(task.eval.success_threshold)


def _deterministic(p: ExpertParams, task) -> bool:
    return task.eval.deterministic if p.eval_deterministic is None else p.eval_deterministic


@register_stage(
    name="expert",
    kind="expert",
    version="1",
    params=ExpertParams,
    cli_argument="task",
    help="Make an expert for a task: train SB3 (ppo/sac) on the true reward, or wrap a scripted controller "
    "or an SB3 zip.",
)
def run(ctx: StageContext) -> dict[str, Any]:
    from demoflow.experts.train import torch_threads

    with torch_threads() as threads:
        ctx.log.info("torch threads: %d ($DEMOFLOW_TORCH_THREADS)", threads)
        return _run(ctx)


def _run(ctx: StageContext) -> dict[str, Any]:
    from demoflow.tasks import get_task

    p: ExpertParams = ctx.params
    task = get_task(p.task)
    ctx.label = f"{task.name.lower()}-{p.algo}"
    made = _SOURCES[p.algo](ctx, task)
    descriptor = made.pop("descriptor")
    _write_json(ctx.out / DESCRIPTOR_FILE, descriptor)
    evaluation: dict[str, Any] = {"final": _evaluate(ctx, task, descriptor)} if p.eval_episodes > 0 else {}
    if p.eval_checkpoints and p.eval_episodes > 0:
        for point in descriptor["checkpoints"]:
            if point["fraction"] < 1.0:
                key = f"{round(point['fraction'] * 100)}%"
                evaluation[key] = _evaluate(ctx, task, descriptor, checkpoint=point["step"])
    protocol = {"deterministic": _deterministic(p, task), "horizon": p.eval_horizon or task.eval.horizon}
    _write_json(ctx.out / "eval.json", {"task": task.name, **protocol, **evaluation})
    final = evaluation.get("final", {})
    metrics = {
        "task": task.name,
        "algo": p.algo,
        "eval_return_mean": final.get("mean"),
        "eval_return_std": final.get("std"),
        "eval_success_rate": final.get("success_rate"),
        "eval_episodes": final.get("episodes", 0),
        **made,
    }
    for key, value in evaluation.items():
        if key != "final":
            metrics[f"eval_return_mean_{key.rstrip('%')}pct"] = value["mean"]
    ctx.log.info("expert %s on %s: eval return %s ± %s", p.algo, task.name, final.get("mean"), final.get("std"))
    return metrics
