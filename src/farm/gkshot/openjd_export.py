# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The shot as an Open Job Description job template (jobtemplate-2023-09,
the format AWS Deadline Cloud runs): the frame range is a job parameter and
each step's parameter space; the denoise step depends on the render step.

OpenJD's dependencies are between whole steps, so every render of the shot
is done before the first denoise: the temporal window always finds its
neighbours. Chunks of frames use OpenJD's TASK_CHUNKING extension."""

import json
import os

from gkshot.frame_patterns import range_text
from gkshot.graph import Task
from gkshot.plan import ShotPlan

SPEC_VERSION = "jobtemplate-2023-09"


def _frame_parameter(plan: ShotPlan) -> dict:
    definition = {"name": "Frame", "type": "INT", "range": "{{Param.Frames}}"}
    if plan.chunk > 1:
        definition["type"] = "CHUNK[INT]"
        definition["chunks"] = {"defaultTaskCount": plan.chunk,
                                "rangeConstraint": "CONTIGUOUS"}
    return definition


def _command(task: Task) -> tuple[str, list[str]]:
    """The task's command with the frame range and all cores of the host
    (an OpenJD worker runs one task at a time)."""
    args = list(task.args)
    args[args.index("--frames") + 1] = "{{Task.Param.Frame}}"
    half = args.index("--sample-half") + 1 if "--sample-half" in args else None
    if half is not None:
        args[half] = "{{Task.Param.Half}}"
    output_args = list(task.output_args)
    if half is not None:
        output_args[1] = output_args[1].replace(".a.gkhalf", ".{{Task.Param.Half}}.gkhalf")
    return task.program, ["--threads", "0"] + args + output_args


def _step(name: str, task: Task, plan: ShotPlan, depends_on: str | None,
          halves: bool = False) -> dict:
    parameters = [_frame_parameter(plan)]
    if halves:
        parameters.append({"name": "Half", "type": "STRING", "range": ["a", "b"]})
    program, args = _command(task)
    step = {
        "name": name,
        "parameterSpace": {"taskParameterDefinitions": parameters},
        "script": {"actions": {"onRun": {"command": program, "args": args}}},
    }
    if depends_on:
        step["dependencies"] = [{"dependsOn": depends_on}]
    return step


def job_template(plan: ShotPlan, tasks: dict[str, Task]) -> dict:
    """The template; each step's command is its first task's, with the
    frame (and half) taken from the task's parameters."""
    first = {}
    for task in tasks.values():
        first.setdefault(task.kind, task)
    steps = []
    if plan.beauty:
        steps.append(_step("Guides", first["guides"], plan, None))
    elif plan.split_halves:
        steps.append(_step("RenderHalves", first["half"], plan, None, halves=True))
        steps.append(_step("Render", first["join"], plan, "RenderHalves"))
    else:
        steps.append(_step("Render", first["render"], plan, None))
    if "denoise" in first:
        steps.append(_step("Denoise", first["denoise"], plan, steps[-1]["name"]))
    template = {
        "specificationVersion": SPEC_VERSION,
        "name": f"gkshot {os.path.basename(plan.path)}",
        "parameterDefinitions": [{
            "name": "Frames",
            "type": "STRING",
            "default": range_text(plan.frames),
            "description": "the frames of the shot to run, as an OpenJD range",
        }],
        "steps": steps,
    }
    if plan.chunk > 1:
        template["extensions"] = ["TASK_CHUNKING"]
    return template


def write_job_template(path: str, plan: ShotPlan, tasks: dict[str, Task]) -> None:
    """Writes YAML (.yaml, .yml) or JSON, through a temporary and a rename."""
    template = job_template(plan, tasks)
    if path.endswith((".yaml", ".yml")):
        import yaml

        text = yaml.safe_dump(template, sort_keys=False, width=100)
    else:
        text = json.dumps(template, indent=2) + "\n"
    temporary = os.path.join(os.path.dirname(os.path.abspath(path)),
                             f".{os.path.basename(path)}.tmp{os.getpid()}")
    with open(temporary, "w") as f:
        f.write(text)
    os.replace(temporary, path)
