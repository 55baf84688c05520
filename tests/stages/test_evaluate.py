"""Stage evaluate: exact statistics on fixed seeds, % of demo and of expert."""

from __future__ import annotations

import csv

import gymnasium as gym
import numpy as np
import pytest

from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import STAGES, load_stages
from tests.rl.helpers import commit_artefact, constant_policy_artefact, make_pendulum_dataset


def _independent(seeds: list[int], action: float) -> list[tuple[float, int]]:
    out = []
    env = gym.make("InvertedPendulum-v5")
    for seed in seeds:
        env.reset(seed=seed)
        ret, n = 0.0, 0
        while True:
            _, r, term, trunc, _ = env.step(np.array([action], dtype=np.float32))
            ret, n = ret + float(r), n + 1
            if term or trunc:
                break
        out.append((ret, n))
    return out


def test_evaluate_constant_policy_exact_numbers(store) -> None:
    load_stages()
    dataset = make_pendulum_dataset(store, steps=120)  # demo return: 120 (PD controller, +1 per step)
    expert = commit_artefact(store, "expert", lambda d: (d / "expert.json").write_text("{}"), params={"task": "InvertedPendulum-v5"},
                             metrics={"eval_return_mean": 1000.0})
    policy = constant_policy_artefact(store, "InvertedPendulum-v5", action=0.7)
    spec = STAGES.get("evaluate")
    params = spec.params(episodes=9, seed=123, n_envs=4)
    outcome = run_instance(store, spec, params, {"policy": [policy], "dataset": [dataset], "expert": [expert]})
    m = outcome.artefact.manifest.metrics
    want = _independent([123 + k for k in range(9)], 0.7)
    returns = np.array([r for r, _ in want])
    lengths = np.array([n for _, n in want])
    assert m["episodes"] == 9 and m["seed"] == 123
    assert m["return_mean"] == pytest.approx(returns.mean())
    assert m["return_std"] == pytest.approx(returns.std())
    assert m["return_median"] == pytest.approx(np.median(returns))
    assert m["length_mean"] == pytest.approx(lengths.mean())
    assert m["demo_return"] == pytest.approx(120.0) and m["expert_return"] == 1000.0
    assert m["pct_demo"] == pytest.approx(100 * returns.mean() / 120.0)
    assert m["pct_expert"] == pytest.approx(100 * returns.mean() / 1000.0)
    assert m["success_rate"] == 0.0  # InvertedPendulum success: return >= 950
    with open(outcome.artefact.path / "episodes.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [(float(r["return"]), int(r["length"]), int(r["seed"])) for r in rows] == [
        (r, n, 123 + k) for k, (r, n) in enumerate(want)
    ]
    again = run_instance(store, spec, params, {"policy": [policy], "dataset": [dataset], "expert": [expert]})
    assert again.cached and again.artefact.id == outcome.artefact.id


def test_evaluate_finds_references_up_the_lineage_and_defaults_to_the_task_protocol(store) -> None:
    load_stages()
    dataset = make_pendulum_dataset(store, steps=80)
    policy = constant_policy_artefact(store, "InvertedPendulum-v5", action=0.0, parents={"dataset": [dataset.id]})
    spec = STAGES.get("evaluate")
    m = run_instance(store, spec, spec.params(episodes=3), {"policy": [policy]}).artefact.manifest.metrics
    from demoflow.tasks import get_task

    assert m["seed"] == get_task("InvertedPendulum-v5").eval.seed
    assert m["dataset"] == dataset.id and m["demo_return"] == pytest.approx(80.0)
    assert m["expert"] is None and m["pct_expert"] is None
