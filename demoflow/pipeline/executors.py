"""Executors run the instances of a plan. In-process is the default; Ray runs independent ones in parallel.

Stages never see the executor: each instance is turned into a :class:`WorkItem` (plain data:
stage type, params, input ids, store location) that any worker can run with
:func:`execute_work_item`, so a Ray worker and the local process run exactly the same code.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol

from demoflow.pipeline.plan import Instance
from demoflow.errors import StoreError
from demoflow.pipeline.runner import Outcome, instance_id, run_instance
from demoflow.stages.base import STAGES, load_stages
from demoflow.store import Store


@dataclass(frozen=True)
class WorkItem:
    """A self-contained, picklable description of one stage instance."""

    key: str
    stage_type: str
    params: dict[str, Any]
    inputs: dict[str, list[str]]
    home: str
    datasets_root: str
    force: bool = False
    expected_id: str = ""


def execute_work_item(item: WorkItem) -> tuple[str, bool]:
    """Run one work item against its store; returns (artefact id, cached)."""
    load_stages()
    store = Store(Path(item.home), Path(item.datasets_root))
    spec = STAGES.get(item.stage_type)
    inputs = {slot: [store.resolve(i) for i in ids] for slot, ids in item.inputs.items()}
    params = spec.params.model_validate(item.params)
    if item.expected_id and (worker_id := instance_id(spec, params, item.inputs)) != item.expected_id:
        # the worker imported different stage code than the driver planned with (edited mid-run):
        # running it would write an artefact that downstream instances cannot find
        raise StoreError(
            f"{item.key}: worker computes id {worker_id}, the plan expected {item.expected_id}",
            item.stage_type,
            "the stage code changed during the run; run the pipeline again",
        )
    outcome = run_instance(store, spec, params, inputs, force=item.force, where=item.key)
    return outcome.artefact.id, outcome.cached


def to_work_item(inst: Instance, store: Store, force: bool) -> WorkItem:
    return WorkItem(
        key=inst.key,
        stage_type=inst.spec.name,
        params=inst.params.model_dump(mode="json"),
        inputs=inst.parent_ids(),
        home=str(store.home),
        datasets_root=str(store.datasets_root),
        force=force,
        expected_id=inst.id,
    )


OnResult = Callable[[Instance, Outcome], None]


class Executor(Protocol):
    def run(self, instances: list[Instance], store: Store, force: set[str], on_result: OnResult) -> None:
        """Run ``instances`` (in dependency order); ``force`` holds the ids to re-run."""


class InProcessExecutor:
    """Runs instances one after another in this process (the default)."""

    def run(self, instances: list[Instance], store: Store, force: set[str], on_result: OnResult) -> None:
        for inst in instances:
            spec = inst.spec
            inputs = {slot: [store.resolve(ref.id) for ref in refs] for slot, refs in inst.inputs.items()}
            outcome = run_instance(store, spec, inst.params, inputs, force=inst.id in force, where=inst.key)
            on_result(inst, outcome)


class RayExecutor:
    """Runs each wave of mutually independent instances as parallel Ray tasks.

    The store must be on a filesystem every Ray worker sees. Stage-level locks keep two
    workers from writing one artefact.

    Args:
        address: Ray cluster address (None starts a local Ray with ``num_cpus``).
        num_cpus: CPUs for a local Ray.
        cpus_per_task: CPUs each stage instance reserves.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None, cpus_per_task: float = 1.0) -> None:
        self.address, self.num_cpus, self.cpus_per_task = address, num_cpus, cpus_per_task

    def run(self, instances: list[Instance], store: Store, force: set[str], on_result: OnResult) -> None:
        import os

        import ray

        from demoflow.stages.base import STAGE_MODULES_ENV

        if not ray.is_initialized():
            # workers must import the same stage modules and see the same working directory
            env_vars = {"PYTHONPATH": os.pathsep.join(filter(None, [os.getcwd(), os.environ.get("PYTHONPATH")]))}
            if STAGE_MODULES_ENV in os.environ:
                env_vars[STAGE_MODULES_ENV] = os.environ[STAGE_MODULES_ENV]
            ray.init(
                address=self.address,
                num_cpus=self.num_cpus,
                include_dashboard=False,
                log_to_driver=True,
                runtime_env={"env_vars": env_vars},
            )
        remote = ray.remote(num_cpus=self.cpus_per_task)(execute_work_item)
        for wave in waves(instances):
            items = [to_work_item(inst, store, inst.id in force) for inst in wave]
            results = ray.get([remote.remote(item) for item in items])
            for inst, (artefact_id, cached) in zip(wave, results):
                on_result(inst, Outcome(store.resolve(artefact_id), cached))


def waves(instances: list[Instance]) -> list[list[Instance]]:
    """Group instances into levels: every instance depends only on earlier levels."""
    level: dict[str, int] = {}
    for inst in instances:
        upstream = [level[ref.id] for refs in inst.inputs.values() for ref in refs if isinstance(ref, Instance)]
        level[inst.id] = 1 + max(upstream, default=-1)
    grouped: dict[int, list[Instance]] = {}
    for inst in instances:
        grouped.setdefault(level[inst.id], []).append(inst)
    return [grouped[k] for k in sorted(grouped)]


EXECUTORS: dict[str, Callable[[], Executor]] = {"local": InProcessExecutor, "ray": RayExecutor}
