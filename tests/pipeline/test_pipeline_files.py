"""Every shipped pipeline file validates and plans (stage types, params, inputs, matrix)."""

from pathlib import Path

import pytest

from demoflow.pipeline.plan import plan
from demoflow.pipeline.schema import load_pipeline

PIPELINES = sorted((Path(__file__).resolve().parents[2] / "pipelines").glob("*.yaml"))


def test_the_shipped_pipelines_are_found():
    assert {p.stem for p in PIPELINES} >= {"quickstart", "inverted-pendulums", "vperl-epochs", "atari-one-life"}


@pytest.mark.parametrize("path", PIPELINES, ids=lambda p: p.stem)
def test_pipeline_file_plans(path, store):
    spec = load_pipeline(path)
    instances = plan(spec, store, str(path))
    assert {i.stage for i in instances} == set(spec.stages)
    assert len({i.id for i in instances}) == len(instances)


def test_vperl_epochs_shares_expert_and_demo_with_the_main_study(store):
    root = PIPELINES[0].parent
    main = {i.stage: i.id for i in plan(load_pipeline(root / "inverted-pendulums.yaml"), store, "ip")
            if i.coords.get("task", "InvertedPendulum-v5") == "InvertedPendulum-v5"}
    ablation = {i.stage: i.id for i in plan(load_pipeline(root / "vperl-epochs.yaml"), store, "ve")}
    assert all(ablation[s] == main[s] for s in ("expert", "demo_raw", "demo"))
