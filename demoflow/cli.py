"""The ``demoflow`` command line: pipelines, single stages, the store, views and benchmarks.

Every :class:`~demoflow.errors.DemoflowError` becomes one line, ``error: <what> (<where>): <fix>``,
and exit code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import json
import os
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console
from rich.table import Column, Table
from rich.tree import Tree

from demoflow import __version__
from demoflow.errors import DemoflowError

os.environ.setdefault("HF_HUB_OFFLINE", "1")  # never reach a hub at run time

out = Console()
err = Console(stderr=True)
app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__.splitlines()[0])
store_app = typer.Typer(no_args_is_help=True, help="Maintain the artefact store.")
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks, reported as ratios against the plain libraries.")
app.add_typer(store_app, name="store")
app.add_typer(bench_app, name="bench")
_debug = False


def _id_column(title: str = "artefact id") -> Column:
    """Ids are copied from tables into the next command: never truncate or wrap them."""
    return Column(title, no_wrap=True, min_width=16)



def _versions() -> str:
    names = ("torch", "lerobot", "gymnasium", "stable-baselines3")
    found = []
    for name in names:
        try:
            found.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name} (not installed)")
    return f"demoflow {__version__} (" + ", ".join(found) + ")"


def _version_callback(value: bool) -> None:
    if value:
        print(_versions())
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version_callback, is_eager=True, help="Print versions."),
    debug: bool = typer.Option(False, "--debug", help="Show tracebacks instead of one-line errors."),
) -> None:
    global _debug
    _debug = debug


def _store():
    from demoflow.store import Store

    return Store()


# --------------------------------------------------------------------------- pipelines
@app.command()
def run(
    pipeline: Path = typer.Argument(..., help="Pipeline YAML file."),
    only: Optional[str] = typer.Option(None, help="Run only this stage (its inputs must be cached)."),
    force: bool = typer.Option(False, help="Re-run the selected stages even when cached."),
    set_: list[str] = typer.Option([], "--set", help="Override a parameter: stage.key=value (repeatable)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Show the instances and their ids; run nothing."),
    executor: str = typer.Option("local", help="local (in-process) or ray."),
) -> None:
    """Run a pipeline: every stage instance whose artefact is not cached."""
    from demoflow.errors import ConfigError
    from demoflow.pipeline.executors import EXECUTORS
    from demoflow.pipeline.plan import plan
    from demoflow.pipeline.schema import load_pipeline

    started = time.perf_counter()
    spec = load_pipeline(pipeline, set_)
    store = _store()
    instances = plan(spec, store, str(pipeline))
    if only is not None:
        if only not in spec.stages:
            raise ConfigError(f"--only names unknown stage {only!r}", str(pipeline), f"stages are: {', '.join(spec.stages)}")
        needed = _ancestor_ids([i for i in instances if i.stage == only])
        missing = [i.key for i in instances if i.id in needed and store.get(i.id) is None]
        if missing:
            raise ConfigError(f"inputs of {only!r} are not in the store", ", ".join(missing), "run the pipeline without --only first")
        instances = [i for i in instances if i.stage == only or i.id in needed]
    selected = instances
    if dry_run:
        table = Table("stage instance", "type", _id_column(), "status")
        for inst in selected:
            cached = store.get(inst.id) is not None
            runs = (only is None or inst.stage == only) and (force or not cached)
            table.add_row(inst.key, inst.spec.name, inst.id, "run" if runs else "cached")
        out.print(table)
        return
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r}", "--executor", f"choose one of: {', '.join(EXECUTORS)}")
    forced = {i.id for i in selected if force and (only is None or i.stage == only)}
    results: list[tuple[Any, Any]] = []

    def report(inst: Any, outcome: Any) -> None:
        results.append((inst, outcome))
        status = "cached" if outcome.cached else "ran"
        err.print(f"[cyan]{status:>6}[/] {inst.key} -> {outcome.artefact.id}", highlight=False)

    EXECUTORS[executor]().run(selected, store, forced, report)
    store.record_pipeline(spec.name, [o.artefact.id for _, o in results])
    table = Table("stage instance", "kind", _id_column(), "status", title=f"pipeline {spec.name}")
    for inst, outcome in results:
        table.add_row(inst.key, outcome.artefact.kind, outcome.artefact.id, "cached" if outcome.cached else "ran")
    out.print(table)
    _print_leaf_datasets(results)
    out.print(f"store: {store.home}\ndatasets: {store.datasets_root}\nfinished in {time.perf_counter() - started:.1f} s")


def _ancestor_ids(targets: list) -> set[str]:
    """Ids of every upstream instance the ``targets`` depend on (not the targets themselves)."""
    from demoflow.pipeline.plan import Instance

    def upstream(inst: Any) -> list:
        return [ref for refs in inst.inputs.values() for ref in refs if isinstance(ref, Instance)]

    seen: set[str] = set()
    stack = [ref for target in targets for ref in upstream(target)]
    while stack:
        current = stack.pop()
        if current.id not in seen:
            seen.add(current.id)
            stack.extend(upstream(current))
    return seen


def _print_leaf_datasets(results: list) -> None:
    parents = {p for _, o in results for p in o.artefact.manifest.parents}
    for _, outcome in results:
        artefact = outcome.artefact
        if artefact.kind == "dataset" and artefact.id not in parents:
            try:
                from demoflow.data.cards import card_summary
            except ImportError:
                out.print(f"dataset {artefact.id}: {artefact.path}")
                continue
            out.print(card_summary(artefact.path))
            out.print(f"dataset path: {artefact.path}")


# --------------------------------------------------------------------------- the store
@app.command("ls")
def list_artefacts(
    kind: Optional[str] = typer.Option(None, help="Only this kind (expert, dataset, ...)."),
    tag: Optional[str] = typer.Option(None, help="Only artefacts with this tag."),
) -> None:
    """List artefacts from the index."""
    store = _store()
    table = Table(_id_column(), "kind", "stage", "created", "metrics")
    for row in store.index.rows(kind, tag):
        data = row.as_dict()
        metrics = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in list(data["metrics"].items())[:4])
        table.add_row(data["id"], data["kind"], data["stage"], data["created_at"], metrics)
    out.print(table)


@app.command()
def show(ref: str = typer.Argument(..., help="Artefact id, prefix, tag or directory.")) -> None:
    """Print an artefact's manifest."""
    artefact = _store().resolve(ref)
    out.print_json(artefact.manifest.model_dump_json())
    out.print(f"path: {artefact.path}")


