# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The shot plan: one JSON file that says what a shot is (docs/farm.md).

Every refusal names the plan file and the key, and says what would do.
"""

import difflib
import json
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from gkshot.frame_patterns import has_wildcard, parse_frames, substitute

BUILTIN_SCENES = ("cloud", "smoke", "cloud-anim")
MOST_WINDOW = 8  # gkdenoise's --denoise:frames= takes 0..8

_TOP_KEYS = {"scene", "frames", "spp", "res", "seed", "render", "beauty", "guides",
             "denoise", "chunk", "retries", "task_threads", "task_memory_gb", "programs"}
_RENDER_KEYS = {"output", "split_halves", "guides", "options"}
_GUIDES_KEYS = {"output", "camera_from_beauty", "options"}
_DENOISE_KEYS = {"output", "modifiers", "options"}


class PlanError(Exception):
    """A plan that cannot run; the message names the file and the key."""


@dataclass
class Programs:
    gkrender: str
    gkdenoise: str


@dataclass
class ShotPlan:
    path: Path
    scene: str  # a built-in name, or an absolute path to a scene file
    frames: list[int]
    spp: int | None = None
    res: str | None = None
    seed: int | None = None
    # gkrender's own renders (render mode) ...
    render_output: str | None = None
    split_halves: bool = False
    render_guides: bool = True
    render_options: list[str] = field(default_factory=list)
    # ... or another renderer's frames and gkrender's guides for them.
    beauty: str | None = None
    guides_output: str | None = None
    camera_from_beauty: bool = False
    guides_options: list[str] = field(default_factory=list)
    denoise_output: str | None = None
    denoise_modifiers: dict[str, str] = field(default_factory=dict)
    denoise_options: list[str] = field(default_factory=list)
    chunk: int = 1
    retries: int = 2
    task_threads: int = 1
    task_memory_gb: float | None = None
    programs: Programs | None = None

    @property
    def window(self) -> int:
        """K of --denoise:frames=K: frames on each side a denoise reads."""
        return int(self.denoise_modifiers.get("frames", 0))

    def half_output(self, half: str) -> str:
        """Where a frame's half render (--sample-half) goes: beside its EXR."""
        assert self.render_output is not None
        stem = self.render_output[:-4] if self.render_output.lower().endswith(".exr") \
            else self.render_output
        return f"{stem}.{half}.gkhalf"


class _Reader:
    """Reads keys of the plan's JSON, failing with the file and the key."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, message: str) -> PlanError:
        return PlanError(f"{self.path}: {key}: {message}")

    def check_keys(self, table: dict, known: set[str], where: str) -> None:
        for key in table:
            if key not in known:
                close = difflib.get_close_matches(key, sorted(known), n=1)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise self.fail(f"{where}{key}", f"unknown key{hint}; the keys are "
                                f"{', '.join(sorted(known))}")

    def typed(self, table: dict, key: str, kind, where: str = "", default=None):
        if key not in table:
            return default
        value = table[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            name = kind.__name__ if isinstance(kind, type) else "/".join(
                k.__name__ for k in kind)
            raise self.fail(where + key, f"expects a {name}, not {json.dumps(value)}")
        return value

    def path_in_plan(self, text: str) -> str:
        """A path relative to the plan's folder, made absolute."""
        return os.path.normpath(os.path.join(self.path.parent, os.path.expanduser(text)))

    def output_pattern(self, table: dict, where: str) -> str:
        text = self.typed(table, "output", str, where)
        if not text:
            raise self.fail(where + "output", "is missing: name the frames' files, for "
                            "example render/shot.####.exr")
        if not has_wildcard(text):
            raise self.fail(where + "output", f"'{text}' has no frame wildcard: name "
                            "it like shot.####.exr, one file a frame")
        if not text.lower().endswith(".exr"):
            raise self.fail(where + "output", f"'{text}' must end in .exr")
        return self.path_in_plan(text)

    def options(self, table: dict, where: str) -> list[str]:
        options = self.typed(table, "options", list, where, [])
        if not all(isinstance(o, str) for o in options):
            raise self.fail(where + "options", "expects a list of strings, such as "
                            "[\"--max-depth\", \"64\"]")
        owned = {"--frames", "-o", "--threads", "--attrib", "--sample-half",
                 "--join-halves", "--scene", "--spp", "--res", "--seed"}
        for option in options:
            if option.split(":")[0] in owned:
                raise self.fail(where + "options", f"'{option}' is set by the plan "
                                "itself (frames, outputs, threads, scene, spp, res, "
                                "seed): use the plan's own key")
        return options


