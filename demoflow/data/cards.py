"""Dataset cards: ``README.md`` in every dataset root, rendered from the templates in ``cards/``.

The body comes from ``cards/dataset_card.md.j2`` (Jinja) filled with the dataset's own metadata
(LeRobot ``info.json`` + demoflow's ``meta/demoflow/*.json``) and the task's card paragraph; it
is handed to LeRobot's ``create_lerobot_dataset_card``, which adds the Hub front matter (tags,
license, ``data_files``), the ``meta/info.json`` structure and the BibTeX block of the studies
(``cards/studies.yaml``). Cards are derived data: :func:`write_card` can always rebuild one from
the dataset alone, and :func:`card_summary` prints the few lines the CLI shows.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from demoflow.data.layout import CARD_NAME, DONE, LIVES, RENDER, REWARD, SUCCESS
from demoflow.data.lerobot_io import DatasetHandle, open_dataset, return_stats
from demoflow.errors import DataError

CARDS_DIR = Path(__file__).resolve().parents[2] / "cards"
TEMPLATE = "dataset_card.md.j2"
STUDIES = "studies.yaml"
LICENSE = "apache-2.0"
MAX_EPISODE_ROWS = 20

_MEANINGS = {
    "observation.state": "state vector the policy observed at step t (float32)",
    "observation.image": "RGB frame at step t after the task's preprocessing (learners rebuild their input from it)",
    RENDER: "rendered camera frame at step t (video)",
    "action": "action taken at step t (as executed, after any collect noise)",
    REWARD: "true task reward r_t received after the action",
    DONE: "the episode ended after this step (terminated or truncated)",
    SUCCESS: "the task reported success at this step",
    LIVES: "lives left at step t (Atari); one-life demos end where it first drops",
}


def _cards_dir() -> Path:
    if not (CARDS_DIR / TEMPLATE).is_file():
        raise DataError("dataset card templates not found", str(CARDS_DIR), "run demoflow from its source checkout (cards/ holds the templates)")
    return CARDS_DIR


def load_studies() -> dict[str, dict[str, Any]]:
    import yaml

    return yaml.safe_load((_cards_dir() / STUDIES).read_text())


def studies_for(task_name: str, family: str) -> list[dict[str, Any]]:
    """The studies (id, title, short, bibtex) that use a task."""
    found = []
    for study_id, study in load_studies().items():
        words = study.get("match") or []
        if (
            task_name in (study.get("tasks") or [])
            or family in (study.get("families") or [])
            or any(w in task_name.lower() for w in words)
        ):
            found.append({"id": study_id, **study})
    return found


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float) and not math.isfinite(value):
        return "-"
    if isinstance(value, (int, np.integer)):
        return f"{int(value):,}"
    return f"{float(value):,.2f}"


def _params_text(params: dict[str, Any]) -> str:
    shown = {k: v for k, v in (params or {}).items() if v not in (None, [], {}, "")}
    return ", ".join(f"{k}={v}" for k, v in shown.items()).replace("|", "/") or "-"


def _ended(record: dict[str, Any]) -> str:
    if record.get("cut"):
        return f"cut ({record['cut']})"
    if record.get("terminated"):
        return "terminated"
    if record.get("truncated"):
        return "time limit"
    return "-"


def card_context(handle: DatasetHandle) -> dict[str, Any]:
    """Everything the template uses, from the dataset's own files."""
    meta = handle.meta
    task = dict(meta.get("task") or {})
    task.setdefault("name", handle.task_name or "unknown")
    task.setdefault("env_id", task["name"])
    task.setdefault("family", "unknown")
    task.setdefault("modality", "state" if "observation.state" in handle.features else "image")
    task.setdefault("card", "")
    returns = return_stats(handle.returns())
    lengths = handle.lengths()
    records = handle.episodes
    successes = [r["success"] for r in records if r.get("success") is not None]
    episodes = []
    for r in records[:MAX_EPISODE_ROWS]:
        source = r.get("source") or {}
        src = f"{source.get('episode')} [{source.get('start', 0)}, {source.get('stop')})" if source else "-"
        episodes.append({**r, "seed": r.get("seed"), "return": r.get("return"), "ended": _ended(r), "source_text": src})
    lineage = [
        {**step, "params_text": _params_text(step.get("params") or {}), "episodes": _fmt(step.get("episodes")), "frames": _fmt(step.get("frames"))}
        for step in meta.get("lineage") or []
    ]
    dropped = [d for step in meta.get("lineage") or [] for d in step.get("dropped") or []]
    features = [
        {"key": k, "dtype": ft["dtype"], "shape": tuple(ft["shape"]), "meaning": _MEANINGS.get(k, "")}
        for k, ft in handle.features.items()
    ]
    return {
        "task": task,
        "stage": meta.get("stage", "collect"),
        "artefact_id": meta.get("artefact_id", "-"),
        "repo_id": handle.repo_id,
        "dirname": handle.repo_id.split("/")[-1],  # the committed name (cards are written in a temp dir)
        "n_episodes": handle.total_episodes,
        "n_frames": handle.total_frames,
        "fps": handle.fps,
        "returns": {k.removeprefix("return_"): v for k, v in returns.items()},
        "lengths": {
            "mean": float(lengths.mean()) if lengths.size else float("nan"),
            "min": int(lengths.min()) if lengths.size else 0,
            "max": int(lengths.max()) if lengths.size else 0,
        },
        "success_rate": float(np.mean(successes)) if successes else None,
        "license": meta.get("license", LICENSE),
        "expert": meta.get("expert"),
        "collect": meta.get("collect"),
        "lineage": lineage,
        "dropped": dropped,
        "episodes": episodes,
        "more_episodes": max(0, len(records) - MAX_EPISODE_ROWS),
        "has_source": any(r.get("source") for r in records),
        "features": features,
        "studies": studies_for(task["name"], task["family"]),
        "fmt": _fmt,
    }