@app.command()
def lineage(ref: str = typer.Argument(..., help="Artefact id, prefix, tag or directory.")) -> None:
    """Show the tree of artefacts an artefact was made from."""
    store = _store()
    artefact = store.resolve(ref)

    def add(node: Tree, artefact_id: str, depth: int) -> None:
        found = store.get(artefact_id)
        label = f"{artefact_id} [dim]{found.kind}/{found.manifest.stage}[/]" if found else f"{artefact_id} [red](missing)[/]"
        child = node.add(label)
        if found and depth < 50:
            for parent in found.manifest.parents:
                add(child, parent, depth + 1)

    root = Tree(f"[bold]{artefact.id}[/] {artefact.kind}/{artefact.manifest.stage}")
    for parent in artefact.manifest.parents:
        add(root, parent, 1)
    out.print(root)


@app.command()
def tag(ref: str, name: str) -> None:
    """Tag an artefact (tagged artefacts and their ancestors survive gc)."""
    store = _store()
    artefact = store.resolve(ref)
    store.tag(name, artefact.id)
    out.print(f"{name} -> {artefact.id}")


@app.command()
def gc(yes: bool = typer.Option(False, "--yes", "-y", help="Delete without asking.")) -> None:
    """Remove artefacts that no pipeline record or tag refers to (after showing them)."""
    store = _store()
    with store.lock("store"):
        doomed = store.garbage()
        removed_tmp = store.clean_tmp()
        if not doomed:
            out.print(f"nothing to delete ({len(removed_tmp)} stale temporary directories removed)")
            return
        for artefact in doomed:
            out.print(f"  {artefact.id}  {artefact.kind:<12} {artefact.path}")
        if not yes and not typer.confirm(f"delete these {len(doomed)} artefacts?", default=False):
            out.print("kept everything")
            return
        for artefact in doomed:
            store.delete(artefact)
    out.print(f"deleted {len(doomed)} artefacts")


@store_app.command("reindex")
def reindex() -> None:
    """Rebuild the SQLite index from the manifests on disk."""
    count = _store().reindex()
    out.print(f"indexed {count} artefacts")


