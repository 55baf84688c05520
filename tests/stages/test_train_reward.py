"""Stage train_reward: fits a learner from the registry, saves it loadable, caches."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.errors import NotFoundError
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import STAGES, load_stages
from tests.rl.helpers import make_pendulum_dataset


def test_train_reward_saves_a_loadable_model_with_demo_reward_stats(store) -> None:
    import torch

    from demoflow.data.lerobot_io import load_transitions
    from demoflow.rewards import load_reward_model
    from demoflow.tasks import get_task

    torch.set_num_threads(1)
    load_stages()
    dataset = make_pendulum_dataset(store, steps=200)
    spec = STAGES.get("train_reward")
    params = spec.params(learner="giril", epochs=3, seed=0)
    outcome = run_instance(store, spec, params, {"dataset": [dataset]})
    art = outcome.artefact
    m = art.manifest.metrics
    assert art.kind == "reward_model" and m["learner"] == "giril" and m["task"] == "InvertedPendulum-v5"
    assert m["epochs"] == 3 and m["transitions"] == 200 and not m["adversarial"]
    assert (art.path / "history.csv").read_text().count("\n") == 4  # header + 3 epochs
    model = load_reward_model(art.path)
    t = load_transitions(dataset.path, get_task("InvertedPendulum-v5"))
    r = np.asarray(model.reward(t.obs, t.actions, t.next_obs))
    assert r.shape == (200,)
    assert m["demo_reward_mean"] == pytest.approx(float(r.mean()), rel=1e-5)
    assert run_instance(store, spec, params, {"dataset": [dataset]}).cached


def test_unknown_learner_lists_the_registered_ones(store) -> None:
    load_stages()
    dataset = make_pendulum_dataset(store, steps=50)
    spec = STAGES.get("train_reward")
    with pytest.raises(NotFoundError, match="vperl"):
        run_instance(store, spec, spec.params(learner="nope"), {"dataset": [dataset]})


def test_expert_observation_statistics_are_attached_from_the_lineage(store, tmp_path) -> None:
    import json

    from demoflow.rewards import load_reward_model
    from tests.rl.helpers import commit_artefact

    load_stages()
    mean, var = [0.1, -0.2, 0.3, 0.0], [4.0, 1.0, 0.25, 9.0]

    def write(directory):
        (directory / "obs_rms.json").write_text(json.dumps({"mean": mean, "var": var, "epsilon": 0.0}))

    expert = commit_artefact(store, "expert", write, params={"task": "InvertedPendulum-v5"}, stage="expert")
    dataset = make_pendulum_dataset(store, steps=100, root=tmp_path / "demo", expert=expert)
    spec = STAGES.get("train_reward")
    art = run_instance(store, spec, spec.params(learner="gail"), {"dataset": [dataset]}).artefact
    assert art.manifest.metrics["obs_stats_from"] == expert.id
    scaler = load_reward_model(art.path).net["scaler"]
    np.testing.assert_allclose(scaler.mean.numpy(), mean, rtol=1e-6)
    np.testing.assert_allclose(scaler.std.numpy(), np.sqrt(var), rtol=1e-6)
    plain = run_instance(store, spec, spec.params(learner="gail", obs_stats=False), {"dataset": [dataset]}).artefact
    assert plain.manifest.metrics["obs_stats_from"] is None