def _find_programs(reader: _Reader, table: dict) -> Programs:
    where = reader.typed(table, "programs", str)
    folder = reader.path_in_plan(where) if where else os.environ.get("GKSHOT_BIN")
    found = {}
    for name in ("gkrender", "gkdenoise"):
        path = os.path.join(folder, name) if folder else shutil.which(name)
        if not path or not os.access(path, os.X_OK):
            raise reader.fail("programs", f"no executable {name} in "
                              f"{folder or 'PATH'}: set \"programs\" to the folder of "
                              "gkrender and gkdenoise (build/bin)")
        found[name] = os.path.abspath(path)
    return Programs(**found)


def _read_scene(reader: _Reader, table: dict) -> str:
    scene = reader.typed(table, "scene", str)
    if not scene:
        raise reader.fail("scene", "is missing: a built-in scene (cloud, smoke, "
                          "cloud-anim) or a scene file (docs/scene-format.md)")
    if scene in BUILTIN_SCENES:
        return scene
    path = reader.path_in_plan(scene)
    if not os.path.isfile(path):
        raise reader.fail("scene", f"'{path}' does not exist (built-in scenes: "
                          f"{', '.join(BUILTIN_SCENES)})")
    return path


def _read_denoise(reader: _Reader, plan: ShotPlan, table: dict) -> None:
    denoise = reader.typed(table, "denoise", dict)
    if denoise is None:
        return
    reader.check_keys(denoise, _DENOISE_KEYS, "denoise.")
    plan.denoise_output = reader.output_pattern(denoise, "denoise.")
    modifiers = reader.typed(denoise, "modifiers", dict, "denoise.", {})
    for name, value in modifiers.items():
        if not isinstance(value, (str, int, float)) or isinstance(value, bool):
            raise reader.fail(f"denoise.modifiers.{name}", "expects a string or a "
                              f"number, not {json.dumps(value)}")
        plan.denoise_modifiers[name] = str(value)
    plan.denoise_options = reader.options(denoise, "denoise.")
    try:
        window = plan.window
    except ValueError:
        raise reader.fail("denoise.modifiers.frames", "expects a whole number of "
                          f"frames, not '{plan.denoise_modifiers['frames']}'") from None
    if not 0 <= window <= MOST_WINDOW:
        raise reader.fail("denoise.modifiers.frames", f"{window} is outside 0..{MOST_WINDOW}")
    if 2 * window + 1 > len(plan.frames):
        raise reader.fail("denoise.modifiers.frames", f"a window of {2 * window + 1} "
                          f"frames is larger than the shot's {len(plan.frames)}: lower "
                          "frames or render more of the shot")
    if window > 0 and plan.beauty:
        raise reader.fail("denoise.modifiers.frames", "the temporal window reprojects "
                          "along gkrender's motion layers, which another renderer's "
                          "frames joined with guides do not carry: use frames=0")


def _check_outputs_apart(reader: _Reader, plan: ShotPlan) -> None:
    outputs = {}
    if plan.render_output:
        outputs["render.output"] = plan.render_output
        if plan.split_halves:
            outputs["render.output (its .a.gkhalf)"] = plan.half_output("a")
            outputs["render.output (its .b.gkhalf)"] = plan.half_output("b")
    if plan.guides_output:
        outputs["guides.output"] = plan.guides_output
    if plan.beauty:
        outputs["beauty"] = plan.beauty
    if plan.denoise_output:
        outputs["denoise.output"] = plan.denoise_output
    seen: dict[str, str] = {}
    for key, pattern in outputs.items():
        for frame in (plan.frames[0], plan.frames[-1]):
            name = substitute(pattern, frame)
            if name in seen:
                raise reader.fail(key, f"'{pattern}' names the same files as "
                                  f"{seen[name]}: each step needs outputs of its own")
            seen[name] = key


def _check_no_stale_neighbours(reader: _Reader, plan: ShotPlan) -> None:
    """gkdenoise ends a shot where a neighbour's file is missing, so a frame
    just outside the shot, left on disk, would join the window."""
    if not plan.render_output or plan.window == 0:
        return
    shot = set(plan.frames)
    for frame in plan.frames:
        for step in range(1, plan.window + 1):
            for neighbour in (frame - step, frame + step):
                name = substitute(plan.render_output, neighbour)
                if neighbour not in shot and os.path.exists(name):
                    raise reader.fail("render.output", f"'{name}' (frame {neighbour}) "
                                      "is on disk outside the shot, and the temporal "
                                      f"window of frame {frame} would read it: move it "
                                      "away, or add its frame to the shot")


