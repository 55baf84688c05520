"""Policy optimisation on a learned (or the true) reward: the engine of the finetune stage.

:func:`run_finetune` builds one SB3 PPO (or sb3-contrib TRPO) model with the profile's settings
(``hyperparams.yaml``), then runs the phases of the chosen sequence (:mod:`demoflow.rl.sequences`)
on it: BC trains ``model.policy`` in place, and each RL phase calls ``model.learn`` on a fresh
VecEnv stack

    DummyVecEnv(n_envs × [Monitor -> (AbsorbingTermination)])   raw obs, true reward
      -> LearnedRewardVecEnv(reward model or None)                learned reward, returns in info
      -> VecNormalize(norm_obs?, norm_reward?)                     optional standardisation

so the reward model always sees raw observations and the policy sees the normalised ones. Every
phase keeps the step counter running, so checkpoints, curves and the linear learning-rate decay
refer to env steps over the whole run.

Files written into ``out`` are listed in :mod:`demoflow.rl.policy_io`.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import time
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, ContextManager

import numpy as np

from demoflow.data.types import Transitions
from demoflow.errors import ConfigError, DataError
from demoflow.experts.base import ObsNormaliser
from demoflow.rl.bc import BCResult, train_bc
from demoflow.rl.callbacks import CURVE_COLUMNS, FinetuneCallback, LinearDecay, RunLog, StepCounter
from demoflow.rl.envs import TERMINATIONS, make_vec_env
from demoflow.rl.hyperparams import RLConfig, bc_defaults, generator_class, policy_kwargs, resolve_rl_config
from demoflow.rl.policy_io import CHECKPOINTS_DIR, save_weights, write_descriptor
from demoflow.rl.reward_wrapper import LearnedRewardVecEnv
from demoflow.rl.sequences import SEQUENCES, Sequence, split_budget

#: ``progress_factory(total, description, unit)`` -> a context manager whose value has
#: ``advance(n, **info)`` (the stage passes ``ctx.progress``).
ProgressFactory = Callable[[int, str, str], ContextManager[Any]]


@dataclass(frozen=True)
class FinetuneConfig:
    """Everything that defines a finetune run (the finetune stage's params, minus the task).

    Attributes:
        algo: a registered sequence (``ppo``, ``trpo``, ``bc``, ``bc+ppo``, ``gail``, ``bc+gail``,
            ``gail+ppo``, ``bc+gail+ppo``, ``bc+trpo``).
        generator: RL class of the GAIL phases and of ``ppo``-named phases ("ppo" or "trpo").
        steps: env steps of all RL phases together (split equally between them); SB3 rounds
            each phase up to whole rollouts.
        seed: seeds the model, the envs (env i of phase k: seed + 1000·k + i) and BC shuffling.
        n_envs: parallel envs (None: the profile's).
        profile: hyper-parameter profile (None: the task family's).
        overrides: profile overrides (``learning_rate``, ``n_steps``, ``policy``, ...).
        reward_normalize: divide rewards by the running std of the discounted return.
        normalize_obs: normalise policy observations with running statistics (frozen copy
            saved as ``obs_rms.json``; initialised from the demos when BC runs); None: the
            profile's choice (continuous: on, as Kostrikov's MuJoCo PPO; Atari: off).
        termination: "env" or "hidden" (see :mod:`demoflow.rl.envs`).
        horizon: fixed episode length for "hidden" (None: the env's time limit).
        bc_epochs: BC epochs of the ``bc`` phase.
        bc: overrides of the BC settings in ``hyperparams.yaml`` (batch_size, ent_weight, ...).
        checkpoints: env steps at which to save the policy.
    """

    algo: str = "ppo"
    generator: str = "ppo"
    steps: int = 100_000
    seed: int = 0
    n_envs: int | None = None
    profile: str | None = None
    overrides: dict[str, Any] = field(default_factory=dict)
    reward_normalize: bool = True
    normalize_obs: bool | None = None
    termination: str = "env"
    horizon: int | None = None
    bc_epochs: int = 150
    bc: dict[str, Any] = field(default_factory=dict)
    checkpoints: tuple[int, ...] = ()


@dataclass
class FinetuneResult:
    """The outcome of :func:`run_finetune`.

    Attributes:
        metrics: headline numbers (JSON-able), see :func:`run_finetune`.
        log: per-episode and per-rollout records.
        model: the trained SB3 model.
    """

    metrics: dict[str, Any]
    log: RunLog
    model: Any


@dataclass(frozen=True)
class _Phase:
    kind: str
    steps: int
    learned: bool  # optimises the reward model (else the true reward)


def _plan(seq: Sequence, cfg: FinetuneConfig, reward_model: Any, demos: Transitions | None) -> list[_Phase]:
    adversarial = bool(getattr(reward_model, "adversarial", False))
    if seq.needs_demos and demos is None:
        raise DataError(f"algo {seq.name!r} clones demonstrations but got no dataset", "finetune", "give a dataset input")
    if seq.needs_adversarial and not adversarial:
        raise DataError(
            f"algo {seq.name!r} needs an adversarial reward model (GAIL or VAIL)",
            "finetune",
            "train one with `train_reward learner=gail` (or vail) and pass it as reward_model",
        )
    rl = seq.rl_phases
    budget = split_budget(cfg.steps, len(rl))
    phases = [_Phase("bc", 0, False)] if seq.needs_demos else []
    for kind, steps in zip(rl, budget):
        learned = kind == "gail" or (kind == "rl" and reward_model is not None)
        phases.append(_Phase(kind, steps, learned))
    return phases


def _device(rl: RLConfig) -> str:
    return "cpu" if rl.policy["type"] == "mlp" else "auto"


def _build_env(task: Any, cfg: FinetuneConfig, rl: RLConfig, reward_model: Any, record: bool, seed: int, obs_rms: Any):
    """The phase's VecEnv stack; returns (top, LearnedRewardVecEnv)."""
    from stable_baselines3.common.vec_env import VecNormalize

    wrapper = LearnedRewardVecEnv(make_vec_env(task, rl.n_envs, seed, cfg.termination, cfg.horizon), reward_model, record)
    if not (cfg.reward_normalize or cfg.normalize_obs):
        return wrapper, wrapper
    gamma = float(rl.kwargs.get("gamma", 0.99))
    top = VecNormalize(
        wrapper, norm_obs=cfg.normalize_obs, norm_reward=cfg.reward_normalize, gamma=gamma, clip_obs=10.0, clip_reward=1e6
    )
    if obs_rms is not None:
        top.obs_rms = copy.deepcopy(obs_rms)  # observation statistics carry over between phases
    return top, wrapper


def _obs_norm_of(venv: Any, normalize_obs: bool) -> ObsNormaliser | None:
    from stable_baselines3.common.vec_env import VecNormalize

    return ObsNormaliser.from_vec_normalize(venv) if normalize_obs and isinstance(venv, VecNormalize) else None


def _validate(cfg: FinetuneConfig) -> Sequence:
    seq = SEQUENCES.get(cfg.algo, "finetune params 'algo'")
    if cfg.termination not in TERMINATIONS:
        raise ConfigError(f"unknown termination {cfg.termination!r}", "finetune params 'termination'", "use env or hidden")
    if seq.rl_phases and cfg.steps < 1:
        raise ConfigError(f"algo {cfg.algo!r} needs steps >= 1", "finetune params 'steps'", "give an env-step budget")
    return seq


def run_finetune(
    task: Any,
    cfg: FinetuneConfig,
    out: Path,
    reward_model: Any = None,
    demos: Transitions | None = None,
    progress_factory: ProgressFactory | None = None,
    log: Any = None,
) -> FinetuneResult:
    """Run one finetune sequence and write the policy artefact's files into ``out``.

    Args:
        task: the :class:`demoflow.tasks.base.Task`.
        cfg: the run's settings.
        out: directory to write into (exists).
        reward_model: a fitted reward learner (``reward(obs, actions, next_obs) -> (B,)``;
            adversarial ones also ``update(...)``), or None for the true reward.
        demos: demonstrations for BC phases.
        progress_factory: progress bars (BC in epochs, RL in env steps), or None.
        log: a logger for one line per phase, or None.

    Returns:
        A :class:`FinetuneResult`; ``metrics`` holds ``env_steps``, ``rl_wall_s``, ``fps``
        (env steps/s over the RL phases, policy updates included), ``episodes``,
        ``final_true_return`` / ``final_learned_return`` (mean over the last 100 training
        episodes of the last RL phase), BC metrics, and the resolved settings.
    """
    seq = _validate(cfg)
    out = Path(out)
    generator = seq.generator or cfg.generator
    rl = resolve_rl_config(task.family, generator, cfg.profile, cfg.overrides, cfg.n_envs)
    if cfg.normalize_obs is None:
        cfg = replace(cfg, normalize_obs=rl.normalize_obs)
    phases = _plan(seq, cfg, reward_model, demos)
    counter = StepCounter(total=sum(p.steps for p in phases))
    run_log = RunLog()
    bar = progress_factory or (lambda total, desc, unit: nullcontext(None))
    say = log.info if log is not None else (lambda *a, **k: None)

    first_rl = next((p for p in phases if p.kind != "bc"), None)
    env, wrapper = _build_env(
        task, cfg, rl, reward_model if first_rl is not None and first_rl.learned else None,
        bool(first_rl and first_rl.learned and getattr(reward_model, "adversarial", False)), cfg.seed, None,
    )
    cls = generator_class(generator)
    policy_name, pkw = policy_kwargs(rl.policy)
    kwargs = dict(rl.kwargs)
    if rl.lr_schedule == "linear" and counter.total > 0:
        kwargs["learning_rate"] = LinearDecay(rl.learning_rate, counter)
    model = cls(policy_name, env, policy_kwargs=pkw, seed=cfg.seed, device=_device(rl), verbose=0, **kwargs)

    checkpoints: list[dict[str, Any]] = run_log.checkpoints

    def save_checkpoint(requested: int | str, actual: int) -> None:
        name = requested if isinstance(requested, str) else f"step-{requested:09d}"
        save_weights(out / CHECKPOINTS_DIR / name, model.policy, _obs_norm_of(model.get_env(), cfg.normalize_obs))
        checkpoints.append({"name": name, "requested": requested, "env_steps": actual})

    bc_result: BCResult | None = None
    rl_wall, started, first_rl_phase = 0.0, time.perf_counter(), True
    for k, phase in enumerate(phases):
        if phase.kind == "bc":
            bc_result = _run_bc(model, env, cfg, demos, bar, say)
            if len(phases) > 1:
                save_checkpoint("bc", 0)
            continue
        if not first_rl_phase:  # a later RL phase: a fresh env stack
            env.close()
            adversarial = phase.learned and getattr(reward_model, "adversarial", False)
            env, wrapper = _build_env(
                task, cfg, rl, reward_model if phase.learned else None, bool(adversarial), cfg.seed + 1000 * k,
                getattr(model.get_env(), "obs_rms", None) if cfg.normalize_obs else None,
            )
            model.set_env(env)
        adversarial = reward_model if phase.learned and getattr(reward_model, "adversarial", False) else None
        name = {"rl": generator, "rl-true": f"{generator}-true", "gail": "gail"}[phase.kind]
        say("phase %s: %d env steps on the %s reward", name, phase.steps, "learned" if phase.learned else "true")
        t0 = time.perf_counter()
        with bar(phase.steps, name, "step") as progress_bar:
            callback = FinetuneCallback(
                name, wrapper, run_log, counter, phase.learned, adversarial, list(cfg.checkpoints), save_checkpoint,
                (lambda n, info: progress_bar.advance(n, **info)) if progress_bar is not None else None,
            )
            model.learn(phase.steps, callback=callback, reset_num_timesteps=first_rl_phase)
        rl_wall += time.perf_counter() - t0
        first_rl_phase = False
    env.close()

    metrics = _metrics(model, run_log, phases, rl, cfg, rl_wall, time.perf_counter() - started, bc_result)
    _write_outputs(out, task, model, cfg, seq, rl, phases, run_log, bc_result, reward_model, metrics)
    say("finetune done: %s", json.dumps({k: v for k, v in metrics.items() if not isinstance(v, (dict, list))}))
    return FinetuneResult(metrics, run_log, model)


def _run_bc(model: Any, env: Any, cfg: FinetuneConfig, demos: Transitions, bar: ProgressFactory, say: Callable) -> BCResult:
    settings = {**bc_defaults(), **cfg.bc}
    unknown = set(settings) - {"batch_size", "ent_weight", "l2_weight", "learning_rate"}
    if unknown:
        raise ConfigError(f"unknown BC setting(s) {sorted(unknown)}", "finetune params 'bc'", "use batch_size, ent_weight, l2_weight, learning_rate")
    if cfg.normalize_obs:
        # Start the running statistics from the demonstrations so that the cloned policy sees
        # at PPO time the same input scale it was cloned on.
        from stable_baselines3.common.running_mean_std import RunningMeanStd

        rms = RunningMeanStd(shape=demos.obs.shape[1:])
        rms.update(np.asarray(demos.obs, dtype=np.float64))
        env.obs_rms = rms
        demos = Transitions(
            obs=env.normalize_obs(demos.obs).astype(np.float32), actions=demos.actions, next_obs=demos.next_obs,
            dones=demos.dones, episode_index=demos.episode_index, n_actions=demos.n_actions,
        )
    say("phase bc: %d epochs on %d demo pairs", cfg.bc_epochs, len(demos))
    with bar(cfg.bc_epochs, "bc", "epoch") as progress_bar:
        result = train_bc(
            model.policy, demos, cfg.bc_epochs, seed=cfg.seed,
            progress=(lambda epoch, loss: progress_bar.advance(1, loss=loss)) if progress_bar is not None else None,
            **settings,
        )
    return result


def _mean_last(rows: list[dict[str, Any]], key: str, n: int = 100) -> float:
    values = [r[key] for r in rows[-n:] if not (isinstance(r[key], float) and math.isnan(r[key]))]
    return float(np.mean(values)) if values else math.nan


def _metrics(model, run_log, phases, rl, cfg, rl_wall, wall, bc_result) -> dict[str, Any]:
    rl_phases = [p for p in phases if p.kind != "bc"]
    last = [r for r in run_log.episodes if rl_phases and r["phase"] == run_log.episodes[-1]["phase"]] if run_log.episodes else []
    steps = int(model.num_timesteps)
    metrics: dict[str, Any] = {
        "algo": cfg.algo,
        "env_steps": steps,
        "rl_wall_s": round(rl_wall, 3),
        "wall_s": round(wall, 3),
        "fps": round(steps / rl_wall, 1) if rl_wall > 0 else None,
        "episodes": len(run_log.episodes),
        "final_true_return": _mean_last(last, "true_return"),
        "final_learned_return": _mean_last(last, "learned_return"),
        "termination": cfg.termination,
        "profile": rl.profile,
        "n_envs": rl.n_envs,
        "phases": [{"kind": p.kind, "steps": p.steps, "learned_reward": p.learned} for p in phases],
    }
    if bc_result is not None:
        metrics.update({k: float(v) for k, v in bc_result.metrics.items()})
        metrics["bc_epochs"] = bc_result.epochs
    # NaN is not JSON: manifests get None instead
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in metrics.items()}


def _write_csv(path: Path, rows: list[dict[str, Any]], columns: tuple[str, ...] | None = None) -> None:
    keys = list(columns) if columns else list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, restval="")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()})


