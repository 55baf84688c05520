"""Contract: every registered reward learner goes train_reward -> finetune -> evaluate."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.pipeline.runner import run_instance
from demoflow.rewards import REWARD_LEARNERS
from demoflow.stages.base import STAGES, load_stages
from tests.rl.helpers import make_pendulum_dataset


@pytest.fixture(scope="module")
def demo_store(tmp_path_factory):
    from demoflow.store import Store

    root = tmp_path_factory.mktemp("contract")
    store = Store(root / "home", root / "datasets")
    return store, make_pendulum_dataset(store, steps=200)


@pytest.mark.parametrize("learner", REWARD_LEARNERS.names())
def test_learner_through_train_reward_finetune_evaluate(demo_store, learner: str) -> None:
    import torch

    torch.set_num_threads(1)
    load_stages()
    store, dataset = demo_store
    train, finetune, evaluate = STAGES.get("train_reward"), STAGES.get("finetune"), STAGES.get("evaluate")
    model = run_instance(store, train, train.params(learner=learner, epochs=2), {"dataset": [dataset]}).artefact
    assert model.manifest.metrics["learner"] == learner and np.isfinite(model.manifest.metrics["demo_reward_mean"])
    params = finetune.params(steps=256, n_envs=2, overrides={"n_steps": 64, "batch_size": 64, "n_epochs": 1})
    policy = run_instance(store, finetune, params, {"reward_model": [model]}).artefact
    m = policy.manifest.metrics
    assert m["env_steps"] == 256 and m["learner"] == learner and m["episodes"] > 0
    assert m["final_learned_return"] is not None and np.isfinite(m["final_learned_return"])
    scores = run_instance(store, evaluate, evaluate.params(episodes=3), {"policy": [policy]}).artefact.manifest.metrics
    assert scores["episodes"] == 3 and scores["dataset"] == dataset.id
    assert scores["demo_return"] == pytest.approx(200.0)
    assert scores["pct_demo"] == pytest.approx(100 * scores["return_mean"] / 200.0)
