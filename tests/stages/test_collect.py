"""The collect stage end to end: the LeRobot contract, reloads, card, cache, and resume after SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from demoflow.data.collector import Actor, RolloutSpec, collect_features, rollout
from demoflow.data.layout import EPISODES_JSON, LEROBOT_COLUMNS
from demoflow.data.lerobot_io import load_episodes, open_dataset
from demoflow.pipeline.runner import instance_id, run_instance
from demoflow.stages.base import load_stages
from demoflow.store import Store
from demoflow.tasks import get_task

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def stages():
    return load_stages()


@pytest.fixture(scope="module")
def world(tmp_path_factory, stages):
    """A store with a scripted CartPole expert (no training, no evaluation)."""
    tmp = tmp_path_factory.mktemp("collect")
    store = Store(tmp / "home", tmp / "datasets")
    spec = stages.get("expert")
    params = spec.params(task="CartPole-v1", algo="scripted", scripted="cartpole-lqr", steps=None, eval_episodes=0)
    return store, run_instance(store, spec, params, {}).artefact


def _features(info: dict) -> dict:
    return {k: {"dtype": v["dtype"], "shape": list(v["shape"])} for k, v in info["features"].items() if k not in LEROBOT_COLUMNS}


def test_collect_contract_reloads_and_card(world, stages):
    from datasets import load_dataset
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    store, expert = world
    spec = stages.get("collect")
    params = spec.params(episodes=3, seed=5, mode="noise", epsilon=0.3, max_steps=80)
    outcome = run_instance(store, spec, params, {"expert": [expert]})
    art = outcome.artefact
    assert not outcome.cached and art.kind == "dataset"
    assert art.path.name == f"cartpole-v1-collect-{art.id}" and art.path.parent == store.datasets_root
    task = get_task("CartPole-v1")
    handle = open_dataset(art.path)
    # contract: the features on disk are exactly what collect promises, the task's own included
    want = {k: {"dtype": v["dtype"], "shape": list(v["shape"])} for k, v in collect_features(task).items()}
    assert _features(handle.info) == want
    assert set(task.features()) <= set(want) and {"next.reward", "next.done"} <= set(want)
    # per-episode facts and headline metrics agree
    records = json.loads((art.path / EPISODES_JSON).read_text())["episodes"]
    assert [r["seed"] for r in records] == [5, 6, 7]
    m = art.manifest.metrics
    assert m["episodes"] == 3 and m["frames"] == sum(r["length"] for r in records) == handle.total_frames
    assert m["return_mean"] == pytest.approx(np.mean([r["return"] for r in records]))
    assert m["return_max"] == max(r["return"] for r in records) and m["return_min"] == min(r["return"] for r in records)
    # reloads: LeRobot's own class and plain datasets/parquet
    lerobot = LeRobotDataset(handle.repo_id, root=art.path)
    assert len(lerobot) == m["frames"] and lerobot.num_episodes == 3
    assert tuple(lerobot[0]["observation.state"].shape) == (4,)
    frames = load_dataset("parquet", data_files=str(art.path / "data" / "*" / "*.parquet"), split="train")
    assert frames.num_rows == m["frames"] and {"observation.state", "action", "next.reward", "next.done"} <= set(frames.column_names)
    # what the episodes hold: truncations at max_steps, done only at the end, actions in {0, 1}
    for ep, record in zip(load_episodes(art.path), records):
        assert ep.frames["next.done"].tolist() == [False] * (ep.length - 1) + [True]
        assert ep.length <= 80 and set(np.unique(ep.frames["action"])) <= {0, 1}
        assert record["truncated"] == (ep.length == 80) and record["terminated"] == (ep.length < 80)
    # card and files: README.md with provenance, no journal or build directory left behind
    files = {f.path for f in art.manifest.files}
    assert {"README.md", "meta/info.json", "meta/demoflow/dataset.json", "meta/demoflow/terminal.safetensors", "stage.log"} <= files
    assert not any(p.startswith((".journal", ".build", "images/")) for p in files)
    card = (art.path / "README.md").read_text()
    assert expert.id in card and "cartpole-lqr" in card and "mode **noise** (epsilon 0.3" in card
    assert f"| 1 | `collect` | `{art.id}` |" in card
    # same inputs: a cache hit
    again = run_instance(store, spec, params, {"expert": [expert]})
    assert again.cached and again.artefact.id == art.id


_SCRIPT = """
import json, sys, time
from pathlib import Path
import demoflow.data.collection as collection
original = collection.rollout
def slow_rollout(*args, **kwargs):  # slow enough to be killed mid-collect
    time.sleep(0.3)
    return original(*args, **kwargs)
