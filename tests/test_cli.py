"""End-to-end CLI behaviour on the tiny test stages: caching, flags, store commands, error lines."""

from pathlib import Path

import pytest

import tests.stage_fixtures  # noqa: F401
from demoflow.cli import main

PIPELINE = """
name: clitest
stages:
  a:
    type: tiny-write
    params: {text: x}
    matrix: {seed: [0, 1]}
  b:
    type: tiny-follow
    inputs: {source: a}
"""


def cli(capsys, *args: str) -> tuple[int, str, str]:
    try:
        main(list(args))
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def pipeline(tmp_path: Path, store_dirs) -> Path:
    path = tmp_path / "clitest.yaml"
    path.write_text(PIPELINE)
    return path


def test_version_lists_libraries(capsys):
    code, out, _ = cli(capsys, "--version")
    assert code == 0
    for name in ("demoflow 0.1.0", "torch", "lerobot", "gymnasium", "stable-baselines3"):
        assert name in out


def test_second_run_is_all_cached_and_force_reruns(capsys, pipeline):
    code, out, err = cli(capsys, "run", str(pipeline))
    assert code == 0 and err.count("   ran ") == 4
    code, out, err = cli(capsys, "run", str(pipeline))
    assert code == 0 and err.count("cached ") == 4 and "   ran " not in err
    code, out, err = cli(capsys, "run", str(pipeline), "--only", "b", "--force")
    assert code == 0 and err.count("   ran ") == 2 and err.count("cached ") == 2


def test_dry_run_set_and_only(capsys, pipeline):
    code, out, _ = cli(capsys, "run", str(pipeline), "--dry-run")
    assert code == 0 and out.count("run") >= 4 and "cached" not in out
    code, _, err = cli(capsys, "run", str(pipeline), "--only", "b")
    assert code == 2 and "inputs of 'b' are not in the store" in err
    cli(capsys, "run", str(pipeline))
    code, out, _ = cli(capsys, "run", str(pipeline), "--set", "b.text=changed", "--dry-run")
    assert code == 0 and out.count("cached") == 2 and out.count(" run ") == 2


def test_single_stage_command_prints_id_and_caches(capsys, store_dirs):
    code, out, _ = cli(capsys, "tiny-write", "--text", "solo", "--seed", "3")
    assert code == 0
    artefact_id = out.strip().splitlines()[-1]
    code, out2, err = cli(capsys, "tiny-write", "--text", "solo", "--seed", "3")
    assert out2.strip().splitlines()[-1] == artefact_id and "cached" in err
    code, out, _ = cli(capsys, "tiny-follow", "--source", artefact_id[:8])
    assert code == 0
    child = out.strip().splitlines()[-1]
    code, out, _ = cli(capsys, "lineage", child)
    assert artefact_id in out
    code, out, _ = cli(capsys, "show", child)
    assert f'"parents": [\n    "{artefact_id}"' in out or artefact_id in out
    code, out, _ = cli(capsys, "ls", "--kind", "report")
    assert artefact_id in out and child in out


def test_gc_deletes_only_unreferenced_after_listing(capsys, pipeline):
    cli(capsys, "run", str(pipeline))
    code, out, _ = cli(capsys, "tiny-write", "--text", "orphan")
    orphan = out.strip().splitlines()[-1]
    code, out, _ = cli(capsys, "gc", "--yes")
    assert code == 0 and orphan in out and "deleted 1 artefacts" in out
    code, out, _ = cli(capsys, "ls")
    assert orphan not in out and out.count("report") == 4


def test_reindex_rebuilds_from_manifests(capsys, pipeline, store_dirs):
    cli(capsys, "run", str(pipeline))
    home, _ = store_dirs
    for suffix in ("", "-wal", "-shm"):
        Path(str(home / "index.sqlite") + suffix).unlink(missing_ok=True)
    code, out, _ = cli(capsys, "store", "reindex")
    assert code == 0 and "indexed 4 artefacts" in out


@pytest.mark.parametrize(
    "args, expected",
    [
        (["run", "missing.yaml"], "error: pipeline file not found (missing.yaml)"),
        (["show", "deadbeefdead"], "error: no artefact 'deadbeefdead'"),
        (["tiny-write", "--chunks", "0"], "error: Input should be greater than or equal to 1 (demoflow tiny-write, key 'params.chunks')"),
        (["tiny-write", "--colour", "red"], "No such option"),
        (["tiny-follow"], "error: missing input 'source'"),
        (["tiny-follow", "--source", "nothing-here"], "error: missing input 'nothing-here'"),
        (["run", "PIPE", "--only", "zzz"], "error: --only names unknown stage 'zzz'"),
        (["run", "PIPE", "--executor", "slurm"], "error: unknown executor 'slurm'"),
        (["run", "PIPE", "--set", "nokey"], "error: bad --set 'nokey'"),
    ],
)
def test_error_paths_print_one_line_and_exit_2(capsys, pipeline, args, expected):
    args = [str(pipeline) if a == "PIPE" else a for a in args]
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert expected in err
    assert "Traceback" not in err


def test_debug_shows_the_traceback(capsys, store_dirs):
    with pytest.raises(Exception) as info:
        main(["--debug", "show", "deadbeefdead"])
    assert "no artefact" in str(info.value)


def test_stage_help_shows_parameter_types(capsys):
    code, out, _ = cli(capsys, "tiny-follow", "--help")
    assert code == 0
    assert "--chunks" in out and "INT" in out and "--source" in out and "ID" in out


def test_results_table_of_a_pipeline_without_evaluations(capsys, pipeline):
    cli(capsys, "run", str(pipeline))
    code, out, err = cli(capsys, "results", str(pipeline))
    assert code == 0
    assert out.startswith("| task | method |") and "0 of 0 evaluations" in err
