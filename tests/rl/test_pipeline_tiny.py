"""pipelines/inverted-pendulums.yaml end to end on a tiny budget (same stages, same wiring)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

PIPELINE = Path(__file__).resolve().parents[2] / "pipelines" / "inverted-pendulums.yaml"

TINY_PARAMS = {
    "expert": {"steps": 2048, "eval_episodes": 1, "n_envs": 1},
    "demo_raw": {"max_steps": 60},
    "demo": {"horizon": 50},
    "reward": {"epochs": 2},
    "ppo": {"steps": 256, "n_envs": 2, "checkpoints": [128], "horizon": 60,
            "overrides": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}},
    "bc": {"bc_epochs": 2, "n_envs": 2},
    "bc_ppo": {"bc_epochs": 2, "steps": 128, "n_envs": 2, "checkpoints": [],
               "overrides": {"n_steps": 64, "batch_size": 64, "n_epochs": 1}},
    "evaluate": {"episodes": 2}, "evaluate_bc": {"episodes": 2}, "evaluate_bc_ppo": {"episodes": 2},
}


def test_the_real_pipeline_file_plans_the_full_study(store) -> None:
    from demoflow.pipeline.plan import plan
    from demoflow.pipeline.schema import load_pipeline

    instances = plan(load_pipeline(PIPELINE), store, str(PIPELINE))
    count = {}
    for inst in instances:
        count[inst.stage] = count.get(inst.stage, 0) + 1
    # 2 tasks x 5 learned rewards x 2 terminations x 3 seeds, plus BC and BC+PPO x 3 seeds x 2 tasks
    assert count == {"expert": 2, "demo_raw": 2, "demo": 2, "reward": 10, "ppo": 60, "evaluate": 60,
                     "bc": 6, "evaluate_bc": 6, "bc_ppo": 6, "evaluate_bc_ppo": 6}
    ppo = [i for i in instances if i.stage == "ppo"]
    assert {(i.coords["task"], i.coords["learner"], i.params.termination, i.params.seed) for i in ppo} == {
        (t, l, term, s) for t in ("InvertedPendulum-v5", "InvertedDoublePendulum-v5")
        for l in ("vperl", "giril", "gail", "vail", "vin") for term in ("env", "hidden") for s in (0, 1, 2)
    }


@pytest.mark.slow
def test_tiny_inverted_pendulum_pipeline_runs_end_to_end(store_dirs, tmp_path, monkeypatch) -> None:
    import torch

    from demoflow.cli import main
    from demoflow.store import Store

    torch.set_num_threads(1)
    raw = yaml.safe_load(PIPELINE.read_text())
    for stage, params in TINY_PARAMS.items():
        raw["stages"][stage].setdefault("params", {}).update(params)
    raw["stages"]["expert"]["matrix"]["task"] = ["InvertedPendulum-v5"]
    raw["stages"]["reward"]["matrix"]["learner"] = ["vperl", "gail"]
    raw["stages"]["ppo"]["matrix"]["seed"] = [0]
    raw["stages"]["bc"]["matrix"]["seed"] = [0]
    raw["stages"]["bc_ppo"]["matrix"]["seed"] = [0]
    tiny = tmp_path / "inverted-pendulums-tiny.yaml"
    tiny.write_text(yaml.safe_dump(raw))
    monkeypatch.chdir(tmp_path)
    try:
        main(["run", str(tiny)])
    except SystemExit as exc:  # typer may exit 0 on success
        assert exc.code in (0, None)
    store = Store(*store_dirs)
    evaluations = store.all("evaluation")
    assert len(evaluations) == 2 * 2 + 1 + 1  # vperl/gail x env/hidden, BC, BC+PPO
    for art in evaluations:
        m = art.manifest.metrics
        assert m["episodes"] == 2 and m["task"] == "InvertedPendulum-v5"
        assert m["demo_return"] is not None and m["expert_return"] is not None  # found up the lineage
        assert m["pct_demo"] is not None
    policies = {a.manifest.params["termination"] for a in store.all("policy") if a.manifest.params["algo"] == "ppo"}
    assert policies == {"env", "hidden"}

    # the results table groups the evaluations by task, method and termination
    from demoflow.eval.results import collect_rows

    rows = collect_rows(store, [a.id for a in evaluations])
    assert {(r.method, r.termination) for r in rows} == {
        ("vperl", "env"), ("vperl", "hidden"), ("gail", "env"), ("gail", "hidden"), ("BC", "-"), ("BC+PPO", "env")
    }
    assert all(len(r.returns) == 1 and r.demo_return is not None for r in rows)
