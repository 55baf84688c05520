import math

import numpy as np

from demoflow.pipeline.runner import run_instance
from demoflow.stages.base import load_stages


def test_probe_scores_demo_and_random_transitions(store):
    from demoflow.data.lerobot_io import load_transitions
    from demoflow.eval.reward_probe import probe_reward
    from demoflow.rewards import load_reward_model
    from demoflow.tasks import get_task

    stages = load_stages()
    expert_spec, collect, train = stages.get("expert"), stages.get("collect"), stages.get("train_reward")
    expert = run_instance(store, expert_spec, expert_spec.params(task="CartPole-v1", algo="scripted", eval_episodes=0), {})
    demo = run_instance(store, collect, collect.params(episodes=1, max_steps=40), {"expert": [expert.artefact]}).artefact
    model = run_instance(store, train, train.params(learner="giril", epochs=2), {"dataset": [demo]}).artefact
    task = get_task("CartPole-v1")
    probe = probe_reward(model.path, demo.path, task, random_steps=50, seed=1)
    assert probe.learner == "giril" and probe.random_steps == 50
    assert all(math.isfinite(v) for v in (probe.demo_mean, probe.demo_std, probe.random_mean, probe.random_std))
    transitions = load_transitions(demo.path, task)
    expected = load_reward_model(model.path).reward(transitions.obs, transitions.actions, transitions.next_obs).numpy()
    assert np.isclose(probe.demo_mean, expected.mean())
    assert probe == probe_reward(model.path, demo.path, task, random_steps=50, seed=1)  # seeded: repeatable
