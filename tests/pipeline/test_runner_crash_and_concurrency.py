"""Atomic writes under SIGKILL and two concurrent runs on one store (real subprocesses)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import tests.stage_fixtures  # noqa: F401
from demoflow.store import Store

ROOT = Path(__file__).resolve().parents[2]
CLI = "import tests.stage_fixtures; from demoflow.cli import main; main()"


def _cli(args: list[str], env: dict, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", CLI, *args], cwd=ROOT, env=env, **kwargs)


def _env(home: Path, datasets: Path) -> dict:
    # plain tracebacks (not typer's boxed ones) so a failure here is readable in CI's log
    return {**os.environ, "DEMOFLOW_HOME": str(home), "DEMOFLOW_DATASETS": str(datasets), "_TYPER_STANDARD_TRACEBACK": "1"}


def test_sigkill_mid_write_leaves_no_artefact_and_next_run_succeeds(store_dirs):
    home, datasets = store_dirs
    args = ["tiny-write", "--text", "slow", "--chunks", "40", "--delay-s", "0.05"]
    proc = _cli(args, _env(home, datasets), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    tmp_root = home / "tmp"
    deadline = time.time() + 60
    while time.time() < deadline:
        parts = list(tmp_root.glob("*/part-*.txt")) if tmp_root.exists() else []
        if len(parts) >= 3:
            break
        time.sleep(0.02)
    assert len(parts) >= 3, "the stage never started writing"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    store = Store(home, datasets)
    assert store.all() == []
    assert list((home / "artefacts").rglob("manifest.json")) == []
    assert store.reindex() == 0
    rerun = _cli(args, _env(home, datasets), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    stdout, _ = rerun.communicate(timeout=120)
    assert rerun.returncode == 0
    artefact_id = stdout.decode().split()[-1]
    artefact = Store(home, datasets).resolve(artefact_id)
    assert len(list(artefact.path.glob("part-*.txt"))) == 40
    assert not any(tmp_root.iterdir())


PIPELINE = """
name: concurrent
stages:
  a:
    type: tiny-write
    params: {chunks: 10, delay_s: 0.05}
    matrix: {seed: [0, 1]}
  b:
    type: tiny-follow
    inputs: {source: a}
    params: {chunks: 5, delay_s: 0.02}
"""


def test_two_concurrent_runs_on_one_store(store_dirs, tmp_path):
    home, datasets = store_dirs
    path = tmp_path / "concurrent.yaml"
    path.write_text(PIPELINE)
    procs = [_cli(["run", str(path)], _env(home, datasets), stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(2)]
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], "\n\n".join(r[1].decode()[-6000:] for r in results)
    store = Store(home, datasets)
    artefacts = store.all()
    assert len(artefacts) == 4
    assert len(list((home / "artefacts").rglob("manifest.json"))) == 4
    for artefact in artefacts:
        files = {f.path for f in artefact.manifest.files}
        on_disk = {f.relative_to(artefact.path).as_posix() for f in artefact.path.rglob("*") if f.is_file()}
        assert files == on_disk - {"manifest.json"}
        assert json.loads((artefact.path / "manifest.json").read_text())["id"] == artefact.id
    # every instance was reported by both runs, and each artefact was written exactly once
    stderr = b"".join(r[1] for r in results).decode()
    assert stderr.count("-> ") >= 8
    assert stderr.count("   ran ") == 4