def _write_outputs(out, task, model, cfg, seq, rl, phases, run_log, bc_result, reward_model, metrics) -> None:
    obs_norm = _obs_norm_of(model.get_env(), cfg.normalize_obs) if model.get_env() is not None else None
    save_weights(out, model.policy, obs_norm)
    model.save(out / "model.zip")
    _write_csv(out / "curves.csv", run_log.episodes, CURVE_COLUMNS)
    _write_csv(out / "rollouts.csv", run_log.rollouts)
    if bc_result is not None:
        (out / "bc.json").write_text(json.dumps(asdict(bc_result), indent=2) + "\n")
    if reward_model is not None and getattr(reward_model, "adversarial", False):
        reward_model.save(out / "discriminator")  # the discriminator as trained alongside the policy
    config = {"config": asdict(cfg), "sequence": asdict(seq), "rl": rl.as_json(),
              "phases": [asdict(p) for p in phases]}
    (out / "finetune.json").write_text(json.dumps(config, indent=2, default=str) + "\n")
    write_descriptor(
        out,
        {
            "task": task.name,
            "algo": cfg.algo,
            "generator": rl.generator,
            "policy": rl.policy,
            "obs_rms": "obs_rms.json" if obs_norm is not None else None,
            "observation_shape": list(task.observation_space.shape),
            "env_steps": metrics["env_steps"],
            "checkpoints": run_log.checkpoints,
        },
    )