def render_card_body(handle: DatasetHandle) -> str:
    """The Markdown body of the card (without LeRobot's front matter)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(_cards_dir())),
        undefined=jinja2.StrictUndefined,
        autoescape=False,
        keep_trailing_newline=True,
        trim_blocks=False,
    )
    return env.get_template(TEMPLATE).render(**card_context(handle))


def write_card(path: Path | str) -> Path:
    """Render the card of the dataset at ``path`` with LeRobot's card helper into ``README.md``."""
    from lerobot.datasets.utils import create_lerobot_dataset_card

    handle = open_dataset(path)
    context = card_context(handle)
    tags = ["demoflow", context["task"]["family"], context["task"]["name"], *[f"study-{s['id']}" for s in context["studies"]]]
    bibtex = "\n".join(s["bibtex"].strip() for s in context["studies"]) or None
    card = create_lerobot_dataset_card(
        tags=tags,
        dataset_info=handle.info,
        license=context["license"],
        dataset_description=render_card_body(handle),
        url="not published (a local demoflow dataset; see Lineage)",
        paper="; ".join(s["title"] for s in context["studies"]) or None,
        citation_bibtex=bibtex,
    )
    target = handle.root / CARD_NAME
    card.save(str(target))
    return target


def card_summary(path: Path | str) -> str:
    """A few plain lines about a dataset, for the CLI (``demoflow collect`` / ``clean`` / ``view``)."""
    handle = open_dataset(path)
    ctx = card_context(handle)
    r = ctx["returns"]
    lines = [
        f"dataset {ctx['repo_id']}  ({handle.root})",
        f"  task {ctx['task']['name']} ({ctx['task']['env_id']}), {ctx['n_episodes']} episodes, {ctx['n_frames']:,} frames at {ctx['fps']} fps",
        f"  return {_fmt(r['mean'])} ± {_fmt(r['std'])} (min {_fmt(r['min'])}, max {_fmt(r['max'])})"
        + (f", success {100 * ctx['success_rate']:.0f} %" if ctx["success_rate"] is not None else ""),
    ]
    if ctx["expert"]:
        e = ctx["expert"]
        lines.append(f"  expert {e.get('artefact')} ({e.get('algo')}{', ' + e['scripted'] if e.get('scripted') else ''}), eval return {_fmt(e.get('eval_return_mean'))}")
    if ctx["lineage"]:
        lines.append("  lineage " + " -> ".join(f"{s['stage']}:{s['artefact']}" for s in ctx["lineage"]))
    if ctx["dropped"]:
        reasons: dict[str, int] = {}
        for d in ctx["dropped"]:
            kind = d["reason"].split(" (")[0].split(":")[0]  # the rule, without per-episode detail
            reasons[kind] = reasons.get(kind, 0) + 1
        lines.append("  dropped " + ", ".join(f"{n} {why}" for why, n in sorted(reasons.items())))
    return "\n".join(lines)