@app.command()
def results(
    pipeline: Path = typer.Argument(..., help="Pipeline YAML file whose evaluations to tabulate."),
    set_: list[str] = typer.Option([], "--set", help="The same overrides the run used: stage.key=value."),
) -> None:
    """Print a Markdown results table of a pipeline's evaluations (mean ± std over training seeds).

    The pipeline is planned again (nothing runs), so the table covers every evaluation instance
    already in the store, also while a long run is still going.
    """
    from demoflow.eval.results import collect_rows, markdown_table
    from demoflow.pipeline.plan import plan
    from demoflow.pipeline.schema import load_pipeline

    store = _store()
    instances = plan(load_pipeline(pipeline, set_), store, str(pipeline))
    done = [i.id for i in instances if i.spec.kind == "evaluation" and store.get(i.id) is not None]
    total = sum(i.spec.kind == "evaluation" for i in instances)
    print(markdown_table(collect_rows(store, done)))
    err.print(f"{len(done)} of {total} evaluations are in the store")


@app.command("probe-reward")
def probe_reward_command(
    reward_model: list[str] = typer.Argument(..., help="reward_model artefact ids (each probed on its own dataset)."),
    random_steps: int = typer.Option(2000, help="Random-policy transitions to score."),
    seed: int = typer.Option(123, help="Env and action-sampling seed."),
) -> None:
    """Learned reward on the demo's transitions vs on random-policy ones (does it separate them?)."""
    from demoflow.eval.reward_probe import probe_reward
    from demoflow.tasks import get_task

    store = _store()
    table = Table(_id_column("reward model"), "learner", "task", "on demo (mean ± std)", f"random policy, {random_steps} steps")
    for ref in reward_model:
        model = store.resolve(ref)
        dataset = store.resolve(model.manifest.inputs["dataset"][0])
        task = get_task(str(model.manifest.metrics.get("task") or model.manifest.params.get("task")))
        probe = probe_reward(model.path, dataset.path, task, random_steps, seed)
        table.add_row(model.id, probe.learner, task.name, f"{probe.demo_mean:+.4f} ± {probe.demo_std:.4f}",
                      f"{probe.random_mean:+.4f} ± {probe.random_std:.4f}")
    out.print(table)


# --------------------------------------------------------------------------- views and benchmarks
@app.command()
def view(
    dataset: str = typer.Argument(..., help="Dataset artefact id, tag or directory."),
    episode: int = typer.Option(0, help="Episode index to show."),
    save: Optional[Path] = typer.Option(None, help="Write an .rrd file instead of opening a viewer."),
    reward_model: Optional[str] = typer.Option(
        None, help="Also show this reward model's reward (and value) maps beside each frame."
    ),
) -> None:
    """Log one episode of a dataset to Rerun (frames beside state, action, reward and done)."""
    store = _store()
    artefact = store.resolve(dataset)
    if reward_model is not None:
        from demoflow.viz.reward_maps import view_reward_maps

        written = view_reward_maps(artefact.path, store.resolve(reward_model).path, episode=episode, save=save)
    else:
        from demoflow.viz.rerun_episode import view_episode

        written = view_episode(artefact.path, episode=episode, save=save)
    if written is not None:
        out.print(f"wrote {written} (inspect with: .venv/bin/rerun rrd stats {written})")


@bench_app.command("io")
def bench_io_command(
    frames: int = typer.Option(2000, help="Frames to collect and write."),
    task: str = typer.Option("Breakout-v5", help="Task whose frames are written (Atari-shaped by default)."),
    image_writer_threads: int = typer.Option(0, help="LeRobot image-writer threads for the plain loop."),
    naive: bool = typer.Option(True, help="Also time a naive collect loop (env + add_frame in one thread)."),
) -> None:
    """Collect throughput (frames/s) beside a plain LeRobot add_frame loop and the env's own step rate."""
    from demoflow.bench_io import bench_io

    bench_io(frames=frames, task_name=task, image_writer_threads=image_writer_threads, naive=naive, console=out)


@bench_app.command("finetune")
def bench_finetune_command(
    task: str = typer.Option("InvertedPendulum-v5", help="Task to train on."),
    steps: int = typer.Option(20_480, help="PPO env steps per run."),
    learner: str = typer.Option("vperl", help="Reward learner fitted on a quick demo for the learned-reward run."),
    reward_model: Optional[str] = typer.Option(None, help="Use this reward_model artefact instead of fitting one."),
    n_envs: Optional[int] = typer.Option(None, help="Parallel envs (default: the PPO profile's)."),
    seed: int = typer.Option(0, help="Seed shared by both runs."),
) -> None:
    """PPO env-steps/s on a learned reward beside PPO on the true reward, same env and settings, one run."""
    from demoflow.bench_finetune import bench_finetune

    model_dir = str(_store().resolve(reward_model).path) if reward_model else None
    bench_finetune(task=task, steps=steps, learner=learner, reward_model=model_dir, n_envs=n_envs, seed=seed)


