"""Hyper-parameter profiles and the algorithm sequences."""

from __future__ import annotations

import pytest

from demoflow.errors import ConfigError, DataError, NotFoundError
from demoflow.rl.hyperparams import build_policy, policy_kwargs, resolve_rl_config
from demoflow.rl.sequences import SEQUENCES, split_budget
from demoflow.rl.train import FinetuneConfig, _plan


def test_continuous_profile_is_seed_000_appendix_f1() -> None:
    rl = resolve_rl_config("mujoco")
    kw = rl.kwargs
    assert (kw["learning_rate"], kw["clip_range"], kw["ent_coef"], kw["vf_coef"], kw["gae_lambda"]) == (3e-4, 0.1, 0.0, 0.5, 0.95)
    assert rl.policy["net_arch"] == {"pi": [100, 100], "vf": [100, 100]} and rl.policy["activation"] == "tanh"
    assert rl.rollout_steps == 2048 and rl.normalize_obs


def test_atari_profile_is_seed_000_section_4_1() -> None:
    rl = resolve_rl_config("atari")
    kw = rl.kwargs
    assert (kw["learning_rate"], kw["clip_range"], kw["ent_coef"], kw["vf_coef"], kw["gae_lambda"]) == (2.5e-4, 0.1, 0.01, 0.5, 0.95)
    assert rl.n_envs == 8 and kw["n_steps"] == 128 and rl.policy["type"] == "cnn"


def test_seed002_profile_and_trpo_settings() -> None:
    kw = resolve_rl_config("custom", profile="seed002").kwargs
    assert (kw["batch_size"], kw["ent_coef"], kw["learning_rate"], kw["n_steps"], kw["target_kl"], kw["n_epochs"]) == (
        256, 0.007, 2e-4, 64, 0.02, 5
    )
    trpo = resolve_rl_config("mujoco", "trpo").kwargs
    assert trpo["target_kl"] == 0.000193 and trpo["gae_lambda"] == 0.98  # seed 001 Table 3.3


def test_overrides_merge_and_unknown_ones_fail_listing_the_known() -> None:
    rl = resolve_rl_config("mujoco", overrides={"learning_rate": 1e-3, "n_envs": 4, "policy": {"net_arch": {"pi": [8], "vf": [8]}}})
    assert rl.kwargs["learning_rate"] == 1e-3 and rl.n_envs == 4 and rl.policy["net_arch"] == {"pi": [8], "vf": [8]}
    assert rl.policy["activation"] == "tanh"  # the rest of the spec is kept
    with pytest.raises(ConfigError, match="clip_range"):
        resolve_rl_config("mujoco", overrides={"clip_rnage": 0.2})
    with pytest.raises(NotFoundError, match="continuous"):
        resolve_rl_config("mujoco", profile="nope")


def test_policy_spec_rebuilds_the_same_network_as_sb3() -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    rl = resolve_rl_config("mujoco")
    env = gym.make("InvertedPendulum-v5")
    name, kwargs = policy_kwargs(rl.policy)
    model = PPO(name, env, policy_kwargs=kwargs, device="cpu", n_steps=64, batch_size=32)
    rebuilt = build_policy(rl.policy, env.observation_space, env.action_space)
    rebuilt.load_state_dict(model.policy.state_dict())  # strict: same parameter names and shapes
    assert sum(p.numel() for p in rebuilt.parameters()) == sum(p.numel() for p in model.policy.parameters())


def test_budget_split_and_sequence_registry() -> None:
    assert split_budget(1001, 2) == [500, 501]
    assert split_budget(10, 1) == [10]
    with pytest.raises(NotFoundError, match="bc\\+gail\\+ppo"):
        SEQUENCES.get("bc+gail+trpo+ppo")


class _Adv:
    adversarial = True


class _Plain:
    adversarial = False


def test_phase_plans_follow_seed_002() -> None:
    demos = object()
    plan = _plan(SEQUENCES.get("bc+gail+ppo"), FinetuneConfig(steps=1000), _Adv(), demos)
    assert [(p.kind, p.steps, p.learned) for p in plan] == [("bc", 0, False), ("gail", 500, True), ("rl-true", 500, False)]
    plan = _plan(SEQUENCES.get("ppo"), FinetuneConfig(steps=1000), None, None)
    assert [(p.kind, p.learned) for p in plan] == [("rl", False)]  # no reward model: the true reward
    plan = _plan(SEQUENCES.get("ppo"), FinetuneConfig(steps=1000), _Adv(), None)
    assert [(p.kind, p.learned) for p in plan] == [("rl", True)]  # PPO on a GAIL model is GAIL
    plan = _plan(SEQUENCES.get("bc+ppo"), FinetuneConfig(steps=1000), _Plain(), demos)
    assert [(p.kind, p.steps, p.learned) for p in plan] == [("bc", 0, False), ("rl", 1000, True)]
    with pytest.raises(DataError, match="adversarial"):
        _plan(SEQUENCES.get("gail"), FinetuneConfig(), _Plain(), None)
    with pytest.raises(DataError, match="dataset"):
        _plan(SEQUENCES.get("bc"), FinetuneConfig(), None, None)
