"""`demoflow bench io` runs end to end on a tiny budget (a smoke test: the figures are not asserted)."""

from __future__ import annotations

import io

from rich.console import Console

from demoflow.bench_io import bench_io


def test_bench_io_measures_all_rows_in_one_run(tmp_path):
    out = io.StringIO()
    result = bench_io(frames=50, naive=False, workdir=tmp_path, console=Console(file=out, width=140))
    names = [row["name"] for row in result["rows"]]
    assert names[0].startswith("env") and names[1].startswith("LeRobot add_frame") and names[-1].startswith("demoflow collect")
    assert all(row["fps"] > 0 and row["frames"] == result["frames"] >= 50 for row in result["rows"])
    assert names[2].startswith("demoflow LeRobotWriter")
    assert set(result["ratios"]) == {"collect_vs_env", "collect_vs_plain_write", "writer_vs_plain_write"}
    table = out.getvalue()
    assert "frames/s" in table and "demoflow collect" in table and "Breakout-v5" in table
