"""``demoflow bench io``: collect throughput beside a plain LeRobot loop and the env's own rate.

One run measures, on the same episodes (an Atari task, random actions, env seeds 0, 1, ...):

1. **env**: the collector's env alone (learner env + record observations, no writing): the
   ceiling for collection;
2. **LeRobot add_frame (write only)**: a plain ``LeRobotDataset.create / add_frame /
   save_episode / finalize`` loop writing those same frames, as LeRobot 0.4.4 ships, and
   demoflow's ``LeRobotWriter`` (the same calls, batched image embedding) on them too;
3. **naive collect**: env and that plain loop in one thread, episode by episode;
4. **demoflow collect**: :func:`demoflow.data.collection.collect_dataset` (journal + forked
   LeRobot writer + batched image embedding), end to end, finalize included.

It is a benchmark, not a test: numbers depend on the machine and its load.
"""

from __future__ import annotations

import os
import resource
import shutil
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np


def _cpu_s() -> float:
    """CPU seconds of this process plus its finished children (the forked writer included)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _plain_lerobot_write(root: Path, episodes: list, features: dict, fps: int, task_text: str, threads: int) -> float:
    """LeRobot as shipped: one add_frame per frame, save_episode per episode, finalize. Returns seconds."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    started = time.perf_counter()
    ds = LeRobotDataset.create("demoflow/bench-plain", fps=fps, features=features, root=root, use_videos=False,
                               image_writer_threads=threads)
    for ep in episodes:
        for t in range(ep.length):
            frame = {k: (np.asarray([v[t]], dtype=features[k]["dtype"]) if tuple(features[k]["shape"]) == (1,) else v[t])
                     for k, v in ep.frames.items()}
            frame["task"] = task_text
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return time.perf_counter() - started


