# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""The steps of denoising a Cycles shot that need neither Blender nor its UI.

Finding the two programs, reading frame ranges, naming each frame's files,
checking a Cycles EXR's header, and running gkrender and gkdenoise. Nothing
here imports bpy, so the rules can be tested with a plain Python, and the
operators, the panel and the command line share one implementation of them.

Every failure a user can cause (a program that is missing or fails, a render
that lacks a pass) is a PipelineError whose message names the file or the
setting and says what to do; callers show it as it is, never as a traceback.
"""

import os
import shutil
import struct
import subprocess
from dataclasses import dataclass

BIN_DIR_ENV = "GKDENOISE_BIN_DIR"
PROGRAM_NAMES = ("gkrender", "gkdenoise")
DEFAULT_GUIDE_SPP = 16
MAX_FRAMES = 1_000_000
WORK_FOLDER = "gkdenoise"


class PipelineError(Exception):
    """An expected failure, with a message meant for the user.

    `details` holds the full output of a failed program, for a log or a
    console; the message itself stays one line so that Blender's status bar
    can show it.
    """

    def __init__(self, message, details=""):
        super().__init__(message)
        self.details = details


# --- the programs -----------------------------------------------------------

@dataclass(frozen=True)
class Programs:
    gkrender: str
    gkdenoise: str


def find_program(name, configured=""):
    """The program's path: the configured one, else $GKDENOISE_BIN_DIR, else PATH.

    A configured folder stands for the program of that name inside it, so a
    user can point the preferences at an install's bin/ folder once for both.
    """
    if configured:
        path = os.path.expanduser(configured)
        if os.path.isdir(path):
            path = os.path.join(path, name)
        if not _is_executable(path):
            raise PipelineError(
                f"{name} not found at '{configured}'; correct the path (Preferences > "
                f"Add-ons > gkdenoise, or --{name}), or leave it empty to use "
                f"${BIN_DIR_ENV} or PATH")
        return os.path.abspath(path)
    bin_dir = os.environ.get(BIN_DIR_ENV, "")
    if bin_dir:
        path = os.path.join(os.path.expanduser(bin_dir), name)
        if _is_executable(path):
            return os.path.abspath(path)
        raise PipelineError(f"{name} not found in ${BIN_DIR_ENV} ('{bin_dir}'); "
                            f"point it at the folder that holds {name}, or unset it")
    found = shutil.which(name)
    if found:
        return os.path.abspath(found)
    raise PipelineError(f"{name} not found on PATH; set its path in Preferences > "
                        f"Add-ons > gkdenoise (or --{name} PATH), or set "
                        f"${BIN_DIR_ENV} to the folder that holds it")


def find_programs(gkrender="", gkdenoise=""):
    return Programs(find_program("gkrender", gkrender),
                    find_program("gkdenoise", gkdenoise))


def _is_executable(path):
    return os.path.isfile(path) and os.access(path, os.X_OK)


# --- frames -----------------------------------------------------------------

def parse_frames(text):
    """Frames from gkrender's grammar: '7', '1-48', '1-48x2', '3,5,7', or a mix.

    The same spelling as `gkrender --frames`, so a farm's job template can
    hand both programs one range.
    """
    frames = []
    for item in text.replace(" ", "").split(","):
        if not item:
            raise PipelineError(f"frames '{text}' has an empty item; "
                                "write 1-10, 1-10x2 or 3,5,7")
        frames.extend(_parse_frame_item(item, text))
        if len(frames) > MAX_FRAMES:
            raise PipelineError(f"frames '{text}' names more than {MAX_FRAMES} frames")
    return sorted(set(frames))


def _parse_frame_item(item, text):
    span, _, step_text = item.partition("x")
    first_text, dash, last_text = span.partition("-")
    try:
        first = int(first_text)
        last = int(last_text) if dash else first
        step = int(step_text) if step_text else 1
    except ValueError:
        raise PipelineError(f"frames '{text}': '{item}' is not a frame, a range "
                            "A-B or a stepped range A-BxN") from None
    if first < 0 or last < first or step < 1:
        raise PipelineError(f"frames '{text}': '{item}' must run forwards from a "
                            "frame >= 0 with a step >= 1")
    if (last - first) // step >= MAX_FRAMES:
        raise PipelineError(f"frames '{text}' names more than {MAX_FRAMES} frames")
    return range(first, last + 1, step)


# --- the files of a frame ---------------------------------------------------

@dataclass(frozen=True)
class FrameFiles:
    """Where one frame's inputs and outputs lie.

    The denoised frame goes beside Blender's (or into the output folder
    asked for) as <name>_denoised.exr, so a compositor finds the sequence
    next to the render; the scene file and guides, which only reproduce the
    result, go into a gkdenoise/ folder there, out of the way.
    """
    frame: int
    beauty: str
    scene: str
    guides: str
    denoised: str


def frame_files(frame, beauty, output_dir=""):
    beauty = os.path.abspath(beauty)
    stem = os.path.basename(beauty)
    if stem.lower().endswith(".exr"):
        stem = stem[:-4]
    folder = os.path.abspath(output_dir) if output_dir else os.path.dirname(beauty)
    work = os.path.join(folder, WORK_FOLDER)
    return FrameFiles(frame=frame, beauty=beauty,
                      scene=os.path.join(work, stem + ".json"),
                      guides=os.path.join(work, stem + "_guides.exr"),
                      denoised=os.path.join(folder, stem + "_denoised.exr"))


def path_for_scene_file(target, scene_file):
    """How a scene file should name `target`: relative where it lies beside
    or below the scene file, absolute otherwise.

    gkrender resolves a relative path against the scene file's folder
    (src/render/scene.cpp), so a shot folder that holds both moves between
    machines intact; a path that climbs out with '..' would break as soon as
    the folders around it differ, so it stays absolute. Forward slashes, so
    the file reads the same on Windows and Linux.
    """
    target = os.path.abspath(target)
    folder = os.path.dirname(os.path.abspath(scene_file))
    try:
        relative = os.path.relpath(target, folder)
    except ValueError:  # another drive on Windows
        return target
    if relative == os.pardir or relative.startswith(os.pardir + os.sep):
        return target
    return relative.replace(os.sep, "/")


# --- the Cycles render's header ---------------------------------------------

EXR_MAGIC = b"\x76\x2f\x31\x01"
# Blender 4's pass names, and Blender 5's (as gkdenoise's cycles preset reads them).
VOLUME_PASSES = (("Volume Direct", ("VolumeDir", "Volume Direct")),
                 ("Volume Indirect", ("VolumeInd", "Volume Indirect")))
HEADER_LIMIT = 1 << 20


def read_exr_header(path):
    """The channel names and string attributes of an EXR's first header.

    Read here, in a few lines of Python, so that a render made with the wrong
    settings is refused with the Blender setting to change, before gkrender
    spends time on its guides.
    """
    try:
        with open(path, "rb") as f:
            data = f.read(HEADER_LIMIT)
    except OSError as error:
        raise PipelineError(f"cannot read '{path}': {error.strerror}") from None
    if data[:4] != EXR_MAGIC:
        raise PipelineError(f"'{path}' is not an OpenEXR file; set Output Properties > "
                            "Output > File Format to OpenEXR MultiLayer and render again")
    try:
        return _parse_header(data, 8)
    except (struct.error, IndexError, ValueError):
        raise PipelineError(f"'{path}' has a damaged or truncated EXR header; "
                            "render the frame again") from None


def _parse_header(data, pos):
    channels, strings = [], {}
    while data[pos] != 0:
        name, pos = _cstring(data, pos)
        kind, pos = _cstring(data, pos)
        (size,) = struct.unpack_from("<i", data, pos)
        value = data[pos + 4:pos + 4 + size]
        if size < 0 or len(value) != size:
            raise ValueError("attribute runs past the data")
        pos += 4 + size
        if kind == "chlist":
            channels = _parse_channels(value)
        elif kind == "string":
            strings[name] = value.decode("utf-8", "replace")
    return {"channels": channels, "strings": strings}


def _parse_channels(value):
    names, pos = [], 0
    while value[pos] != 0:
        name, pos = _cstring(value, pos)
        names.append(name)
        pos += 16  # pixel type, pLinear + reserved, x and y sampling
    return names


def _cstring(data, pos):
    end = data.index(b"\0", pos)
    return data[pos:end].decode("utf-8", "replace"), end + 1


def check_cycles_render(path, view_layer, frame):
    """Refuses a frame gkdenoise could not denoise, naming what to change."""
    if not os.path.exists(path):
        raise PipelineError(f"frame {frame}: no render at '{path}'; render the frames "
                            "first (Render > Render Animation), or use Render & Denoise")
    channels = set(read_exr_header(path)["channels"])
    if f"{view_layer}.Combined.R" not in channels:
        raise PipelineError(
            f"'{path}' has no layer '{view_layer}.Combined': render it as "
            "OpenEXR MultiLayer (Output Properties > Output > File Format) with "
            f"the view layer '{view_layer}'")
    missing = [label for label, spellings in VOLUME_PASSES
               if not any(f"{view_layer}.{s}.R" in channels for s in spellings)]
    if missing:
        raise PipelineError(
            f"'{path}' lacks the {' and '.join(missing)} pass: enable View Layer "
            "Properties > Passes > Light > Volume (Direct and Indirect) and render again")


# --- running the programs ---------------------------------------------------

@dataclass
class Options:
    """What a run may change; the defaults are what the docs promise."""
    output_dir: str = ""
    guide_spp: int = DEFAULT_GUIDE_SPP
    keep_guides: bool = False
    object_name: str = ""


def guides_command(programs, files, view_layer, guide_spp):
    """gkrender's command for one frame's guides.

    Without -q: with stderr a pipe there is no progress bar, and its
    warnings are worth passing on.
    """
    command = [programs.gkrender, "--scene", files.scene, "--guides-only",
               "--layer-prefix", view_layer, "-o", files.guides]
    if guide_spp > 0:
        command += ["--spp", str(guide_spp)]
    return command


def denoise_command(programs, files):
    """gkdenoise's command for one frame (without -q, for its warnings: which
    filter it fell back to, a light layer that does not add up)."""
    return [programs.gkdenoise, files.beauty, files.guides, "--chappend",
            "--denoise", "-o", files.denoised]


def run_program(command, output):
    """Runs one program; its warnings back, its failure as a PipelineError.

    The message carries the first line the program wrote to stderr that is
    not a warning, which for gkrender and gkdenoise is the error itself, and
    the file it was making, so the user sees which frame and why in one line.
    """
    name = os.path.basename(command[0])
    try:
        result = subprocess.run(command, capture_output=True, text=True,
                                stdin=subprocess.DEVNULL)
    except OSError as error:
        raise PipelineError(f"could not run {name} ('{command[0]}'): {error.strerror}; "
                            "check its path in Preferences > Add-ons > gkdenoise") from None
    text = (result.stderr or "") + (result.stdout or "")
    if result.returncode != 0:
        raise PipelineError(f"{name} failed making '{output}' (exit {result.returncode}): "
                            f"{error_line(text) or 'no message'}", details=text)
    if not os.path.exists(output):
        raise PipelineError(f"{name} exited without writing '{output}'", details=text)
    return [line.strip() for line in text.splitlines() if "warning" in line.lower()]


def error_line(text):
    """The line that says what went wrong: the first one that is not a
    warning (a warning printed earlier is not the reason it failed)."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    for line in lines:
        if "warning" not in line.lower():
            return line
    return lines[0] if lines else ""


def render_guides(programs, files, view_layer, guide_spp):
    return run_program(guides_command(programs, files, view_layer, guide_spp),
                       files.guides)


def denoise(programs, files):
    return run_program(denoise_command(programs, files), files.denoised)


def remove_guides(files):
    try:
        os.remove(files.guides)
    except FileNotFoundError:
        pass