def load_plan(path: str) -> ShotPlan:
    """Reads and checks a plan; PlanError names the key of anything wrong."""
    plan_path = Path(path).resolve()
    reader = _Reader(plan_path)
    try:
        table = json.loads(plan_path.read_text())
    except OSError as e:
        raise PlanError(f"cannot read the plan '{path}': {e.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise PlanError(f"{plan_path}: not JSON: {e}") from None
    if not isinstance(table, dict):
        raise PlanError(f"{plan_path}: the plan is a JSON object of keys (docs/farm.md)")
    reader.check_keys(table, _TOP_KEYS, "")
    frames_text = table.get("frames")
    if frames_text is None:
        raise reader.fail("frames", "is missing: the shot's frames, such as \"1-48\"")
    try:
        frames = sorted(parse_frames(str(frames_text)))
    except ValueError as e:
        raise reader.fail("frames", str(e)) from None
    plan = ShotPlan(path=plan_path, scene=_read_scene(reader, table), frames=frames)
    plan.spp = reader.typed(table, "spp", int)
    if plan.spp is not None and plan.spp < 1:
        raise reader.fail("spp", "must be at least 1")
    plan.res = reader.typed(table, "res", str)
    if plan.res is not None and not re.fullmatch(r"[1-9]\d*x[1-9]\d*", plan.res):
        raise reader.fail("res", f"'{plan.res}' is not WIDTHxHEIGHT, such as 1920x1080")
    plan.seed = reader.typed(table, "seed", int)
    if plan.seed is not None and plan.seed < 0:
        raise reader.fail("seed", "must be 0 or more")
    plan.chunk = reader.typed(table, "chunk", int, default=1)
    if plan.chunk < 1:
        raise reader.fail("chunk", "frames per task must be at least 1")
    plan.retries = reader.typed(table, "retries", int, default=2)
    if plan.retries < 0:
        raise reader.fail("retries", "must be 0 or more")
    plan.task_threads = reader.typed(table, "task_threads", int, default=1)
    if not 1 <= plan.task_threads <= 4096:
        raise reader.fail("task_threads", "must be in 1..4096")
    plan.task_memory_gb = reader.typed(table, "task_memory_gb", float)
    if plan.task_memory_gb is not None and plan.task_memory_gb <= 0:
        raise reader.fail("task_memory_gb", "must be above 0")

    render = reader.typed(table, "render", dict)
    beauty = reader.typed(table, "beauty", str)
    if (render is None) == (beauty is None):
        raise reader.fail("render", "give either \"render\" (gkrender renders the shot) "
                          "or \"beauty\" (another renderer's frames, with \"guides\")")
    if render is not None:
        reader.check_keys(render, _RENDER_KEYS, "render.")
        plan.render_output = reader.output_pattern(render, "render.")
        plan.split_halves = reader.typed(render, "split_halves", bool, "render.", False)
        plan.render_guides = reader.typed(render, "guides", bool, "render.", True)
        plan.render_options = reader.options(render, "render.")
        if plan.split_halves and plan.spp is not None and plan.spp < 2:
            raise reader.fail("render.split_halves", "needs spp of 2 or more")
        extra_outputs = {"--deep", "--preview", "--write-vdb"}
        for option in plan.render_options:
            if plan.split_halves and option in extra_outputs | {"--half", "--guides-only"}:
                raise reader.fail("render.options", f"'{option}' cannot be given with "
                                  "split_halves: half renders write only their sums")
        for flag, value in zip(plan.render_options, plan.render_options[1:]):
            if flag in extra_outputs and not has_wildcard(value):
                raise reader.fail("render.options", f"{flag} '{value}' has no frame "
                                  "wildcard: every frame's task would write it")
        if "guides" in table:
            raise reader.fail("guides", "belongs to a plan with \"beauty\"; gkrender's "
                              "own renders carry their guides (render.guides)")
    else:
        plan.beauty = reader.path_in_plan(beauty)
        if not has_wildcard(plan.beauty):
            raise reader.fail("beauty", f"'{beauty}' has no frame wildcard")
        for frame in plan.frames:
            if not os.path.isfile(substitute(plan.beauty, frame)):
                raise reader.fail("beauty", f"frame {frame}'s "
                                  f"'{substitute(plan.beauty, frame)}' does not exist")
        guides = reader.typed(table, "guides", dict)
        if guides is None:
            raise reader.fail("guides", "is missing: where gkrender's guides for the "
                              "beauty go, for example {\"output\": \"guides/g.####.exr\"}")
        reader.check_keys(guides, _GUIDES_KEYS, "guides.")
        plan.guides_output = reader.output_pattern(guides, "guides.")
        plan.camera_from_beauty = reader.typed(guides, "camera_from_beauty", bool,
                                               "guides.", False)
        plan.guides_options = reader.options(guides, "guides.")
        if plan.camera_from_beauty and plan.res:
            raise reader.fail("res", "the beauty frames give the image size when "
                              "guides.camera_from_beauty is set: drop \"res\"")
    _read_denoise(reader, plan, table)
    _check_outputs_apart(reader, plan)
    _check_no_stale_neighbours(reader, plan)
    plan.programs = _find_programs(reader, table)
    return plan
