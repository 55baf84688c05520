"""Dataset cards: what README.md says, rendered from cards/ through LeRobot's card helper."""

from __future__ import annotations

import re

from demoflow.data.cards import card_summary, studies_for, write_card
from demoflow.data.layout import CARD_NAME
from tests.data.builders import state_episode, write_state_dataset

META = {
    "stage": "clean",
    "artefact_id": "c1c1c1c1c1c1c1c1",
    "task": {"name": "CartPole-v1", "env_id": "CartPole-v1", "family": "classic", "modality": "state",
             "card": "**CartPole-v1** paragraph from the task registry."},
    "expert": {"artefact": "e0e0e0e0e0e0e0e0", "algo": "ppo", "scripted": None, "train_steps": 60000, "seed": 3,
               "eval_return_mean": 498.5, "eval_return_std": 2.5, "eval_episodes": 10},
    "collect": {"episodes": 4, "seed": 100, "mode": "noise", "epsilon": 0.2, "noise_std": 0.0, "max_steps": None, "video": False},
    "license": "apache-2.0",
    "lineage": [
        {"stage": "collect", "artefact": "a0a0a0a0a0a0a0a0", "input": "e0e0e0e0e0e0e0e0", "params": {"episodes": 4},
         "episodes": 4, "frames": 40, "dropped": []},
        {"stage": "clean", "artefact": "c1c1c1c1c1c1c1c1", "input": "a0a0a0a0a0a0a0a0", "params": {"min_length": 9},
         "episodes": 2, "frames": 30,
         "dropped": [{"stage": "clean", "episode": 1, "reason": "shorter than min_length=9 (5 frames)"},
                     {"stage": "clean", "episode": 3, "reason": "shorter than min_length=9 (5 frames)"}]},
    ],
}


def test_card_contents(tmp_path):
    root = write_state_dataset(tmp_path / "cartpole-v1-clean-c1c1c1c1c1c1c1c1",
                               [state_episode(10, seed=100, index=0), state_episode(20, seed=102, reward=2.0, index=1)], META)
    path = write_card(root)
    assert path == root / CARD_NAME
    card = path.read_text()
    front = card.split("---")[1]
    assert "license: apache-2.0" in front and "- LeRobot" in front and "- demoflow" in front and "- CartPole-v1" in front
    assert "data_files: data/*/*.parquet" in front
    # task and env id, task paragraph
    assert "`CartPole-v1` (gymnasium id `CartPole-v1`, classic, state observations)" in card
    assert "paragraph from the task registry" in card
    # expert provenance
    assert "`e0e0e0e0e0e0e0e0`" in card and "**ppo**" in card and "60,000 training steps" in card and "498.50 ± 2.50" in card
    assert "mode **noise** (epsilon 0.2" in card and "env seeds 100 … 103" in card
    # episodes, frames and return statistics (returns 10 and 40)
    assert "| Episodes | 2 |" in card and "30 at 50 fps" in card
    assert "mean 25.00 ± 15.00 (min 10.00, max 40.00)" in card
    # lineage and what was dropped and why
    assert re.search(r"\| 1 \| `collect` \| `a0a0a0a0a0a0a0a0` .* \| 4 \| 40 \|", card)
    assert re.search(r"\| 2 \| `clean` \| `c1c1c1c1c1c1c1c1` \| min_length=9 \| 2 \| 30 \|", card)
    assert card.count("shorter than min_length=9 (5 frames)") == 2
    # citations of the studies, license, loading snippet with the committed directory name
    assert "@misc{kalkur_lfd" in card and "Learning from Demonstrations: Applications to Autonomous UAV Landing" in card
    assert "**License:** apache-2.0" in card
    assert 'LeRobotDataset("demoflow/cartpole-v1-clean-c1c1c1c1c1c1c1c1", root="cartpole-v1-clean-c1c1c1c1c1c1c1c1")' in card
    assert '"total_episodes": 2' in card  # LeRobot's own dataset structure block


def test_card_summary_lines(tmp_path):
    root = write_state_dataset(tmp_path / "ds", [state_episode(10, index=0), state_episode(20, index=1)], META)
    text = card_summary(root)
    assert "2 episodes, 30 frames at 50 fps" in text
    assert "expert e0e0e0e0e0e0e0e0 (ppo)" in text
    assert "lineage collect:a0a0a0a0a0a0a0a0 -> clean:c1c1c1c1c1c1c1c1" in text
    assert "dropped 2 shorter than min_length=9" in text


def test_studies_cited_per_task():
    assert [s["id"] for s in studies_for("Breakout-v5", "atari")] == ["000"]
    assert [s["id"] for s in studies_for("InvertedPendulum-v5", "mujoco")] == ["000"]
    assert [s["id"] for s in studies_for("Hopper-v5", "mujoco")] == ["001"]
    assert [s["id"] for s in studies_for("Warehouse-v0", "custom")] == ["002"]