collection.rollout = slow_rollout
from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import load_stages
from demoflow.store import Store
home, datasets, expert_id, params = sys.argv[1:5]
store = Store(Path(home), Path(datasets))
spec = load_stages().get("collect")
run_instance(store, spec, spec.params(**json.loads(params)), {"expert": [store.resolve(expert_id)]})
"""


def test_collect_resumes_after_sigkill_without_half_episodes(world, stages, tmp_path):
    store, expert = world
    spec = stages.get("collect")
    kwargs = {"episodes": 12, "seed": 40, "mode": "noise", "epsilon": 0.25, "max_steps": 60}
    params = spec.params(**kwargs)
    new_id = instance_id(spec, params, {"expert": [expert.id]})
    journal = store.tmp_path("dataset", new_id) / ".journal"
    script = tmp_path / "collect_job.py"
    script.write_text(_SCRIPT)
    proc = subprocess.Popen(
        [sys.executable, str(script), str(store.home), str(store.datasets_root), expert.id, json.dumps(kwargs)],
        cwd=ROOT, env={**os.environ, "HF_HUB_OFFLINE": "1"}, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    saved: list[Path] = []
    while time.time() < deadline and proc.poll() is None:
        saved = sorted(journal.glob("episode-*.safetensors")) if journal.exists() else []
        if len(saved) >= 3:
            break
        time.sleep(0.02)
    assert proc.poll() is None, f"collect ended before it could be killed: {proc.stderr.read().decode()[-2000:]}"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert store.get(new_id) is None  # nothing committed
    left = sorted(p.name for p in journal.glob("episode-*.safetensors"))
    assert 3 <= len(left) < 12
    assert left == [f"episode-{k:06d}.safetensors" for k in range(len(left))]  # whole episodes, in order

    outcome = run_instance(Store(store.home, store.datasets_root), spec, params, {"expert": [expert]})
    art = outcome.artefact
    assert not outcome.cached and art.id == new_id
    assert art.manifest.metrics["resumed_from"] == len(left) and art.manifest.metrics["episodes"] == 12
    records = json.loads((art.path / EPISODES_JSON).read_text())["episodes"]
    episodes = load_episodes(art.path)
    assert [e.index for e in episodes] == list(range(12)) and [r["seed"] for r in records] == list(range(40, 52))
    assert open_dataset(art.path).total_frames == sum(e.length for e in episodes)
    for ep, record in zip(episodes, records):
        assert ep.length == record["length"] and ep.frames["next.done"].sum() == 1 and ep.frames["next.done"][-1]
    # the resumed dataset is the one an uninterrupted collect writes: episodes before and after the
    # kill equal fresh rollouts with the same seeds
    task = get_task("CartPole-v1")
    from demoflow.experts import load_expert

    actor = Actor(task, load_expert(expert), RolloutSpec(mode="noise", epsilon=0.25, max_steps=60))
    env = task.make(learning=True)
    for k in (0, 11):
        fresh = rollout(env, task, actor, 40 + k, actor.spec, index=k)
        assert np.array_equal(fresh.frames["observation.state"], episodes[k].frames["observation.state"])
        assert np.array_equal(fresh.frames["action"], episodes[k].frames["action"])
        assert np.array_equal(fresh.terminal["observation.state"], episodes[k].terminal["observation.state"])
    env.close()
    assert not store.tmp_path("dataset", new_id).exists()


def test_collect_mujoco_renders_as_video_and_clean_keeps_them(tmp_path, stages):
    os.environ.setdefault("MUJOCO_GL", "egl")
    store = Store(tmp_path / "home", tmp_path / "datasets")
    spec = stages.get("expert")
    expert = run_instance(store, spec, spec.params(task="InvertedPendulum-v5", algo="scripted", scripted="random",
                                                   steps=None, eval_episodes=0), {}).artefact
    spec = stages.get("collect")
    art = run_instance(store, spec, spec.params(episodes=2, seed=0, video=True, video_size=64, max_steps=30),
                       {"expert": [expert]}).artefact
    handle = open_dataset(art.path)
    assert handle.features["observation.images.render"]["dtype"] == "video"
    assert handle.info["features"]["observation.images.render"]["info"]["video.codec"] == "av1"
    assert list(art.path.glob("videos/observation.images.render/*/*.mp4"))
    episodes = load_episodes(art.path, decode_video=True)
    # the decoded (lossy AV1) frames are the env's renders, episode by episode
    task = get_task("InvertedPendulum-v5")
    env = task.make(learning=True, render_mode="rgb_array", width=64, height=64)
    from demoflow.experts import load_expert

    actor = Actor(task, load_expert(expert), RolloutSpec(max_steps=30, render=True))
    for k, ep in enumerate(episodes):
        video = ep.frames["observation.images.render"]
        assert video.shape == (ep.length, 64, 64, 3)
        env.reset(seed=k)
        first = env.render().astype(np.int16)
        assert np.abs(video[0].astype(np.int16) - first).mean() < 12
    env.close()
    assert "with rendered frames stored as video" in (art.path / "README.md").read_text()
    clean = stages.get("clean")
    cleaned = run_instance(store, clean, clean.params(), {"dataset": [art]}).artefact
    again = load_episodes(cleaned.path, decode_video=True)
    assert [e.frames["observation.images.render"].shape for e in again] == [e.frames["observation.images.render"].shape for e in episodes]


def test_collect_from_an_earlier_checkpoint_records_it(tmp_path, stages):
    """The demo-optimality ablation: roll out the 10 % checkpoint instead of the final model."""
    from demoflow.data.lerobot_io import open_dataset

    store = Store(tmp_path / "home", tmp_path / "datasets")
    expert_spec, collect = stages.get("expert"), stages.get("collect")
    params = expert_spec.params(task="CartPole-v1", algo="ppo", steps=1024, n_envs=1, eval_episodes=0,
                                overrides={"n_steps": 128, "batch_size": 64, "n_epochs": 1})
    expert = run_instance(store, expert_spec, params, {}).artefact
    early = run_instance(store, collect, collect.params(episodes=1, max_steps=50, checkpoint="10%"), {"expert": [expert]})
    final = run_instance(store, collect, collect.params(episodes=1, max_steps=50), {"expert": [expert]})
    assert early.artefact.id != final.artefact.id
    assert open_dataset(early.artefact.path).meta["expert"]["checkpoint"] == "10%"
    assert open_dataset(final.artefact.path).meta["expert"]["checkpoint"] == "final"
