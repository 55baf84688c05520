from pathlib import Path

import pytest

import tests.stage_fixtures  # noqa: F401
from demoflow.errors import ConfigError
from demoflow.pipeline.plan import plan
from demoflow.pipeline.schema import load_pipeline


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "p.yaml"
    path.write_text(text)
    return path


GOOD = """
name: t
stages:
  a:
    type: tiny-write
    params: {text: x}
    matrix: {seed: [0, 1, 2]}
  b:
    type: tiny-follow
    inputs: {source: a}
  c:
    type: tiny-follow
    inputs: {source: a}
    matrix: {seed: [1, 2, 5]}
  d:
    type: tiny-follow
    inputs: {source: a, extra: [b]}
"""


def test_matrix_expands_and_fans_out_with_seed_pairing(tmp_path, store):
    instances = plan(load_pipeline(_write(tmp_path, GOOD)), store, "p.yaml")
    keys = [i.key for i in instances]
    assert keys[:3] == ["a[seed=0]", "a[seed=1]", "a[seed=2]"]
    assert [k for k in keys if k.startswith("b")] == ["b[seed=0]", "b[seed=1]", "b[seed=2]"]
    # c's own seeds are filtered to the upstream seed they pair with; 5 has no partner
    assert [k for k in keys if k.startswith("c")] == ["c[seed=1]", "c[seed=2]"]
    d = [i for i in instances if i.stage == "d"]
    assert len(d) == 3 and all(len(i.inputs["extra"]) == 3 for i in d)  # many-slot gathers every b
    assert len({i.id for i in instances}) == len(instances)
    again = plan(load_pipeline(_write(tmp_path, GOOD)), store, "p.yaml")
    assert [i.id for i in again] == [i.id for i in instances]


def test_set_override_changes_params_and_ids(tmp_path, store):
    base = plan(load_pipeline(_write(tmp_path, GOOD)), store, "p.yaml")
    changed = plan(load_pipeline(_write(tmp_path, GOOD), ["a.text=y"]), store, "p.yaml")
    assert changed[0].params.text == "y" and changed[0].id != base[0].id


@pytest.mark.parametrize(
    "text, message, where",
    [
        ("name: t\nstages:\n  a: {type: tiny-write, parms: {}}\n", "unknown key", "stage 'a', key 'parms'"),
        ("name: t\nstages:\n  a: {type: tiny-write, params: {chunks: many}}\n", "valid integer", "stage 'a', key 'params.chunks'"),
        ("name: t\nstages:\n  a: {type: tiny-write, params: {colour: red}}\n", "unknown parameter", "key 'params.colour'"),
        ("name: t\nstages:\n  a: {type: nope}\n", "unknown stage type 'nope'", "stage 'a', key 'type'"),
        (
            "name: t\nstages:\n  a: {type: tiny-follow, inputs: {source: b}}\n  b: {type: tiny-follow, inputs: {source: a}}\n",
            "cycle",
            "stages a, b",
        ),
        ("name: t\nstages:\n  a: {type: tiny-follow, inputs: {source: ghost}}\n", "missing input 'ghost'", "key 'inputs.source'"),
        ("name: t\nstages:\n  a: {type: tiny-follow}\n", "missing input 'source'", "stage 'a'"),
        ("name: t\nstages:\n  a: {type: tiny-write, inputs: {bogus: x}}\n", "has no input 'bogus'", "key 'inputs.bogus'"),
        ("name: t\nstages: [1, 2\n", "invalid YAML", "p.yaml:"),
        ("stages: {}\n", "missing key", "key 'name'"),
    ],
)
def test_every_config_error_names_file_stage_and_key(tmp_path, store, text, message, where):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        plan(load_pipeline(path), store, str(path))
    line = info.value.line()
    assert message in line and where in line and str(path) in line
    assert "\n" not in line
