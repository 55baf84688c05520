"""The shared training protocol: pair subsampling, drop_last batching, seeding."""

from __future__ import annotations

import numpy as np
import torch

from demoflow.rewards import make_learner
from demoflow.rewards.training import epoch_batches, episode_positions, subsample_pairs
from tests.rewards.helpers import image_transitions, state_transitions, tiny_config


def test_episode_positions_restart_per_episode():
    assert episode_positions(np.array([0, 0, 0, 1, 1, 2])).tolist() == [0, 1, 2, 0, 1, 0]


def test_subsample_every_stride_from_the_offset_in_every_episode():
    ep = np.array([0] * 10 + [1] * 6)
    assert subsample_pairs(ep, 4, 1).tolist() == [1, 5, 9, 11, 15]
    assert subsample_pairs(ep, 4, 0).tolist() == [0, 4, 8, 10, 14]
    assert subsample_pairs(ep, 1, 0).tolist() == list(range(16))
    # a 1,000-step pendulum demo at stride 20 keeps 50 pairs; 1,576 Breakout pairs at stride 4 keep 394
    assert len(subsample_pairs(np.zeros(1000, int), 20, 7)) == 50
    assert len(subsample_pairs(np.zeros(1576, int), 4, 3)) == 394


def test_epoch_batches_drop_last_and_small_datasets():
    gen = torch.Generator().manual_seed(0)
    batches = epoch_batches(100, 32, gen)
    assert [len(b) for b in batches] == [32, 32, 32]  # drop_last: 4 leftovers unused this epoch
    assert len(torch.cat(batches).unique()) == 96
    assert [len(b) for b in epoch_batches(41, 32, gen)] == [32]  # Centipede's 41 pairs: 1 batch/epoch (notes §1)
    small = epoch_batches(20, 32, gen)  # fewer pairs than a batch: one batch of all of them
    assert len(small) == 1 and sorted(small[0].tolist()) == list(range(20))
    assert [len(b) for b in epoch_batches(64, 32, gen)] == [32, 32]


def test_fit_is_deterministic_given_the_seed_and_leaves_the_global_rng_alone():
    t = state_transitions(n=40)
    state = torch.get_rng_state()
    runs = []
    for _ in range(2):
        learner = make_learner("vperl", tiny_config("vperl", epochs=2, stride=None))
        metrics = learner.fit(t, seed=3)
        runs.append((metrics, learner.reward(t.obs, t.actions, t.next_obs)))
    assert torch.equal(torch.get_rng_state(), state)
    assert torch.equal(runs[0][1], runs[1][1])
    assert runs[0][0]["history"] == runs[1][0]["history"]
    other = make_learner("vperl", tiny_config("vperl", epochs=2, stride=None))
    other.fit(t, seed=4)
    assert not torch.equal(other.reward(t.obs, t.actions, t.next_obs), runs[0][1])


def test_default_strides_and_recorded_offset():
    metrics = make_learner("vperl-abt", tiny_config("vperl-abt", stride=None)).fit(state_transitions(n=60), seed=0)
    assert metrics["subsample_stride"] == 20 and 0 <= metrics["subsample_offset"] < 20
    assert metrics["pairs"] == len(subsample_pairs(np.zeros(60, int), 20, metrics["subsample_offset"]))
    metrics = make_learner("vperl-abt", tiny_config("vperl-abt", stride=None)).fit(image_transitions(n=8), seed=0)
    assert metrics["subsample_stride"] == 4 and metrics["pairs"] == 2 and metrics["batches_per_epoch"] == 1


def test_history_has_one_row_per_epoch_and_progress_is_called():
    calls = []
    learner = make_learner("vperl", tiny_config("vperl", epochs=3))
    metrics = learner.fit(state_transitions(n=12), seed=0, progress=lambda e, row: calls.append((e, row)))
    assert [e for e, _ in calls] == [1, 2, 3]
    assert [row["epoch"] for row in metrics["history"]] == [1, 2, 3]
    assert {"loss", "recon", "kl", "action", "r_mean", "r_max"} <= set(calls[-1][1])
    assert metrics["steps"] == 3 * 3  # 12 pairs, batch 4, drop_last
    assert calls[-1][1]["loss"] == metrics["loss"]


def test_training_lowers_the_loss():
    t = state_transitions(n=32)
    learner = make_learner("vperl-abt", tiny_config("vperl-abt", epochs=60, lr=3e-3, batch_size=32))
    history = learner.fit(t, seed=0)["history"]
    assert history[-1]["loss"] < 0.7 * history[0]["loss"]
