# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Runs a shot's task graph on Dask distributed: a scheduler's cluster, or
a local one. Dask places, retries and reports; each task is a process of
gkrender or gkdenoise (task_process.py)."""

import json
import os
import sys
import time
import uuid

from gkshot import task_process
from gkshot.graph import Task
from gkshot.plan import ShotPlan


class EngineError(Exception):
    """The cluster cannot run the shot; nothing was started."""


def connect(address: str | None, local_workers: int, threads_per_worker: int,
            timeout_s: float):
    """A Client of the scheduler at `address`, or of a new local cluster."""
    import distributed

    if address:
        try:
            return distributed.Client(address, timeout=f"{timeout_s}s")
        except (OSError, TimeoutError) as e:
            raise EngineError(f"--dask {address}: cannot reach the Dask scheduler "
                              f"({e}); start one with `dask scheduler` and workers "
                              "with `dask worker ADDRESS --nthreads N`") from None
    memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    cluster = distributed.LocalCluster(
        n_workers=local_workers, threads_per_worker=threads_per_worker,
        processes=True, dashboard_address=":0",
        resources={"memory": memory / local_workers, "cores": threads_per_worker})
    return distributed.Client(cluster)


def _check_resources(client, plan: ShotPlan) -> dict | None:
    """The resources each task asks for: `cores` when a task takes more than
    one thread (each of a worker's threads runs a task, so a task of T
    threads must hold T of the cores the worker declares), `memory` when the
    plan asks. Refuses a request no worker meets, which would leave the
    tasks waiting for ever."""
    wanted = {}
    if plan.task_threads > 1:
        wanted["cores"] = (plan.task_threads, "task_threads", "--resources cores=N",
                           lambda v: f"{v:g}")
    if plan.task_memory_gb is not None:
        wanted["memory"] = (plan.task_memory_gb * 1e9, "task_memory_gb",
                            "--resources memory=BYTES", lambda v: f"{v / 1e9:g} GB")
    if not wanted:
        return None
    workers = list(client.scheduler_info()["workers"].values())
    for name, (need, key, hint, show) in wanted.items():
        offers = [w.get("resources", {}).get(name, 0) for w in workers]
        if not any(offer >= need for offer in offers):
            raise EngineError(f"{plan.path}: {key}: no worker offers {show(need)} of "
                              f"'{name}' (offers: "
                              f"{', '.join(show(o) for o in offers) or 'no workers'}); "
                              f"start workers with {hint}")
    return {name: spec[0] for name, spec in wanted.items()}


class _Progress:
    """A bar on a terminal, else one line per finished task (a farm's log)."""

    def __init__(self, total: int, quiet: bool):
        self.total, self.done, self.quiet = total, 0, quiet
        self.bar = sys.stderr.isatty() and not quiet

    def finished(self, result: dict) -> None:
        self.done += 1
        if self.quiet:
            return
        if self.bar:
            filled = int(40 * self.done / self.total)
            sys.stderr.write(f"\rgkshot [{'#' * filled}{'.' * (40 - filled)}] "
                             f"{self.done}/{self.total} {result['key']:<24}")
            if self.done == self.total:
                sys.stderr.write("\n")
        else:
            sys.stderr.write(f"gkshot: [{self.done}/{self.total}] {result['key']}: "
                             f"{result['seconds']:.2f} s, {result['threads']} thread(s) "
                             f"on {result['host']}\n")
        sys.stderr.flush()


def run_graph(client, plan: ShotPlan, tasks: dict[str, Task], to_run: list[str],
              quiet: bool = False, report: str | None = None) -> int:
    """Submits the tasks in `to_run` with their dependencies; waits; 0 when
    every task succeeded, 1 (after cancelling the rest) when one failed."""
    import cloudpickle
    import distributed

    # Workers need Dask, not gkshot: the task function travels by value.
    cloudpickle.register_pickle_by_value(task_process)
    resources = _check_resources(client, plan)
    if not quiet:
        sys.stderr.write(f"gkshot: {len(to_run)} of {len(tasks)} tasks to run; "
                         f"dashboard {client.dashboard_link}\n")
    run_id = uuid.uuid4().hex[:8]
    futures = {}
    start = time.monotonic()
    for key in to_run:
        task = tasks[key]
        deps = [futures[d] for d in task.deps if d in futures]
        futures[key] = client.submit(task_process.run_task, key, task.command(),
                                     plan.task_threads, *deps,
                                     key=f"gkshot {key} {run_id}", pure=False,
                                     retries=plan.retries, resources=resources)
    progress = _Progress(len(futures), quiet)
    results = []
    for future in distributed.as_completed(list(futures.values())):
        try:
            result = future.result()
        except Exception as error:  # the task's own, re-raised here by Dask
            client.cancel(list(futures.values()))
            sys.stderr.write(f"gkshot: a task failed after {plan.retries} retries: "
                             f"{error}\n")
            return 1
        results.append(result)
        progress.finished(result)
    if report:
        _write_report(report, plan, results, time.monotonic() - start)
    return 0


def _write_report(path: str, plan: ShotPlan, results: list[dict], seconds: float):
    """Each task's time, for bench/farm's model of a shot's wall time."""
    record = {"plan": str(plan.path), "wall_seconds": seconds, "tasks": results}
    temporary = f"{path}.tmp{os.getpid()}"
    with open(temporary, "w") as f:
        json.dump(record, f, indent=1)
    os.replace(temporary, path)
