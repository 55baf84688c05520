"""Exact tests of the pure clean/truncate functions on hand-made episodes (no LeRobot, no env)."""

from __future__ import annotations

import numpy as np
import pytest

from demoflow.data import transforms as tf
from demoflow.data.episode import Episode
from demoflow.errors import ConfigError, DataError
from tests.data.builders import IMAGE_FEATURES, STATE_FEATURES, image_episode, state_episode


def _episodes(*lengths: int) -> list[Episode]:
    return [state_episode(n, seed=k, index=k) for k, n in enumerate(lengths)]


# ---------------------------------------------------------------------------- clean
def test_clean_keeps_valid_episodes_untouched():
    eps = _episodes(5, 6, 7)
    result = tf.clean(eps, STATE_FEATURES, n_actions=2)
    assert [e.index for e in result.kept] == [0, 1, 2] and result.dropped == []
    assert result.kept[1] is eps[1]


def test_clean_drops_each_rule_with_its_reason():
    eps = _episodes(10, 3, 10, 10, 10, 10)
    eps[2].frames["observation.state"][4, 1] = np.nan  # non-finite
    eps[3].frames["next.reward"][:] = -1.0  # low return
    eps[4].frames["action"][0] = 7  # outside Discrete(2)
    eps[5] = Episode({k: v.copy() for k, v in eps[0].frames.items()}, eps[0].terminal, {}, index=5)  # duplicate of 0
    result = tf.clean(eps, STATE_FEATURES, min_length=5, min_return=0.0, n_actions=2)
    reasons = {d.episode: d.reason for d in result.dropped}
    assert [e.index for e in result.kept] == [0]
    assert reasons[1] == "shorter than min_length=5 (3 frames)"
    assert reasons[2].startswith("non-finite values") and "observation.state" in reasons[2]
    assert reasons[3] == "return below min_return=0 (-10)"
    assert reasons[4].startswith("invalid: actions outside [0, 2)")
    assert reasons[5] == "duplicate of episode 0"
    assert result.reasons() == {"shorter than min_length=5": 1, "non-finite values": 1, "return below min_return=0": 1,
                                "invalid": 1, "duplicate of episode 0": 1}


def test_clean_checks_dtypes_shapes_and_continuous_bounds():
    features = {**STATE_FEATURES, "action": {"dtype": "float32", "shape": (2,), "names": None}}
    good = state_episode(4, index=0)
    frames = dict(good.frames, action=np.zeros((4, 2), np.float32))
    ok = Episode(frames, good.terminal, {}, index=0)
    out_of_bounds = Episode(dict(frames, action=np.full((4, 2), 3.0, np.float32)), good.terminal, {}, index=1)
    wrong_dtype = Episode(dict(frames, action=np.zeros((4, 2), np.float64)), good.terminal, {}, index=2)
    wrong_shape = Episode(dict(frames, action=np.zeros((4, 3), np.float32)), good.terminal, {}, index=3)
    result = tf.clean([ok, out_of_bounds, wrong_dtype, wrong_shape], features, action_low=-np.ones(2), action_high=np.ones(2))
    reasons = {d.episode: d.reason for d in result.dropped}
    assert [e.index for e in result.kept] == [0]
    assert "actions outside the action bounds" in reasons[1]
    assert "dtype float64, expected float32" in reasons[2]
    assert "frame shape (3,), expected (2,)" in reasons[3]


def test_clean_everything_dropped_gives_an_empty_result_and_reasons():
    result = tf.clean(_episodes(2, 3), STATE_FEATURES, min_length=10)
    assert result.kept == [] and len(result.dropped) == 2


def test_clean_empty_input_and_success_without_feature_are_clear_errors():
    with pytest.raises(DataError, match="no episodes"):
        tf.clean([], STATE_FEATURES)
    with pytest.raises(DataError, match="next.success"):
        tf.clean(_episodes(3), STATE_FEATURES, require_success=True)


def test_clean_require_success():
    features = {**STATE_FEATURES, "next.success": {"dtype": "bool", "shape": (1,), "names": None}}
    eps = []
    for k, hit in enumerate([True, False]):
        ep = state_episode(4, seed=k, index=k)
        success = np.zeros(4, bool)
        success[-1] = hit
        eps.append(Episode({**ep.frames, "next.success": success}, ep.terminal, {}, index=k))
    result = tf.clean(eps, features, require_success=True)
    assert [e.index for e in result.kept] == [0] and result.dropped[0].reason == "no success"


