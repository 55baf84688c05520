"""Results tables from a pipeline's evaluation artefacts (mean ± std over training seeds).

One row per (task, method, termination): the evaluations of every training seed are grouped,
and each row gives the mean ± std over seeds of the per-seed mean evaluation return, that as
% of the demonstration's return, and the env steps until the policy's *training* episodes first
reach 95 % of the demo return (mean true return of the last 10 finished training episodes,
read from the policy's ``curves.csv``; "—" when the budget ran out first).
"""

from __future__ import annotations

import statistics
from collections import defaultdict
from dataclasses import dataclass, field

from demoflow.store import Artefact, Store

WINDOW = 10  # training episodes averaged for the sample-efficiency figure
TARGET_FRACTION = 0.95


@dataclass
class ResultRow:
    """One line of the results table.

    Attributes:
        task: task name.
        method: the learner (PPO on its reward), ``BC``, or a sequence such as ``BC+PPO``.
        termination: ``env`` (the env's early termination seen by the learner) or ``hidden``.
        returns: per-seed mean evaluation return, in seed order.
        demo_return: return of the demonstration.
        steps_to_target: per-seed env steps until 95 % of the demo return (None: never).
        budget: env steps of training per seed (0 for BC alone).
        seeds: the training seeds.
    """

    task: str
    method: str
    termination: str
    returns: list[float] = field(default_factory=list)
    demo_return: float | None = None
    steps_to_target: list[int | None] = field(default_factory=list)
    budget: int = 0
    seeds: list[int] = field(default_factory=list)

    @property
    def mean(self) -> float:
        return statistics.fmean(self.returns)

    @property
    def std(self) -> float:
        return statistics.pstdev(self.returns) if len(self.returns) > 1 else 0.0


def steps_to_fraction(curve: list[dict], target: float, window: int = WINDOW) -> int | None:
    """First env step at which the mean true return of the last ``window`` episodes reaches ``target``."""
    returns: list[float] = []
    for row in curve:
        returns.append(row["true_return"])
        recent = returns[-window:]
        if len(recent) == window and statistics.fmean(recent) >= target:
            return int(row["env_steps"])
    return None


def _method(policy: Artefact, store: Store) -> str:
    algo = str(policy.manifest.params.get("algo", "?"))
    reward_ids = policy.manifest.inputs.get("reward_model") or []
    if reward_ids and (model := store.get(reward_ids[0])) is not None:
        learner = str(model.manifest.params.get("learner", "?"))
        return learner if algo == "ppo" else f"{algo}({learner})"
    return algo.upper() if algo in ("bc", "ppo", "trpo") else algo.replace("bc", "BC").replace("ppo", "PPO")


def collect_rows(store: Store, evaluation_ids: list[str]) -> list[ResultRow]:
    """Group evaluation artefacts into table rows (seed order kept)."""
    from demoflow.rl.policy_io import read_curves

    groups: dict[tuple[str, str, str], ResultRow] = {}
    seen: dict[tuple[str, str, str], set[int]] = defaultdict(set)
    for artefact_id in evaluation_ids:
        evaluation = store.get(artefact_id)
        if evaluation is None or evaluation.kind != "evaluation":
            continue
        policy = store.get(evaluation.manifest.inputs["policy"][0])
        if policy is None:
            continue
        params, metrics = policy.manifest.params, evaluation.manifest.metrics
        termination = str(params.get("termination", "env")) if params.get("algo") != "bc" else "-"
        key = (str(metrics["task"]), _method(policy, store), termination)
        seed = int(params.get("seed", 0))
        if seed in seen[key]:
            continue
        seen[key].add(seed)
        row = groups.setdefault(key, ResultRow(*key))
        demo = metrics.get("demo_return")
        row.demo_return = float(demo) if demo is not None else None
        row.returns.append(float(metrics["return_mean"]))
        row.seeds.append(seed)
        row.budget = int(params.get("steps") or 0) if params.get("algo") != "bc" else 0
        curve_path = policy.path / "curves.csv"
        if row.demo_return is not None and curve_path.exists():
            row.steps_to_target.append(steps_to_fraction(read_curves(policy.path), TARGET_FRACTION * row.demo_return))
        else:
            row.steps_to_target.append(None)
    return sorted(groups.values(), key=lambda r: (r.task, r.method, r.termination))


def markdown_table(rows: list[ResultRow]) -> str:
    """Render rows as a Markdown table."""
    lines = [
        "| task | method | termination seen by learner | return (mean ± std over seeds) | % of demo | steps to 95 % of demo (per seed) | budget (env steps) | seeds |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        pct = f"{100 * row.mean / row.demo_return:.1f} %" if row.demo_return else "—"
        steps = ", ".join(f"{s:,}" if s is not None else "—" for s in row.steps_to_target)
        budget = f"{row.budget:,}" if row.budget else "BC only"
        lines.append(
            f"| {row.task} | {row.method} | {row.termination} | {row.mean:,.1f} ± {row.std:,.1f} | {pct} | {steps} | {budget} | "
            f"{', '.join(map(str, row.seeds))} |"
        )
    return "\n".join(lines)
