"""Contract tests run against EVERY registered reward learner (a new one is covered automatically)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import torch

from demoflow.data.types import Transitions
from demoflow.errors import ConfigError, DataError, NotFoundError
from demoflow.rewards import REWARD_LEARNERS, BaseRewardLearner, RewardLearner, load_reward_model, make_learner
from demoflow.rewards.base import AdversarialRewardLearner
from tests.rewards.helpers import image_transitions, state_transitions, tiny_config

NAMES = REWARD_LEARNERS.names()
DATA = {
    "state-continuous": lambda: state_transitions(n=16, discrete=False),
    "state-discrete": lambda: state_transitions(n=16, action_dim=3, discrete=True),
    "image-discrete": lambda: image_transitions(n=8),
    "image-continuous": lambda: image_transitions(n=8, action_dim=2),
}
B = 5


def test_all_learners_of_the_spec_are_registered():
    assert {"vperl", "vperl-abt", "vperl-transition", "perl", "supervised-perl", "giril", "vin", "gail", "vail"} <= set(NAMES)


def _supports(cls: type[BaseRewardLearner], kind: str) -> bool:
    modality, actions = kind.split("-")
    ok = modality in cls.modalities and actions in cls.action_kinds
    return ok and not (cls.adversarial and kind == "image-continuous")


def _score(learner, t, n=B):
    return learner.reward(t.obs[:n], t.actions[:n], t.next_obs[:n])


@pytest.mark.parametrize("kind", list(DATA))
@pytest.mark.parametrize("name", NAMES)
def test_fit_score_save_load(name, kind, tmp_path):
    cls = REWARD_LEARNERS.get(name)
    t = DATA[kind]()
    learner = make_learner(name, tiny_config(name))
    if not _supports(cls, kind):
        with pytest.raises(DataError):
            learner.fit(t, seed=0)
        return
    assert isinstance(learner, RewardLearner)
    metrics = learner.fit(t, seed=0)
    json.dumps(metrics, allow_nan=False)  # metrics go into a JSON manifest
    if cls.adversarial:
        assert isinstance(learner, AdversarialRewardLearner)
        before = _score(learner, t)
        stats = learner.update(t.obs, t.actions, t.next_obs)
        assert np.isfinite(stats["loss"]) and stats["updates"] == 1
        assert not torch.equal(before, _score(learner, t))  # the discriminator moved
    r = _score(learner, t)
    assert r.shape == (B,) and r.dtype == torch.float32 and torch.isfinite(r).all() and not r.requires_grad
    # torch or numpy input, any batch size
    assert torch.equal(learner.reward(torch.as_tensor(t.obs[:B]), torch.as_tensor(t.actions[:B]), torch.as_tensor(t.next_obs[:B])), r)
    assert learner.reward(t.obs[:1], t.actions[:1], t.next_obs[:1]).shape == (1,)

    learner.save(tmp_path)
    files = sorted(p.name for p in tmp_path.iterdir())
    assert "model.safetensors" in files and "config.json" in files
    assert not any(f.endswith((".pt", ".pth", ".pkl", ".pickle")) for f in files)
    meta = json.loads((tmp_path / "config.json").read_text())
    assert meta["learner"] == name and meta["config"] == learner.config.model_dump(mode="json")
    loaded = load_reward_model(tmp_path)
    assert type(loaded) is cls and loaded.config == learner.config
    assert torch.equal(_score(loaded, t), r)
    if cls.has_reward_map:
        maps = loaded.reward_map(t.obs[:B], t.next_obs[:B], t.actions[:B])
        assert maps.shape[0] == B and maps.ndim == (3 if t.is_image else 2) and torch.isfinite(maps).all()
        torch.testing.assert_close(maps, learner.reward_map(t.obs[:B], t.next_obs[:B], t.actions[:B]))
    else:
        with pytest.raises(ConfigError):
            loaded.reward_map(t.obs[:B], t.next_obs[:B], t.actions[:B])
    if cls.has_value_map:
        assert loaded.value_map(t.obs[:B], t.next_obs[:B]).shape[0] == B
    if cls.adversarial:  # a loaded discriminator keeps training against the saved demos
        assert torch.isfinite(torch.tensor(loaded.update(t.obs, t.actions)["loss"]))


@pytest.mark.parametrize("name", NAMES)
def test_bad_transitions_are_data_errors(name):
    learner = make_learner(name, tiny_config(name))
    t = state_transitions(n=8)
    empty = Transitions(t.obs[:0], t.actions[:0], t.next_obs[:0], t.dones[:0], t.episode_index[:0])
    no_width = dataclasses.replace(t, actions=np.zeros((8, 0), np.float32))
    float_discrete = dataclasses.replace(t, actions=np.zeros(8, np.float32), n_actions=3)
    out_of_range = dataclasses.replace(t, actions=np.full(8, 5, np.int64), n_actions=3)
    integer_state = dataclasses.replace(t, obs=t.obs.astype(np.int64), next_obs=t.next_obs.astype(np.int64))
    unstacked = image_transitions(n=4)
    unstacked = dataclasses.replace(unstacked, obs=unstacked.obs[:, 0], next_obs=unstacked.next_obs[:, 0])
    nan_state = dataclasses.replace(t, obs=np.full_like(t.obs, np.nan))
    for bad in (empty, no_width, float_discrete, out_of_range, integer_state, unstacked, nan_state):
        with pytest.raises(DataError):
            learner.fit(bad, seed=0)
    missing = state_transitions(n=8)
    object.__setattr__(missing, "actions", None)
    with pytest.raises(DataError, match="no actions"):
        learner.fit(missing, seed=0)
    assert not learner.fitted


@pytest.mark.parametrize("name", NAMES)
def test_scoring_data_from_another_space_is_a_data_error(name):
    learner = make_learner(name, tiny_config(name))
    t = state_transitions(n=8, d=5)
    learner.fit(t, seed=0)
    other = state_transitions(n=4, d=6)
    with pytest.raises(DataError):
        learner.reward(other.obs, other.actions, other.next_obs)
    with pytest.raises(DataError):
        learner.reward(t.obs[:3], t.actions[:3], t.next_obs[:2])
    with pytest.raises(DataError):
        learner.reward(t.obs[:3], np.zeros((3, 7), np.float32), t.next_obs[:3])
    if learner.uses_actions:
        with pytest.raises(DataError):
            learner.reward(t.obs[:3], None, t.next_obs[:3])


def test_a_learner_restricted_to_frames_names_the_alternatives():
    cls = REWARD_LEARNERS.get("vperl")
    frames_only = type("FramesOnly", (cls,), {"name": "frames-only", "modalities": frozenset({"image"})})
    with pytest.raises(DataError, match="use one of"):
        frames_only(tiny_config("vperl")).fit(state_transitions(n=8), seed=0)


def test_unknown_names_and_fields_are_clean_errors(tmp_path):
    with pytest.raises(NotFoundError, match="vperl"):
        make_learner("vpearl")
    with pytest.raises(ConfigError, match="valid fields"):
        make_learner("vperl", {"sise": "small"})
    with pytest.raises(ConfigError):
        make_learner("vperl", {"size": "medium"})
    with pytest.raises(NotFoundError):
        load_reward_model(tmp_path)
    with pytest.raises(ConfigError, match="not fitted"):
        make_learner("vin").reward(np.zeros((1, 3), np.float32), None, np.zeros((1, 3), np.float32))


def test_defaults_are_the_papers():
    v = make_learner("vperl").config
    assert (v.k, v.lr, v.batch_size, v.epochs, v.size, v.reduce, v.prior, v.beta) == (10, 3e-5, 32, 50_000, "small", "mean", "learned", 1.0)
    assert (v.l_h, v.l_q, v.fa_hidden) == (150, 10, 32)
    g = make_learner("gail").config
    assert (g.hidden, g.activation, g.lr, g.batch_size) == ((100, 100), "tanh", 1e-3, 64)
    assert make_learner("giril").config.lr == 3e-5
