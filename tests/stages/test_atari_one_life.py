"""Issue 4's Atari path through the real stages: a one-life Breakout demo, vPERL-Small and GIRIL.

Random player (scripted ``random`` expert) -> collect 2 stochastic episodes -> truncate one-life
-> train_reward vperl (Small, K = 2) and giril, 3 epochs each (the shared
fixture in tests/atari_fixtures.py) -> load_reward_model. Checks the
documented shapes: reward (B,), vPERL-Small reward map (B, 18, 18) and value map (B, 18, 18),
GIRIL's next-state error map (B, 84, 84). pipelines/atari-one-life.yaml is the same shape at a
real (small) budget.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.atari_fixtures import EPOCHS, TASK


def test_each_one_life_episode_ends_at_the_first_life_lost(breakout_one_life):
    from demoflow.data.lerobot_io import load_episodes

    full, demo = breakout_one_life.full, breakout_one_life.demo
    sources, cuts = load_episodes(full.path), load_episodes(demo.path)
    assert len(sources) == len(cuts) == 2
    for src, cut in zip(sources, cuts):
        lives = src.frames["lives"]
        lost = np.flatnonzero(src.next_lives() < lives)
        assert lives[0] == 5 and len(lost) > 0, "the random player must lose a life for the test to mean anything"
        assert cut.length == lost[0] + 1 < src.length  # the step that lost the life is the demo's last
        assert np.all(cut.frames["lives"] == 5) and cut.meta["terminal_lives"] == 4
        assert cut.frames["next.done"][-1] and not cut.frames["next.done"][:-1].any()
        assert np.array_equal(cut.frames["observation.image"], src.frames["observation.image"][: cut.length])
    assert demo.manifest.metrics["frames"] == sum(cut.length for cut in cuts)


@pytest.mark.parametrize(
    ("learner", "map_shape"),
    [("vperl", (18, 18)), ("giril", (84, 84))],  # VPERL-NOTES §2 (Small); giril.py: per-pixel error, mean over 4 frames
)
def test_reward_models_score_the_demo_with_the_documented_map_shapes(breakout_one_life, learner, map_shape):
    import torch

    from demoflow.data.lerobot_io import load_transitions
    from demoflow.rewards import load_reward_model
    from demoflow.tasks import get_task

    demo, art = breakout_one_life.demo, breakout_one_life.models[learner]
    m = art.manifest.metrics
    assert m["learner"] == learner and m["task"] == TASK and m["epochs"] == EPOCHS and np.isfinite(m["loss"])
    t = load_transitions(demo.path, get_task(TASK))
    assert t.obs.shape[1:] == (4, 84, 84) and t.obs.dtype == np.uint8
    assert m["transitions"] == len(t) == demo.manifest.metrics["frames"]
    model = load_reward_model(art.path)
    assert model.name == learner
    b = min(len(t), 9)
    with torch.no_grad():
        r = model.reward(t.obs[:b], t.actions[:b], t.next_obs[:b]).numpy()
        maps = model.reward_map(t.obs[:b], t.next_obs[:b], t.actions[:b]).numpy()
    assert r.shape == (b,) and np.all(np.isfinite(r))
    assert maps.shape == (b, *map_shape) and np.all(np.isfinite(maps))
    if learner == "vperl":
        # the headline reward is R_Mean of the map (seed 000 §3), and V* has the map's shape
        np.testing.assert_allclose(r, maps.reshape(b, -1).mean(axis=1), rtol=1e-5, atol=1e-6)
        assert model.value_map(t.obs[:b], t.next_obs[:b]).shape == (b, *map_shape)
    else:
        # GIRIL's reward is its map's mean: the next-state prediction error on [0, 1] frames
        np.testing.assert_allclose(r, maps.reshape(b, -1).mean(axis=1), rtol=1e-4, atol=1e-7)
        assert np.all(maps >= 0)