# --------------------------------------------------------------------------- single stages
def _is_text_field(annotation: Any) -> bool:
    """True when a CLI value for this field should stay a string (not be parsed as YAML)."""
    import typing

    args = typing.get_args(annotation)
    if annotation is str:
        return True
    if typing.get_origin(annotation) is typing.Literal:
        return all(isinstance(a, str) for a in args)
    if args and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return len(rest) == 1 and _is_text_field(rest[0])
    return False


def _metavar(annotation: Any) -> str:
    """A readable placeholder for a parameter's type in ``--help`` (``INT``, ``[ppo|sac]``, ...)."""
    import typing

    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) is typing.Literal:
        return "[" + "|".join(map(str, args)) + "]"
    if args and typing.get_origin(annotation) in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return _metavar(args[0]) if len(args) == 1 else "VALUE"
    names = {int: "INT", float: "FLOAT", bool: "BOOL", str: "TEXT", dict: "YAML-MAP", list: "YAML-LIST"}
    return names.get(typing.get_origin(annotation) or annotation, "VALUE")


def _stage_command(spec: Any) -> None:
    """Register ``demoflow <stage>``: one option per parameter and per input slot.

    Typer reads the generated ``__signature__``, so the options and ``--help`` come from the
    stage's pydantic model (field descriptions become help text).
    """
    import inspect

    import yaml

    parameters = []
    if spec.cli_argument:
        parameters.append(
            inspect.Parameter(
                spec.cli_argument,
                inspect.Parameter.POSITIONAL_OR_KEYWORD,
                default=typer.Argument(None, help=spec.params.model_fields[spec.cli_argument].description or ""),
                annotation=Optional[str],
            )
        )
    for name, field in spec.params.model_fields.items():
        if name != spec.cli_argument:
            option = typer.Option(
                None, f"--{name.replace('_', '-')}", help=field.description or "", metavar=_metavar(field.annotation)
            )
            parameters.append(inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=option, annotation=Optional[str]))
    for slot, rule in spec.inputs.items():
        option = typer.Option([], f"--{slot.replace('_', '-')}", help=f"{rule.kind} artefact id, tag or path", metavar="ID")
        parameters.append(inspect.Parameter(f"in_{slot}", inspect.Parameter.KEYWORD_ONLY, default=option, annotation=list[str]))
    force_option = typer.Option(False, "--force", help="Re-run even when cached.")
    parameters.append(inspect.Parameter("force", inspect.Parameter.KEYWORD_ONLY, default=force_option, annotation=bool))

    def command(**values: Any) -> None:
        from demoflow.pipeline.plan import _external, _validate_params
        from demoflow.pipeline.runner import run_instance

        store = _store()
        force = values.pop("force")
        inputs = {slot: [_external(store, ref, f"--{slot}") for ref in values.pop(f"in_{slot}")] for slot in spec.inputs}
        raw = {}
        for name, value in values.items():
            if value is not None:
                annotation = spec.params.model_fields[name].annotation
                raw[name] = value if _is_text_field(annotation) else yaml.safe_load(value)
        params_model = _validate_params(spec, raw, f"demoflow {spec.name}")
        outcome = run_instance(store, spec, params_model, {k: v for k, v in inputs.items() if v}, force=force)
        if outcome.cached:
            err.print(f"cached {spec.name} -> {outcome.artefact.path}")
        print(outcome.artefact.id)

    command.__signature__ = inspect.Signature(parameters)  # type: ignore[attr-defined]
    command.__doc__ = spec.help
    app.command(spec.name, help=spec.help)(command)


_registered = False


def _register_stage_commands() -> None:
    global _registered
    if not _registered:
        from demoflow.stages.base import load_stages

        registry = load_stages()
        for name in registry.names():
            _stage_command(registry.get(name))
        _registered = True


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    try:
        _register_stage_commands()
        app(args=argv, prog_name="demoflow", standalone_mode=False)
    except typer.Abort:
        err.print("aborted")
        sys.exit(1)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except DemoflowError as exc:
        if debug:
            raise
        err.print(f"[red]error:[/] {exc.line()}", highlight=False, soft_wrap=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        err.print("interrupted")
        sys.exit(130)
    except Exception as exc:  # click usage errors come from typer's vendored click
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            exc.show()
            sys.exit(exc.exit_code)
        raise


if __name__ == "__main__":
    main()
