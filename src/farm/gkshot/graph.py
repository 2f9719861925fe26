# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The task graph of a shot plan: what runs, on what it depends, and the
fingerprint that says whether an output on disk is already the one a task
would make."""

import hashlib
import json
import os
from dataclasses import dataclass, field
from functools import lru_cache

from gkshot.frame_patterns import has_wildcard, range_text, substitute
from gkshot.plan import ShotPlan

FINGERPRINT_ATTRIBUTE = "gkshot:task"


@dataclass
class Task:
    key: str  # unique and readable: "render 0001-0004", "half a 0003"
    kind: str  # "half", "join", "render", "guides" or "denoise"
    frames: list[int]
    program: str
    args: list[str]  # what the program does, without --threads and outputs
    output_args: list[str]  # -o and its pattern: after --attrib for gkdenoise
    outputs: list[str]  # every file the task writes
    deps: list[str] = field(default_factory=list)
    fingerprint: str = ""
    # Needed only while a task that reads it must run (the half renders).
    intermediate: bool = False

    def command(self) -> list[str]:
        """The command line; the worker adds --threads after the program."""
        return ([self.program] + self.args +
                ["--attrib", FINGERPRINT_ATTRIBUTE, self.fingerprint] + self.output_args)


@lru_cache(maxsize=None)
def _file_digest(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _file_identity(path: str) -> list:
    """A cheap identity for large inputs (VDBs, another renderer's frames)."""
    try:
        st = os.stat(path)
        return [path, st.st_size, st.st_mtime_ns]
    except OSError:
        return [path, None]


def _scene_inputs(scene: str, frames: list[int]) -> list:
    """The scene file's contents, and the identity of the VDB and of the
    environment maps it names."""
    if not os.path.isfile(scene):
        return [scene]
    inputs: list = [scene, _file_digest(scene)]
    try:
        with open(scene) as f:
            table = json.load(f)
        vdb = table.get("medium", {}).get("vdb")
        maps = [light.get("map") for light in table.get("lights", [])]
    except (OSError, ValueError, AttributeError):
        vdb, maps = None, []
    here = os.path.dirname(scene)
    if isinstance(vdb, str):
        vdb = os.path.join(here, vdb)
        names = [substitute(vdb, f) for f in frames] if has_wildcard(vdb) else [vdb]
        inputs += [_file_identity(name) for name in names]
    inputs += [_file_identity(os.path.join(here, m)) for m in maps if isinstance(m, str)]
    return inputs


def _plugin_inputs(gkdenoise: str) -> list:
    """The filter plugins gkdenoise loads: its own folder and
    $GKDENOISE_PLUGIN_PATH's (a rebuilt filter changes every denoise)."""
    folders = [os.path.join(os.path.dirname(gkdenoise), "..", "lib", "gkdenoise",
                            "plugins")]
    folders += [f for f in os.environ.get("GKDENOISE_PLUGIN_PATH", "").split(":") if f]
    found = []
    for folder in folders:
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            continue
        found += [_file_identity(os.path.join(folder, n)) for n in names
                  if n.endswith(".so")]
    return found


def _chunks(frames: list[int], size: int) -> list[list[int]]:
    return [frames[i:i + size] for i in range(0, len(frames), size)]


def _label(frames: list[int]) -> str:
    return f"{frames[0]:04d}" if len(frames) == 1 else f"{frames[0]:04d}-{frames[-1]:04d}"


def _scene_args(plan: ShotPlan) -> list[str]:
    args = ["--scene", plan.scene]
    if plan.res:
        args += ["--res", plan.res]
    if plan.spp is not None:
        args += ["--spp", str(plan.spp)]
    if plan.seed is not None:
        args += ["--seed", str(plan.seed)]
    return args + ["-q"]


def _outputs(pattern: str, frames: list[int]) -> list[str]:
    return [substitute(pattern, f) for f in frames]


def _render_tasks(plan: ShotPlan, chunk: list[int]) -> list[Task]:
    """A chunk's render: one task, or two half renders and their join."""
    frames = ["--frames", range_text(chunk)]
    guides = [] if plan.render_guides else ["--no-guides"]
    base = _scene_args(plan) + plan.render_options
    render = plan.programs.gkrender
    if not plan.split_halves:
        return [Task(f"render {_label(chunk)}", "render", chunk, render,
                     base + guides + frames, ["-o", plan.render_output],
                     _outputs(plan.render_output, chunk))]
    halves = [Task(f"half {h} {_label(chunk)}", "half", chunk, render,
                   base + ["--sample-half", h] + frames, ["-o", plan.half_output(h)],
                   _outputs(plan.half_output(h), chunk), intermediate=True)
              for h in ("a", "b")]
    join = Task(f"render {_label(chunk)}", "join", chunk, render,
                base + guides + ["--join-halves", plan.half_output("a"),
                                 plan.half_output("b")] + frames,
                ["-o", plan.render_output], _outputs(plan.render_output, chunk),
                deps=[t.key for t in halves])
    return halves + [join]


def _guides_task(plan: ShotPlan, chunk: list[int]) -> Task:
    camera = ["--camera-from", plan.beauty] if plan.camera_from_beauty else []
    return Task(f"guides {_label(chunk)}", "guides", chunk, plan.programs.gkrender,
                _scene_args(plan) + ["--guides-only"] + camera + plan.guides_options +
                ["--frames", range_text(chunk)],
                ["-o", plan.guides_output], _outputs(plan.guides_output, chunk))


def _denoise_task(plan: ShotPlan, chunk: list[int], render_of: dict[int, str]) -> Task:
    """Frame f's denoise reads the renders of f-K .. f+K inside the shot."""
    modifiers = "".join(f":{k}={v}" for k, v in sorted(plan.denoise_modifiers.items()))
    if plan.beauty:
        inputs = [plan.beauty, plan.guides_output, "--chappend"]
    else:
        inputs = [plan.render_output]
    window = plan.window
    needed = sorted({f + d for f in chunk for d in range(-window, window + 1)} &
                    set(render_of))
    deps = list(dict.fromkeys(render_of[f] for f in needed))
    return Task(f"denoise {_label(chunk)}", "denoise", chunk, plan.programs.gkdenoise,
                ["--frames", range_text(chunk)] + inputs + ["--denoise" + modifiers] +
                plan.denoise_options,
                ["-o", plan.denoise_output], _outputs(plan.denoise_output, chunk),
                deps=deps)


def build_graph(plan: ShotPlan) -> dict[str, Task]:
    """Every task of the shot by key, in an order where dependencies come
    first, with its fingerprint set."""
    tasks: dict[str, Task] = {}
    render_of: dict[int, str] = {}  # frame -> the task that makes what denoise reads
    for chunk in _chunks(plan.frames, plan.chunk):
        made = [_guides_task(plan, chunk)] if plan.beauty else _render_tasks(plan, chunk)
        for task in made:
            tasks[task.key] = task
        for frame in chunk:
            render_of[frame] = made[-1].key
    if plan.denoise_output:
        for chunk in _chunks(plan.frames, plan.chunk):
            task = _denoise_task(plan, chunk, render_of)
            tasks[task.key] = task
    for task in tasks.values():
        task.fingerprint = _fingerprint(plan, task, tasks)
    return tasks


def _fingerprint(plan: ShotPlan, task: Task, tasks: dict[str, Task]) -> str:
    """What the task's output depends on: the program's bytes, its command
    line, its inputs' contents or identities, and its dependencies'
    fingerprints. Threads are left out: the output does not depend on them."""
    inputs = _scene_inputs(plan.scene, task.frames)
    if plan.beauty:
        read = set(task.frames)
        if task.kind == "guides" and plan.camera_from_beauty:  # motion: f - 1, f + 1
            read |= {f + d for f in task.frames for d in (-1, 1)}
        inputs += [_file_identity(substitute(plan.beauty, f)) for f in sorted(read)]
    if task.kind == "denoise":
        inputs += _plugin_inputs(task.program)
    record = {
        "kind": task.kind,
        "program": _file_digest(task.program),
        "args": task.args,
        "outputs": task.output_args,
        "inputs": inputs,
        "deps": [tasks[d].fingerprint for d in task.deps],
    }
    text = json.dumps(record, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]
