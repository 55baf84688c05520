"""The truncate stage: one-life Atari demos, masked score, horizon, subsets, and its clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from demoflow.data.collector import collect_features
from demoflow.data.layout import EPISODES_JSON
from demoflow.data.lerobot_io import load_episodes, load_transitions, open_dataset
from demoflow.data.transforms import MASK_REGIONS
from demoflow.errors import ConfigError, DataError
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import load_stages
from demoflow.store import Store
from demoflow.store.manifest import list_files
from demoflow.tasks import get_task


@pytest.fixture(scope="module")
def stages():
    return load_stages()


def _expert(store, stages, task: str, scripted: str):
    spec = stages.get("expert")
    return run_instance(store, spec, spec.params(task=task, algo="scripted", scripted=scripted, steps=None, eval_episodes=0), {}).artefact


@pytest.fixture(scope="module")
def breakout(tmp_path_factory, stages):
    """Two full Breakout episodes of a random player (it loses all five lives quickly)."""
    tmp = tmp_path_factory.mktemp("breakout")
    store = Store(tmp / "home", tmp / "datasets")
    expert = _expert(store, stages, "Breakout-v5", "random")
    spec = stages.get("collect")
    dataset = run_instance(store, spec, spec.params(episodes=2, seed=0), {"expert": [expert]}).artefact
    return store, dataset


@pytest.fixture(scope="module")
def cartpole(tmp_path_factory, stages):
    tmp = tmp_path_factory.mktemp("cartpole")
    store = Store(tmp / "home", tmp / "datasets")
    expert = _expert(store, stages, "CartPole-v1", "cartpole-lqr")
    spec = stages.get("collect")
    dataset = run_instance(store, spec, spec.params(episodes=6, seed=0, mode="noise", epsilon=0.5), {"expert": [expert]}).artefact
    return store, dataset


def _truncate(stages, store, dataset, **params):
    spec = stages.get("truncate")
    return run_instance(store, spec, spec.params(**params), {"dataset": [dataset]}).artefact


def test_two_breakout_one_life_episodes_end_at_the_first_life_lost(breakout, stages):
    store, full = breakout
    task = get_task("Breakout-v5")
    features = open_dataset(full.path).features  # the contract: what collect promises for Atari
    assert {k: (v["dtype"], tuple(v["shape"])) for k, v in features.items()} == {
        k: (v["dtype"], tuple(v["shape"])) for k, v in collect_features(task).items()
    }
    assert features["observation.image"]["shape"] == [84, 84, 3] and features["lives"]["dtype"] == "int64"
    before = list_files(full.path)
    cut = _truncate(stages, store, full, mode="one-life")
    assert cut.path.name == f"breakout-v5-one-life-{cut.id}"
    sources, demos = load_episodes(full.path), load_episodes(cut.path)
    assert len(demos) == 2
    for src, demo in zip(sources, demos):
        lives = src.frames["lives"]
        lives_after = np.append(lives[1:], src.meta["terminal_lives"])
        first_loss = int(np.flatnonzero(lives_after < lives)[0])  # the step whose action lost a life
        assert lives[0] == 5 and src.meta["terminal_lives"] == 0  # the full game: every life lost
        assert demo.length == first_loss + 1 < src.length
        assert np.all(demo.frames["lives"] == lives[0])  # no life lost inside the demo...
        assert demo.meta["terminal_lives"] == lives[0] - 1  # ...and the last step loses one
        assert demo.frames["next.done"].tolist() == [False] * first_loss + [True]
        assert np.array_equal(demo.frames["observation.image"], src.frames["observation.image"][: first_loss + 1])
        assert np.array_equal(demo.terminal["observation.image"], src.frames["observation.image"][first_loss + 1])
        assert demo.meta["source"] == {"dataset": full.id, "episode": src.index, "start": 0, "stop": first_loss + 1}
    # learners get stacks that end on the frame after the lost life
    tr = load_transitions(cut.path, task)
    assert tr.obs.shape == (sum(d.length for d in demos), 4, 84, 84) and int(tr.dones.sum()) == 2
    card = (cut.path / "README.md").read_text()
    assert "cut (one-life)" in card and f"| 2 | `truncate` | `{cut.id}` | mode=one-life" in card
    assert list_files(full.path) == before  # the input dataset is never modified


def test_mask_score_blacks_out_score_and_lives(breakout, stages):
    store, full = breakout
    masked = _truncate(stages, store, full, mode="mask-score")
    ((top, left, bottom, right),) = MASK_REGIONS["Breakout"]
    for src, ep in zip(load_episodes(full.path), load_episodes(masked.path)):
        images, original = ep.frames["observation.image"], src.frames["observation.image"]
        assert np.all(images[:, top:bottom, left:right] == 0)
        assert np.all(ep.terminal["observation.image"][top:bottom, left:right] == 0)
        assert original[:, top:bottom, left:right].max() > 0  # the score digits were there
        assert np.array_equal(images[:, bottom:], original[:, bottom:])  # the playfield is untouched
        assert np.array_equal(ep.frames["action"], src.frames["action"]) and ep.length == src.length
    assert json.loads((masked.path / EPISODES_JSON).read_text())["episodes"][0]["masked"] == [[0, 0, 6, 84]]


def test_horizon_and_subset(cartpole, stages):
    store, full = cartpole
    lengths = open_dataset(full.path).lengths()
    short = _truncate(stages, store, full, mode="horizon", horizon=20)
    assert open_dataset(short.path).lengths().tolist() == np.minimum(lengths, 20).tolist()
    sampled = _truncate(stages, store, full, mode="subset", n=2, sample=True, sample_from=5, seed=3)
    picked = sorted(np.random.default_rng(3).choice(5, size=2, replace=False).tolist())
    episodes = load_episodes(sampled.path)
    assert [e.meta["source"]["episode"] for e in episodes] == picked and [e.index for e in episodes] == [0, 1]
    assert sampled.manifest.metrics["dropped"] == 4
    first = _truncate(stages, store, full, mode="subset", n=3)
    assert [e.meta["seed"] for e in load_episodes(first.path)] == [0, 1, 2]


def test_truncate_errors_are_clear(cartpole, stages):
    store, full = cartpole
    with pytest.raises(DataError, match="lives"):
        _truncate(stages, store, full, mode="one-life")
    with pytest.raises(ConfigError, match="needs horizon"):
        _truncate(stages, store, full, mode="horizon")
    with pytest.raises(ConfigError, match="no default score"):
        _truncate(stages, store, full, mode="mask-score")
    with pytest.raises(DataError, match="asked for 50"):
        _truncate(stages, store, full, mode="subset", n=50)
    modes = {a.manifest.params.get("mode") for a in store.all("dataset") if a.manifest.stage == "truncate"}
    assert not modes & {"one-life", "mask-score"}  # nothing was committed for the failed runs
    assert all((p / "manifest.json").exists() for p in store.datasets_root.iterdir() if not p.name.startswith("."))
