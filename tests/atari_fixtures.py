"""One tiny one-life Breakout study, built once per test session and shared by the tests of the
Atari stages (tests/stages/test_atari_one_life.py) and of the reward-map view (tests/viz).

Random player (scripted ``random`` expert) -> collect 2 stochastic episodes -> truncate one-life
-> train_reward vperl (Small, R_Mean, K = 2), giril (3 epochs each) and gail (no fitting).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from demoflow.store import Artefact, Store

TASK = "Breakout-v5"
EPOCHS = 3


@dataclass(frozen=True)
class OneLifeStudy:
    """What the fixture built: its directory, store, datasets and reward models by learner."""

    tmp: Path
    store: Store
    full: Artefact
    demo: Artefact
    models: dict[str, Artefact]


@pytest.fixture(scope="session")
def breakout_one_life(tmp_path_factory) -> OneLifeStudy:
    import torch

    from demoflow.pipeline.runner import run_instance
    from demoflow.stages.base import load_stages

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    stages = load_stages()
    tmp = tmp_path_factory.mktemp("breakout-one-life")
    store = Store(tmp / "home", tmp / "datasets")

    def run(stage: str, inputs: dict, **params) -> Artefact:
        spec = stages.get(stage)
        return run_instance(store, spec, spec.params(**params), inputs).artefact

    try:
        expert = run("expert", {}, task=TASK, algo="scripted", scripted="random", eval_episodes=0)
        # max_steps only guards the test's time: a random player loses all 5 lives in ~200 steps
        full = run("collect", {"expert": [expert]}, episodes=2, seed=0, mode="stochastic", max_steps=2000)
        demo = run("truncate", {"dataset": [full]}, mode="one-life")
        models = {
            "vperl": run("train_reward", {"dataset": [demo]}, learner="vperl",
                         config={"size": "small", "reduce": "mean", "k": 2}, epochs=EPOCHS, seed=0),
            "giril": run("train_reward", {"dataset": [demo]}, learner="giril", epochs=EPOCHS, seed=0),
            "gail": run("train_reward", {"dataset": [demo]}, learner="gail"),
        }
    finally:
        torch.set_num_threads(threads)
    return OneLifeStudy(tmp, store, full, demo, models)
