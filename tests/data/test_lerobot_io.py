"""Writing and reading datasets through LeRobot 0.4.4: round trips, reloads, the journal, Transitions."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from demoflow.data.episode import Episode
from demoflow.data.journal import EpisodeJournal
from demoflow.data.layout import EPISODES_JSON, TERMINAL_PATH
from demoflow.data.lerobot_io import LeRobotWriter, load_episodes, load_transitions, open_dataset, write_dataset
from demoflow.errors import DataError
from tests.data.builders import IMAGE_FEATURES, STATE_FEATURES, image_episode, state_episode, write_state_dataset


def _assert_same(a: Episode, b: Episode) -> None:
    assert a.frames.keys() == b.frames.keys()
    for key in a.frames:
        assert a.frames[key].dtype == b.frames[key].dtype, key
        assert np.array_equal(a.frames[key], b.frames[key]), key
    for key in a.terminal:
        assert np.array_equal(a.terminal[key], b.terminal[key]), key


def test_state_round_trip_and_sidecars(tmp_path):
    eps = [state_episode(n, seed=k, index=k) for k, n in enumerate([7, 3, 5])]
    root = write_state_dataset(tmp_path / "ds", eps)
    back = load_episodes(root)
    assert [e.index for e in back] == [0, 1, 2]
    for a, b in zip(eps, back):
        _assert_same(a, b)
        assert b.meta == {"seed": a.meta["seed"], "terminated": True, "truncated": False}
    records = json.loads((root / EPISODES_JSON).read_text())["episodes"]
    assert [(r["length"], r["return"]) for r in records] == [(7, 7.0), (3, 3.0), (5, 5.0)]
    handle = open_dataset(root)
    assert handle.total_episodes == 3 and handle.total_frames == 15 and handle.task_name == "CartPole-v1"
    assert set(handle.features) == set(STATE_FEATURES)
    assert [e.index for e in load_episodes(root, [2, 0])] == [2, 0]


def test_image_round_trip_reloads_with_lerobot_and_datasets(tmp_path):
    from datasets import load_dataset
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    eps = [image_episode([3, 3, 2, 2, 1], seed=0, index=0), image_episode([3, 3, 3], seed=1, index=1)]
    root = tmp_path / "atari"
    write_dataset(root, eps, repo_id="demoflow/atari-test", fps=15, features=IMAGE_FEATURES, task_text="Breakout-v5",
                  dataset_meta={"task": {"name": "Breakout-v5"}})
    for a, b in zip(eps, load_episodes(root)):
        _assert_same(a, b)
        assert b.meta["terminal_lives"] == a.meta["terminal_lives"]
    lerobot = LeRobotDataset("demoflow/atari-test", root=root)
    assert len(lerobot) == 8 and lerobot.num_episodes == 2
    item = lerobot[6]  # episode 1, frame 1
    assert tuple(item["observation.image"].shape) == (3, 84, 84)
    assert int(item["episode_index"]) == 1 and int(item["frame_index"]) == 1 and int(item["lives"]) == 3
    frames = load_dataset("parquet", data_files=str(root / "data" / "*" / "*.parquet"), split="train")
    assert frames.num_rows == 8 and {"observation.image", "action", "next.reward", "next.done", "lives"} <= set(frames.column_names)
    assert not (root / "images").exists()  # LeRobot's temporary PNGs are gone


def test_batched_embedding_writes_the_same_table_as_lerobot(tmp_path):
    eps = [image_episode([2] * 6, seed=3)]
    tables = []
    for batched in (False, True):
        root = tmp_path / f"b{int(batched)}"
        writer = LeRobotWriter(root, "demoflow/b", 15, IMAGE_FEATURES, "t", batched_embed=batched)
        writer.add_episode(eps[0])
        writer.finalize()
        tables.append(pq.read_table(next((root / "data").glob("*/*.parquet"))))
    plain, batched_table = tables
    assert plain.schema.remove_metadata() == batched_table.schema.remove_metadata()
    assert plain.equals(batched_table)


def test_writer_refuses_mismatched_and_empty_input(tmp_path):
    with pytest.raises(DataError, match="no episodes to write"):
        write_dataset(tmp_path / "none", [], repo_id="demoflow/x", fps=50, features=STATE_FEATURES, task_text="t", dataset_meta={})
    assert not (tmp_path / "none").exists()
    writer = LeRobotWriter(tmp_path / "w", "demoflow/w", 50, STATE_FEATURES, "t")
    ep = state_episode(3)
    with pytest.raises(DataError, match="does not fit"):
        writer.add_episode(Episode({k: v for k, v in ep.frames.items() if k != "next.done"}, ep.terminal))
    with pytest.raises(DataError, match="no LeRobot dataset"):
        open_dataset(tmp_path / "nowhere")


def test_journal_counts_only_whole_episodes(tmp_path):
    journal = EpisodeJournal(tmp_path / "j")
    for k in range(3):
        journal.save(image_episode([2, 2, 1], seed=k, index=k))
    (journal.directory / "episode-000003.safetensors.part").write_bytes(b"half an episode")
    journal.save(image_episode([1], index=5))  # after a gap: not part of the prefix
    assert journal.finished() == 3
    journal.discard_after(3)
    assert sorted(p.name for p in journal.directory.iterdir()) == [f"episode-00000{k}.safetensors" for k in range(3)]
    back = journal.load(1)
    _assert_same(image_episode([2, 2, 1], seed=1, index=1), back)
    assert back.meta["terminal_lives"] == 0 and back.index == 1
    light = journal.load(1, light=True)
    assert "observation.image" not in light.frames and "observation.image" in light.terminal and light.length == 3


def test_transitions_state_task_pairs_next_frames_and_terminal(tmp_path):
    from demoflow.tasks import get_task

    eps = [state_episode(n, seed=k, index=k) for k, n in enumerate([4, 2])]
    rms = {"mean": [0.0, 1.0, 2.0, 3.0], "var": [1.0, 4.0, 9.0, 16.0]}
    root = write_state_dataset(tmp_path / "ds", eps, {"task": {"name": "CartPole-v1"}, "expert": {"obs_rms": rms}})
    tr = load_transitions(root, get_task("CartPole-v1"))
    assert np.allclose(tr.obs_mean, rms["mean"]) and np.allclose(tr.obs_std, [1, 2, 3, 4])
    assert len(tr) == 6 and tr.obs.shape == (6, 4) and tr.actions.dtype == np.int64 and tr.n_actions == 2
    assert np.array_equal(tr.obs[:4], eps[0].frames["observation.state"])
    assert np.array_equal(tr.next_obs[:3], eps[0].frames["observation.state"][1:])
    assert np.array_equal(tr.next_obs[3], eps[0].terminal["observation.state"])  # terminal, not episode 1's first frame
    assert np.array_equal(tr.next_obs[5], eps[1].terminal["observation.state"])
    assert tr.dones.tolist() == [False, False, False, True, False, True]
    assert tr.episode_index.tolist() == [0, 0, 0, 0, 1, 1]


def test_transitions_atari_stacks_restart_per_episode(tmp_path):
    from demoflow.tasks import get_task

    eps = [image_episode([3] * 5, seed=0, index=0), image_episode([3] * 3, seed=1, index=1)]
    root = tmp_path / "atari"
    write_dataset(root, eps, repo_id="demoflow/a", fps=15, features=IMAGE_FEATURES, task_text="t",
                  dataset_meta={"task": {"name": "Breakout-v5"}})
    task = get_task("Breakout-v5")
    tr = load_transitions(root, task)
    assert tr.obs.shape == (8, 4, 84, 84) and tr.obs.dtype == np.uint8
    grey = task.learning_obs(eps[1].frames["observation.image"], np.array([True, False, False]))
    assert np.array_equal(tr.obs[5:], grey)  # episode 1 starts with zero padding, not episode 0's frames
    assert np.all(tr.obs[5, :3] == 0)
    # next_obs of the last step ends with the terminal frame (all 255 -> grey 255)
    assert np.all(tr.next_obs[4, -1] == 255) and np.array_equal(tr.next_obs[4, :3], tr.obs[4, 1:])
    assert (root / TERMINAL_PATH).is_file()
    with pytest.raises(DataError, match="observation.state"):
        load_transitions(root, get_task("CartPole-v1"))
