"""The Ray executor runs the same plan as the in-process one and gives the same artefacts."""

import pytest

import tests.stage_fixtures  # noqa: F401
from demoflow.pipeline.executors import InProcessExecutor, RayExecutor, waves
from demoflow.pipeline.plan import plan
from demoflow.pipeline.schema import load_pipeline
from demoflow.store import Store

PIPELINE = """
name: ray
stages:
  a: {type: tiny-write, matrix: {seed: [0, 1]}}
  b: {type: tiny-follow, inputs: {source: a}}
"""


def test_waves_group_independent_instances(tmp_path, store):
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE)
    grouped = waves(plan(load_pipeline(path), store, str(path)))
    assert [[i.key for i in w] for w in grouped] == [["a[seed=0]", "a[seed=1]"], ["b[seed=0]", "b[seed=1]"]]


def test_ray_executor_matches_in_process(tmp_path, store_dirs, monkeypatch):
    ray = pytest.importorskip("ray")
    monkeypatch.setenv("DEMOFLOW_STAGE_MODULES", "tests.stage_fixtures")
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE)
    home, datasets = store_dirs
    store = Store(home, datasets)
    instances = plan(load_pipeline(path), store, str(path))
    seen = []
    try:
        RayExecutor(num_cpus=2).run(instances, store, set(), lambda inst, outcome: seen.append((inst.id, outcome)))
    finally:
        ray.shutdown()
    assert [i for i, _ in seen] == [inst.id for inst in instances]
    assert all(not outcome.cached and outcome.artefact.id == i for i, outcome in seen)
    cached = []
    InProcessExecutor().run(instances, Store(home, datasets), set(), lambda inst, outcome: cached.append(outcome.cached))
    assert cached == [True] * 4


def test_work_item_refuses_an_id_the_plan_did_not_expect(tmp_path, store_dirs):
    from dataclasses import replace

    from demoflow.errors import StoreError
    from demoflow.pipeline.executors import execute_work_item, to_work_item

    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE)
    home, datasets = store_dirs
    store = Store(home, datasets)
    first = plan(load_pipeline(path), store, str(path))[0]
    item = to_work_item(first, store, force=False)
    assert execute_work_item(item) == (first.id, False)
    with pytest.raises(StoreError, match="the plan expected"):
        execute_work_item(replace(item, expected_id="0" * 16))
