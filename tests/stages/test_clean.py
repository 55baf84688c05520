"""The clean stage: drops with reasons in manifest and card, a new dataset, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.data.lerobot_io import load_episodes, open_dataset
from demoflow.errors import DataError
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import load_stages
from demoflow.store import Store
from demoflow.store.manifest import list_files


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    stages = load_stages()
    tmp = tmp_path_factory.mktemp("clean")
    store = Store(tmp / "home", tmp / "datasets")
    spec = stages.get("expert")
    expert = run_instance(store, spec, spec.params(task="CartPole-v1", algo="scripted", scripted="cartpole-lqr",
                                                   steps=None, eval_episodes=0), {}).artefact
    spec = stages.get("collect")
    # heavy noise: episode lengths (= returns) spread widely
    dataset = run_instance(store, spec, spec.params(episodes=6, seed=0, mode="noise", epsilon=0.6), {"expert": [expert]}).artefact
    return stages, store, dataset


def _clean(world, **params):
    stages, store, dataset = world
    spec = stages.get("clean")
    return run_instance(store, spec, spec.params(**params), {"dataset": [dataset]}).artefact


def test_clean_drops_low_returns_and_records_why(world):
    _, _, dataset = world
    before = list_files(dataset.path)
    returns = open_dataset(dataset.path).returns()
    threshold = float(np.median(returns))
    cleaned = _clean(world, min_return=threshold)
    kept = load_episodes(cleaned.path)
    expected = [k for k, r in enumerate(returns) if r >= threshold]
    assert [e.meta["source"]["episode"] for e in kept] == expected and 0 < len(expected) < 6
    m = cleaned.manifest.metrics
    assert m["episodes"] == len(expected) and m["dropped"] == 6 - len(expected) and m["input"] == dataset.id
    assert m["dropped_by_reason"] == {f"return below min_return={threshold:g}": 6 - len(expected)}
    dropped = {d["episode"] for d in m["dropped_episodes"]}
    assert dropped == set(range(6)) - set(expected)
    card = (cleaned.path / "README.md").read_text()
    assert card.count(f"return below min_return={threshold:g}") == 6 - len(expected)
    assert cleaned.path.name.startswith("cartpole-v1-clean-") and list_files(dataset.path) == before


def test_clean_with_default_rules_keeps_every_valid_episode(world):
    cleaned = _clean(world)
    assert cleaned.manifest.metrics["episodes"] == 6 and cleaned.manifest.metrics["dropped"] == 0


def test_everything_dropped_is_an_error_not_an_empty_dataset(world):
    stages, store, _ = world
    with pytest.raises(DataError, match="would leave no episodes .*6 shorter than min_length=100000"):
        _clean(world, min_length=100_000)
    assert all(a.manifest.params.get("min_length") != 100_000 for a in store.all("dataset"))
    assert all((p / "manifest.json").exists() for p in store.datasets_root.iterdir() if not p.name.startswith("."))


def test_success_rule_needs_a_success_feature(world):
    with pytest.raises(DataError, match="next.success"):
        _clean(world, require_success=True)