def bench_io(
    frames: int = 2000,
    task_name: str = "Breakout-v5",
    *,
    image_writer_threads: int = 0,
    naive: bool = True,
    workdir: Path | None = None,
    console: Any = None,
) -> dict[str, Any]:
    """Measure collect throughput (frames/s) and print a table.

    Args:
        frames: at least this many frames (whole episodes) per measurement.
        task_name: an image task (Atari) to collect from.
        image_writer_threads: LeRobot's async PNG writer threads, for both writers.
        naive: also measure env + plain LeRobot loop in one thread.
        workdir: where the throw-away datasets go (default: a temp dir, removed after).
        console: a ``rich.console.Console`` (default: stderr).

    Returns:
        ``{"frames", "episodes", "rows": [{"name", "frames", "seconds", "fps"}], "ratios": {...}}``.
    """
    import datasets
    from rich.console import Console
    from rich.table import Table

    from demoflow.data.collection import collect_dataset
    from demoflow.data.collector import Actor, RolloutSpec, collect_features, rollout
    from demoflow.experts import SCRIPTED_EXPERTS
    from demoflow.tasks import get_task

    console = console or Console(stderr=True)
    task = get_task(task_name)
    spec = RolloutSpec()
    features = collect_features(task)
    tmp = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="demoflow-bench-"))
    tmp.mkdir(parents=True, exist_ok=True)
    import lerobot.datasets.lerobot_dataset  # noqa: F401  (the ~5 s import is not part of any figure)

    datasets.disable_progress_bars()
    warnings.filterwarnings("ignore", message="Conversion of an array with ndim > 0", category=DeprecationWarning)
    warnings.filterwarnings("ignore", message="Converting input from bool", category=RuntimeWarning)
    rows = []
    try:
        # 1. the env alone
        env = task.make(learning=True)
        actor = Actor(task, SCRIPTED_EXPERTS.get("random")(task), spec)
        episodes, n = [], 0
        cpu, started = _cpu_s(), time.perf_counter()
        while n < frames:
            ep = rollout(env, task, actor, len(episodes), spec, index=len(episodes))
            episodes.append(ep)
            n += ep.length
        env_s = time.perf_counter() - started
        rows.append({"name": "env (learner env + record obs, random actions)", "frames": n, "seconds": env_s, "cpu_s": _cpu_s() - cpu})

        # 2. plain LeRobot loop writing the same frames
        cpu = _cpu_s()
        plain_s = _plain_lerobot_write(tmp / "plain", episodes, features, task.fps, task.name, image_writer_threads)
        rows.append({"name": "LeRobot add_frame loop (write only)", "frames": n, "seconds": plain_s, "cpu_s": _cpu_s() - cpu})

        # 2b. demoflow's writer alone on the same frames (batched embedding)
        from demoflow.data.lerobot_io import LeRobotWriter

        cpu, started = _cpu_s(), time.perf_counter()
        writer = LeRobotWriter(tmp / "ours", "demoflow/bench-ours", task.fps, features, task.name,
                               image_writer_threads=image_writer_threads)
        for ep in episodes:
            writer.add_episode(ep)
        writer.finalize()
        rows.append({"name": "demoflow LeRobotWriter (write only)", "frames": n, "seconds": time.perf_counter() - started,
                     "cpu_s": _cpu_s() - cpu})

        # 3. naive collect: env then add_frame, one episode after the other
        if naive:
            from lerobot.datasets.lerobot_dataset import LeRobotDataset

            cpu, started = _cpu_s(), time.perf_counter()
            ds = LeRobotDataset.create("demoflow/bench-naive", fps=task.fps, features=features, root=tmp / "naive",
                                       use_videos=False, image_writer_threads=image_writer_threads)
            env = task.make(learning=True)
            actor = Actor(task, SCRIPTED_EXPERTS.get("random")(task), spec)
            for k in range(len(episodes)):
                ep = rollout(env, task, actor, k, spec, index=k)
                for t in range(ep.length):
                    frame = {key: (np.asarray([v[t]], dtype=features[key]["dtype"]) if tuple(features[key]["shape"]) == (1,) else v[t])
                             for key, v in ep.frames.items()}
                    frame["task"] = task.name
                    ds.add_frame(frame)
                ds.save_episode()
            ds.finalize()
            rows.append({"name": "naive collect (env + add_frame, one thread)", "frames": n,
                         "seconds": time.perf_counter() - started, "cpu_s": _cpu_s() - cpu})

        # 4. demoflow collect, end to end
        expert = SCRIPTED_EXPERTS.get("random")(task)
        cpu, started = _cpu_s(), time.perf_counter()
        result = collect_dataset(
            tmp / "demoflow", task, expert, episodes=len(episodes), seed=0, spec=spec, repo_id="demoflow/bench",
            task_text=task.name, dataset_meta={"task": {"name": task.name}}, writer="process",
            image_writer_threads=image_writer_threads,
        )
        rows.append({"name": f"demoflow collect ({result.extra['writer']} writer)", "frames": result.frames,
                     "seconds": time.perf_counter() - started, "cpu_s": _cpu_s() - cpu})
    finally:
        if workdir is None:
            shutil.rmtree(tmp, ignore_errors=True)
    for row in rows:
        row["fps"] = row["frames"] / max(row["seconds"], 1e-9)
    env_fps = rows[0]["fps"]
    table = Table(title=f"collect throughput: {task.name}, {n:,} frames of 84x84x3 in {len(episodes)} episodes")
    for column in ("measurement", "frames", "seconds", "frames/s", "x env", "x plain LeRobot", "CPU ms/frame"):
        table.add_column(column, justify="left" if column == "measurement" else "right")
    plain_fps = rows[1]["fps"]
    for row in rows:
        table.add_row(row["name"], f"{row['frames']:,}", f"{row['seconds']:.2f}", f"{row['fps']:,.0f}",
                      f"{row['fps'] / env_fps:.2f}", f"{row['fps'] / plain_fps:.2f}", f"{1000 * row['cpu_s'] / row['frames']:.2f}")
    console.print(table)
    console.print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f} (other processes slow every row alike; "
                  "CPU ms/frame is the work each path does, whatever the load)")
    ratios = {
        "collect_vs_env": rows[-1]["fps"] / env_fps,
        "collect_vs_plain_write": rows[-1]["fps"] / plain_fps,
    }
    ratios["writer_vs_plain_write"] = rows[2]["fps"] / plain_fps
    if naive:
        ratios["collect_vs_naive_collect"] = rows[-1]["fps"] / rows[3]["fps"]
    return {"task": task.name, "frames": n, "episodes": len(episodes), "rows": rows, "ratios": ratios}
