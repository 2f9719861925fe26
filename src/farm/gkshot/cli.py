# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""gkshot's command line."""

import argparse
import os
import sys

from gkshot.graph import build_graph
from gkshot.plan import PlanError, load_plan

DESCRIPTION = """\
Renders and denoises a shot across machines: the plan (a JSON file, see
docs/farm.md) becomes a graph of gkrender and gkdenoise tasks. A frame's two
half renders may run on two machines and are joined bit for bit; frame f's
denoise waits for exactly the renders of f-K .. f+K inside the shot that its
temporal window (--denoise:frames=K) reads, so the first and last frames get
the shorter window of a one-process run. A task whose outputs exist, are
whole and carry its fingerprint (the gkshot:task header attribute) is
skipped, so a re-run after a crash does only what is missing.

Every file of the shot, and the programs, must be at the same paths on
every worker (a shared filesystem)."""

EPILOG = """\
examples:
  gkshot shot.json --local 2                 two worker processes here
  gkshot shot.json --dask tcp://farm:8786    the workers of a Dask scheduler
  gkshot shot.json --dry-run                 the tasks, and which would run
  gkshot shot.json --openjd shot.yaml        an Open Job Description template
                                             (openjd check / openjd run)

A minimal plan (paths are relative to the plan's folder):
  {"scene": "cloud-anim", "frames": "1-48", "spp": 64, "res": "1920x1080",
   "render": {"output": "render/shot.####.exr", "split_halves": true},
   "denoise": {"output": "dn/shot_dn.####.exr", "modifiers": {"frames": 2}}}
"""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gkshot", description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("plan", help="the shot plan, a JSON file (docs/farm.md)")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--dask", metavar="ADDRESS",
                       help="run on the cluster of the Dask scheduler at ADDRESS "
                            "(tcp://host:8786); each worker thread runs one task")
    where.add_argument("--local", metavar="N", type=int,
                       help="run on a local Dask cluster of N worker processes")
    where.add_argument("--openjd", metavar="JOB.yaml",
                       help="write the shot as an Open Job Description job template "
                            "(.yaml or .json) and run nothing")
    where.add_argument("--dry-run", action="store_true",
                       help="list every task and whether it would run")
    parser.add_argument("--threads-per-worker", metavar="T", type=int, default=1,
                        help="with --local: threads of each worker, so tasks at once "
                             "on it (default 1; the plan's task_threads sets a task's)")
    parser.add_argument("--force", action="store_true",
                        help="run every task, even those whose outputs are current")
    parser.add_argument("--report", metavar="FILE.json",
                        help="write each task's time and host (bench/farm reads it)")
    parser.add_argument("--connect-timeout", metavar="S", type=float, default=10,
                        help="seconds to wait for the --dask scheduler (default 10)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="errors only: no progress")
    return parser


def _dry_run(tasks, to_run) -> int:
    for key, task in tasks.items():
        state = "run " if key in to_run else "done"
        after = f"  (after {', '.join(task.deps)})" if task.deps else ""
        print(f"{state}  {key}{after}")
    print(f"{len(to_run)} of {len(tasks)} tasks would run")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.local is not None and args.local < 1:
        print("gkshot: --local needs at least 1 worker", file=sys.stderr)
        return 2
    if args.threads_per_worker < 1:
        print("gkshot: --threads-per-worker needs at least 1", file=sys.stderr)
        return 2
    try:
        plan = load_plan(args.plan)
        tasks = build_graph(plan)
    except PlanError as e:
        print(f"gkshot: {e}", file=sys.stderr)
        return 1
    if args.openjd:
        from gkshot.openjd_export import write_job_template

        write_job_template(args.openjd, plan, tasks)
        if not args.quiet:
            print(f"gkshot: wrote {args.openjd} ({len(tasks)} tasks as "
                  f"{'chunks of ' + str(plan.chunk) if plan.chunk > 1 else 'frames'}); "
                  f"run it with: openjd run {args.openjd} --step "
                  f"{'Denoise' if plan.denoise_output else 'Render'} --run-dependencies",
                  file=sys.stderr)
        return 0
    from gkshot.freshness import tasks_to_run

    to_run = list(tasks) if args.force else tasks_to_run(tasks)
    if args.dry_run:
        return _dry_run(tasks, to_run)
    if not to_run:
        if not args.quiet:
            print(f"gkshot: all {len(tasks)} tasks are current; nothing to do "
                  "(--force runs them again)", file=sys.stderr)
        return 0
    try:
        from gkshot.dask_engine import EngineError, connect, run_graph
    except ImportError as e:
        print(f"gkshot: {e.name} is missing from {sys.executable}: run "
              "scripts/farm/ensure-venv (or pip install -r src/farm/requirements.txt)",
              file=sys.stderr)
        return 1

    for folder in sorted({os.path.dirname(p) for t in tasks.values() for p in t.outputs}):
        os.makedirs(folder, exist_ok=True)

    try:
        client = connect(args.dask, args.local or 0, args.threads_per_worker,
                         args.connect_timeout)
    except EngineError as e:
        print(f"gkshot: {e}", file=sys.stderr)
        return 1
    try:
        return run_graph(client, plan, tasks, to_run, args.quiet, args.report)
    except EngineError as e:
        print(f"gkshot: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("\ngkshot: interrupted; tasks not started were dropped (on a remote "
              "cluster, those running finish), and a re-run does only what is "
              "missing", file=sys.stderr)
        return 130
    finally:
        cluster = client.cluster
        client.close()
        if cluster is not None:
            cluster.close()
