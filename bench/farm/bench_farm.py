#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""gkshot's overhead and a model of a shot's wall time on N workers.

Runs the same shot (render with guides, then --denoise:frames=K) three ways:
  - one `gkrender --frames` and one `gkdenoise --frames` process, 2 threads;
  - gkshot on a local Dask cluster of 2 single-thread workers, per chunk size;
  - gkshot on 1 worker (to check the model).
Prints medians and the ratio to the one-process run measured in the same
invocation, then the model: a list-scheduling simulation of the task graph
with each task's measured time, checked against the 1- and 2-worker runs and
extrapolated to a 200-frame 2K shot on 100 workers.

Run with the farm venv (scripts/farm/ensure-venv):
  .venv-farm/bin/python bench/farm/bench_farm.py --frames 48 --res 128x128
"""

import argparse
import heapq
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
os.environ.setdefault("GKSHOT_BIN", str(ROOT / "build" / "bin"))
sys.path.insert(0, str(ROOT / "src" / "farm"))

from gkshot.graph import build_graph  # noqa: E402
from gkshot.plan import load_plan  # noqa: E402


def timed(argv, env=None) -> float:
    start = time.monotonic()
    subprocess.run([str(a) for a in argv], check=True, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.monotonic() - start


def one_process(bin_dir: Path, folder: Path, args) -> float:
    render = [bin_dir / "gkrender", "--scene", "cloud-anim", "--frames",
              f"1-{args.frames}", "--res", args.res, "--spp", str(args.spp),
              "--threads", "2", "-q", "-o", folder / "shot.####.exr"]
    denoise = [bin_dir / "gkdenoise", "--threads", "2", folder / "shot.####.exr",
               f"--denoise:frames={args.window}", "-o", folder / "dn.####.exr",
               "--frames", f"1-{args.frames}", "-q"]
    return timed(render) + timed(denoise)


def write_plan(folder: Path, args, chunk: int, split: bool) -> Path:
    plan = {"scene": "cloud-anim", "frames": f"1-{args.frames}", "spp": args.spp,
            "res": args.res, "chunk": chunk,
            "render": {"output": "render/shot.####.exr", "split_halves": split},
            "denoise": {"output": "dn/dn.####.exr",
                        "modifiers": {"frames": args.window}}}
    path = folder / "plan.json"
    path.write_text(json.dumps(plan))
    return path


def gkshot(plan: Path, workers: int, report: Path) -> float:
    env = dict(os.environ, GKSHOT_BIN=str(ROOT / "build" / "bin"),
               PYTHONPATH=str(ROOT / "src" / "farm"))
    return timed([sys.executable, "-m", "gkshot", plan, "--local", str(workers),
                  "--force", "-q", "--report", report], env=env)


def simulate(tasks: dict, seconds: dict[str, float], workers: int) -> float:
    """Wall time of the graph on `workers` single-task slots: a ready task
    starts on the first free slot, in submission order (Dask's priority)."""
    order = {key: i for i, key in enumerate(tasks)}
    waiting = {key: set(t.deps) for key, t in tasks.items()}
    dependents: dict[str, list[str]] = {key: [] for key in tasks}
    for key, t in tasks.items():
        for d in t.deps:
            dependents[d].append(key)
    ready = [(order[k], k) for k, deps in waiting.items() if not deps]
    heapq.heapify(ready)
    running: list[tuple[float, str]] = []
    free, now = workers, 0.0
    while ready or running:
        while ready and free:
            _, key = heapq.heappop(ready)
            heapq.heappush(running, (now + seconds[key], key))
            free -= 1
        now, key = heapq.heappop(running)
        free += 1
        for d in dependents[key]:
            waiting[d].discard(key)
            if not waiting[d]:
                heapq.heappush(ready, (order[d], d))
    return now


def output_bytes(tasks: dict) -> dict[str, int]:
    return {key: sum(os.path.getsize(p) for p in t.outputs) for key, t in tasks.items()}


def setup_seconds(tmp: Path, args, split: bool) -> dict[str, float]:
    """Each kind of task's cost at a negligible image (8x8, 2 spp): process
    start, scene build (cloud-anim's grid is procedural), guides' fixed part."""
    folder = tmp / "setup"
    folder.mkdir()
    small = argparse.Namespace(**{**vars(args), "res": "8x8", "spp": 2})
    plan = write_plan(folder, small, 1, split)
    gkshot(plan, 1, folder / "report.json")
    by_kind: dict[str, list[float]] = {}
    for key, seconds in task_seconds(folder / "report.json").items():
        by_kind.setdefault(key.split()[0], []).append(seconds)
    return {kind: statistics.median(v) for kind, v in by_kind.items()}


def print_extrapolation(results: dict, args) -> None:
    """The chunk-1 graph at the model's size: each task's time is its setup
    plus its measured per-pixel cost times the pixels, and its data moves
    over the workers' share of the filesystem's bandwidth."""
    source = results["gkshot"].get("chunk 1, halves split") or results["gkshot"].get(
        "chunk 1")
    if not source:
        return
    split = "chunk 1, halves split" in results["gkshot"]
    w, h = (int(v) for v in args.res.split("x"))
    mw, mh = (int(v) for v in args.model_res.split("x"))
    scale = (mw * mh) / (w * h)
    per_kind: dict[str, list[float]] = {}
    bytes_kind: dict[str, list[int]] = {}
    for key, seconds in source["task_seconds"].items():
        kind = key.split()[0]
        per_kind.setdefault(kind, []).append(seconds)
        bytes_kind.setdefault(kind, []).append(source["bytes"][key])
    model = argparse.Namespace(**{**vars(args), "frames": args.model_frames,
                                  "res": args.model_res})
    with tempfile.TemporaryDirectory() as tmp:
        plan = write_plan(Path(tmp), model, 1, split)
        tasks = build_graph(load_plan(plan))
    share = args.bandwidth_gbs * 1e9 / args.model_workers
    compute, with_io = {}, {}
    for key in tasks:
        kind = key.split()[0]
        setup = results["setup"].get(kind, 0.0)
        measured = statistics.median(per_kind[kind])
        compute[key] = setup + max(0.0, measured - setup) * scale
        written = statistics.median(bytes_kind[kind]) * scale
        read = written * (2 * args.window + 1) if kind == "denoise" else 0
        with_io[key] = compute[key] + (written + read) / share
    print(f"\nModel: {args.model_frames} frames at {args.model_res} on "
          f"{args.model_workers} single-task workers, from the chunk-1 tasks above "
          f"(setup per task {', '.join(f'{k} {v:.2f} s' for k, v in results['setup'].items())}):")
    print(f"- compute only: {simulate(tasks, compute, args.model_workers) / 60:.1f} min "
          f"(one worker: {simulate(tasks, compute, 1) / 3600:.1f} h)")
    print(f"- with each task's EXRs over {args.bandwidth_gbs:g} GB/s shared by all "
          f"workers: {simulate(tasks, with_io, args.model_workers) / 60:.1f} min")


def task_seconds(report: Path) -> dict[str, float]:
    return {t["key"]: t["seconds"] for t in json.loads(report.read_text())["tasks"]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=48)
    parser.add_argument("--res", default="128x128")
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--window", type=int, default=1, help="--denoise:frames=K")
    parser.add_argument("--configs", default="1,8,8s",
                        help="frames per task to measure; a trailing s splits each "
                             "frame's halves into two tasks")
    parser.add_argument("--one-worker", default="8",
                        help="the configs also run on 1 worker, to check the model")
    parser.add_argument("--model-frames", type=int, default=200)
    parser.add_argument("--model-res", default="2048x1080")
    parser.add_argument("--model-workers", type=int, default=100)
    parser.add_argument("--bandwidth-gbs", type=float, default=1.25,
                        help="the shared filesystem's aggregate bandwidth, GB/s")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="write the measurements here")
    args = parser.parse_args()
    bin_dir = ROOT / "build" / "bin"
    results: dict = {"args": vars(args), "one_process": [], "gkshot": {}}
    with tempfile.TemporaryDirectory(prefix="bench_farm_") as tmp:
        tmp = Path(tmp)
        for _ in range(args.repeats):
            results["one_process"].append(one_process(bin_dir, tmp, args))
        for config in args.configs.split(","):
            chunk, split = int(config.rstrip("s")), config.endswith("s")
            name = f"chunk {chunk}{', halves split' if split else ''}"
            folder = tmp / f"config_{config}"
            folder.mkdir()
            plan = write_plan(folder, args, chunk, split)
            tasks = build_graph(load_plan(plan))
            runs, graph = [], []
            for r in range(args.repeats):
                runs.append(gkshot(plan, 2, folder / f"report{r}.json"))
                graph.append(json.loads((folder / f"report{r}.json").read_text())
                             ["wall_seconds"])
            measured = task_seconds(folder / "report0.json")
            entry = {"two_workers": runs, "graph_two": graph,
                     "model_two": simulate(tasks, measured, 2), "task_seconds": measured,
                     "bytes": output_bytes(tasks)}
            if config in args.one_worker.split(","):
                gkshot(plan, 1, folder / "report_1.json")
                entry["graph_one"] = json.loads(
                    (folder / "report_1.json").read_text())["wall_seconds"]
                entry["model_one"] = simulate(tasks, measured, 1)
            results["gkshot"][name] = entry
        results["setup"] = setup_seconds(
            tmp, args, "chunk 1, halves split" in results["gkshot"])
    base = statistics.median(results["one_process"])
    print(f"cloud-anim, {args.frames} frames at {args.res}, {args.spp} spp, guides, "
          f"--denoise:frames={args.window}; medians of {args.repeats}\n")
    print("| run | wall s | ratio to one process | graph s (2 workers) | model | "
          "graph s (1 worker) | model |")
    print("|---|---|---|---|---|---|---|")
    print(f"| one gkrender + one gkdenoise process, 2 threads | {base:.1f} | 1.00 | | | | |")
    for name, r in results["gkshot"].items():
        two = statistics.median(r["two_workers"])
        one = (f"{r['graph_one']:.1f} | {r['model_one']:.1f}" if "graph_one" in r
               else " | ")
        print(f"| gkshot --local 2, {name} | {two:.1f} | {two / base:.2f} | "
              f"{statistics.median(r['graph_two']):.1f} | {r['model_two']:.1f} | {one} |")
    print_extrapolation(results, args)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
