"""Stage ``finetune``: optimise a policy on a learned reward (or the true one), with BC/GAIL combos.

    demoflow finetune --reward_model <id> --steps 300000 --termination hidden --seed 1
    demoflow finetune --dataset <id> --algo bc+ppo --steps 100000

``algo`` is a sequence (:mod:`demoflow.rl.sequences`): ``ppo`` / ``trpo`` on the reward model
when one is given (a GAIL/VAIL model is then trained online: that is GAIL), else on the true
reward; ``bc`` alone; ``bc+ppo``; ``gail``; ``bc+gail``; ``gail+ppo`` and ``bc+gail+ppo`` (the
budget split equally between GAIL and PPO, the PPO half on the env's reward, seed 002 §4.3).
BC needs the dataset; when it is not given it is taken from the reward model's own input.

The learned reward replaces the env's inside a VecEnv wrapper, computed in one batch over all
envs (:mod:`demoflow.rl.reward_wrapper`); ``termination: hidden`` trains with a fixed horizon and
an absorbing state after the true termination (:mod:`demoflow.rl.envs`), so that a reward that
is positive everywhere cannot win by survival alone.

Files (:mod:`demoflow.rl.policy_io`): ``policy.safetensors`` + ``policy.json`` (what evaluate
loads), ``model.zip`` (SB3), ``curves.csv`` (per training episode: phase, env_steps,
true_return, learned_return, length, true_length), ``rollouts.csv`` (per update: fps, mean
returns, discriminator terms), ``checkpoints/step-<N>/`` (and ``checkpoints/bc/`` after a BC
warm start), ``finetune.json`` (resolved settings), ``bc.json``, ``discriminator/``.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from demoflow.stages.base import InputSlot, StageContext, StageParams, register_stage


class FinetuneParams(StageParams):
    """Parameters of the ``finetune`` stage."""

    task: str | None = Field(None, description="Task name (default: found up the inputs' lineage).")
    algo: str = Field("ppo", description="ppo, trpo, bc, bc+ppo, bc+trpo, gail, bc+gail, gail+ppo, bc+gail+ppo.")
    generator: Literal["ppo", "trpo"] = Field("ppo", description="RL algorithm of GAIL phases and of ppo-named phases.")
    steps: int = Field(100_000, ge=0, description="Env steps of all RL phases together (split equally between them).")
    seed: int = Field(0, description="Training seed (model init, env seeds, BC shuffling).")
    n_envs: int | None = Field(None, ge=1, description="Parallel envs (default: the hyper-parameter profile's).")
    profile: str | None = Field(None, description="Profile in demoflow/rl/hyperparams.yaml (default: the task family's).")
    overrides: dict[str, Any] = Field(default_factory=dict, description="Profile overrides: SB3 arguments, n_envs, lr_schedule, policy.")
    reward_normalize: bool = Field(True, description="Divide rewards by the running std of the discounted return (GIRIL standardize).")
    normalize_obs: bool | None = Field(
        None, description="Normalise policy observations with running statistics, saved frozen (default: the profile's; continuous: on)."
    )
    termination: Literal["env", "hidden"] = Field(
        "env", description="env: the env's early termination; hidden: absorbing state until a fixed horizon."
    )
    horizon: int | None = Field(None, ge=1, description="Fixed horizon for termination=hidden (default: the env's time limit).")
    bc_epochs: int = Field(150, ge=1, description="BC epochs for sequences with a BC phase (seed 002: 150).")
    bc: dict[str, Any] = Field(default_factory=dict, description="BC setting overrides: batch_size, ent_weight, l2_weight, learning_rate.")
    checkpoints: list[int] = Field(default_factory=list, description="Env steps at which to save the policy.")


def _config(p: FinetuneParams) -> Any:
    from demoflow.rl.train import FinetuneConfig

    fields = p.model_dump(exclude={"task"})
    fields["checkpoints"] = tuple(sorted(set(fields["checkpoints"])))
    return FinetuneConfig(**fields)


@register_stage(
    name="finetune",
    kind="policy",
    version="1",
    params=FinetuneParams,
    inputs={
        "reward_model": InputSlot("reward_model", required=False),
        "dataset": InputSlot("dataset", required=False),
    },
    help="Train a policy (PPO/TRPO, BC, GAIL and their sequences) on a learned or the true reward.",
)
def run(ctx: StageContext) -> dict[str, Any]:
    import torch

    from demoflow.rl.lineage import find_ancestor, task_name_of
    from demoflow.rl.sequences import SEQUENCES
    from demoflow.rl.train import run_finetune
    from demoflow.tasks import get_task

    p: FinetuneParams = ctx.params
    cfg = _config(p)
    seq = SEQUENCES.get(p.algo, "finetune params 'algo'")
    reward_art = ctx.optional_input("reward_model")
    dataset_art = ctx.optional_input("dataset")
    given = [a for a in (reward_art, dataset_art) if a is not None]
    task = get_task(task_name_of(ctx.store, given, p.task, "finetune"))

    reward_model = None
    if reward_art is not None and not seq.rl_phases:
        ctx.log.warning("algo %s runs no RL phase: reward model %s is not used", p.algo, reward_art.id)
    if reward_art is not None:
        from demoflow.rewards import load_reward_model

        reward_model = load_reward_model(reward_art.path)
        ctx.log.info("reward model %s (%s)", reward_art.id, reward_art.manifest.params.get("learner"))
    demos = None
    if seq.needs_demos:
        if dataset_art is None and reward_art is not None:
            dataset_art = find_ancestor(ctx.store, [reward_art], "dataset")
        if dataset_art is not None:
            from demoflow.data.lerobot_io import load_transitions

            demos = load_transitions(dataset_art.path, task)
            ctx.log.info("demonstrations for BC: dataset %s, %d pairs", dataset_art.id, len(demos))

    threads = torch.get_num_threads()
    if task.modality == "state":
        torch.set_num_threads(1)  # MLP policies: one thread is fastest on these 2-core machines
    try:
        result = run_finetune(task, cfg, ctx.out, reward_model, demos, ctx.progress, ctx.log)
    finally:
        torch.set_num_threads(threads)
    return {
        "task": task.name,
        "learner": reward_art.manifest.params.get("learner") if reward_art is not None else None,
        "bc_dataset": dataset_art.id if demos is not None and dataset_art is not None else None,
        **result.metrics,
    }