# ---------------------------------------------------------------------------- one-life
def test_one_life_cuts_at_the_first_life_lost():
    # lives observed with frames 0..9; the step from frame 3 to 4 loses the first life
    ep = image_episode([3, 3, 3, 3, 2, 2, 2, 1, 1, 1], index=0, terminal_lives=0)
    result = tf.truncate_one_life([ep])
    (cut,) = result.kept
    assert cut.length == 4
    assert np.all(cut.frames["lives"] == 3) and cut.meta["terminal_lives"] == 2
    assert cut.frames["next.done"].tolist() == [False, False, False, True]
    assert np.array_equal(cut.terminal["observation.image"], ep.frames["observation.image"][4])
    assert cut.meta["terminated"] is True and cut.meta["cut"] == "one-life"
    assert np.array_equal(cut.frames["observation.image"], ep.frames["observation.image"][:4])
    assert ep.length == 10 and ep.frames["next.done"].sum() == 1  # the input is unchanged


def test_one_life_loss_on_the_last_step_and_never():
    last = image_episode([2, 2, 2], index=0, terminal_lives=1)  # lost by the final action
    never = image_episode([2, 2, 2], index=1, terminal_lives=2)  # time limit first
    result = tf.truncate_one_life([last, never])
    assert [e.length for e in result.kept] == [3, 3]
    assert tf.first_life_lost(last) == 3 and tf.first_life_lost(never) is None
    assert result.notes == ["episode 1 never loses a life: kept whole (3 frames)"]


def test_one_life_without_lives_feature_is_a_clear_error():
    with pytest.raises(DataError, match="lives"):
        tf.truncate_one_life(_episodes(5))
    with pytest.raises(DataError, match="no episodes"):
        tf.truncate_one_life([])


# ---------------------------------------------------------------------------- horizon, subset
def test_horizon_cuts_long_episodes_only():
    eps = _episodes(10, 3)
    result = tf.truncate_horizon(eps, 4)
    long, short = result.kept
    assert long.length == 4 and short is eps[1]
    assert long.frames["next.done"].tolist() == [False, False, False, True]
    assert np.array_equal(long.terminal["observation.state"], eps[0].frames["observation.state"][4])
    assert long.meta["truncated"] is True and long.meta["terminated"] is False
    with pytest.raises(ConfigError):
        tf.truncate_horizon(eps, 0)


def test_subset_first_n_and_seeded_sample():
    eps = _episodes(*([3] * 10))
    first = tf.subset(eps, 3)
    assert [e.index for e in first.kept] == [0, 1, 2] and len(first.dropped) == 7
    a = tf.subset(eps, 4, sample=True, pool=8, rng=np.random.default_rng(7))
    b = tf.subset(eps, 4, sample=True, pool=8, rng=np.random.default_rng(7))
    c = tf.subset(eps, 4, sample=True, pool=8, rng=np.random.default_rng(8))
    picked = [e.index for e in a.kept]
    assert picked == [e.index for e in b.kept] and picked == sorted(picked) and max(picked) < 8
    assert picked != [e.index for e in c.kept]
    with pytest.raises(DataError, match="asked for 11"):
        tf.subset(eps, 11)
    with pytest.raises(DataError, match="first 20"):
        tf.subset(eps, 2, sample=True, pool=20, rng=np.random.default_rng(0))


# ---------------------------------------------------------------------------- mask-score
def test_mask_score_blacks_out_the_region_only():
    ep = image_episode([1, 1, 1, 1])
    regions = tf.mask_regions_for("Breakout-v5")
    assert regions == ((0, 0, 6, 84),)
    (masked,) = tf.mask_score([ep], regions).kept
    images, before = masked.frames["observation.image"], ep.frames["observation.image"]
    assert np.all(images[:, :6] == 0) and np.all(masked.terminal["observation.image"][:6] == 0)
    assert np.array_equal(images[:, 6:], before[:, 6:]) and np.all(before[:, :6] > 0)
    assert np.array_equal(masked.terminal["observation.image"][6:], ep.terminal["observation.image"][6:])
    assert masked.meta["masked"] == [[0, 0, 6, 84]]


def test_mask_score_errors():
    with pytest.raises(ConfigError, match="no default"):
        tf.mask_regions_for("CartPole-v1")
    with pytest.raises(ConfigError, match="outside"):
        tf.mask_score([image_episode([1, 1])], [(0, 0, 90, 84)])
    with pytest.raises(DataError, match="observation.image"):
        tf.mask_score(_episodes(3), [(0, 0, 6, 84)])
    assert set(tf.MASK_REGIONS) == {"KungFuMaster", "BattleZone", "Centipede", "Seaquest", "Qbert", "Breakout",
                                    "BeamRider", "SpaceInvaders", "Krull", "TimePilot"}


def test_features_fixture_matches_image_episode():
    assert tf.validate_episode(image_episode([1, 1]), IMAGE_FEATURES, n_actions=4) == []
