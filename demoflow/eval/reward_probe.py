"""Does a learned reward separate the demonstration from other behaviour?

Scores the demo's own transitions and an equal budget of random-policy transitions with a saved
reward model. A reward that is (nearly) the same on both carries little about the task; one that
is higher off the demo rewards leaving it (a prediction-error reward does exactly that).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RewardProbe:
    """Learned-reward statistics on two sets of transitions (per-step rewards, model units).

    Attributes:
        learner: registry name of the reward learner.
        demo_mean / demo_std: over the demonstration's transitions.
        random_mean / random_std: over ``random_steps`` transitions of a uniform-random policy.
        random_steps: how many random-policy transitions were scored.
    """

    learner: str
    demo_mean: float
    demo_std: float
    random_mean: float
    random_std: float
    random_steps: int


def probe_reward(model_dir, dataset_dir, task, random_steps: int = 2000, seed: int = 123) -> RewardProbe:
    """Score the dataset's transitions and ``random_steps`` random-policy ones with the model.

    Args:
        model_dir: a ``reward_model`` artefact directory.
        dataset_dir: the demonstration dataset it was trained on.
        task: the :class:`~demoflow.tasks.Task` (the learner env supplies the random transitions).
        random_steps: random-policy env steps to score (episodes restart as the env ends them).
        seed: env reset seed and action-sampling seed.
    """
    from demoflow.data.lerobot_io import load_transitions
    from demoflow.rewards import load_reward_model

    model = load_reward_model(model_dir)
    demo = load_transitions(dataset_dir, task)
    env = task.make(learning=True, record_info=False)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    rows: list[tuple] = []
    for _ in range(random_steps):
        action = env.action_space.sample()
        nxt, _, terminated, truncated, _ = env.step(action)
        rows.append((obs, action, nxt))
        obs = env.reset()[0] if terminated or truncated else nxt
    env.close()
    o, a, n = (np.asarray(col) for col in zip(*rows))
    if not task.discrete:
        a = a.astype(np.float32)
    on_demo = model.reward(demo.obs, demo.actions, demo.next_obs).numpy()
    off_demo = model.reward(o.astype(demo.obs.dtype), a, n.astype(demo.obs.dtype)).numpy()
    return RewardProbe(
        model.name, float(on_demo.mean()), float(on_demo.std()), float(off_demo.mean()), float(off_demo.std()), random_steps
    )
