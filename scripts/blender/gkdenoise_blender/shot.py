# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""Denoising a Cycles shot frame by frame: the steps that need Blender, not its UI.

For each frame: set it (the camera and the volume may be animated), render it
with Cycles if asked, export the scene as gkrender sees it at that frame,
render gkrender's guides for it and denoise the render with them. The
operators, the panel and the command line all drive one ShotJob, so a frame
denoised from the UI and one denoised on a farm are made the same way.
"""

import os
from dataclasses import dataclass

import bpy

from . import pipeline
from .export_scene import ExportError, find_volume, write_scene
from .pipeline import PipelineError

PASS_SETTINGS = (
    ("use_pass_volume_direct", "Volume Direct"),
    ("use_pass_volume_indirect", "Volume Indirect"),
)


# --- the render settings gkdenoise needs ------------------------------------

def rendered_view_layer(scene):
    """The one view layer that renders; gkdenoise reads one per file.

    Its name becomes gkrender's --layer-prefix, and Blender writes a layer
    'A.B' as channels 'A.B.Combined.R', which cannot be told from a view
    layer 'A' with a pass 'B'; so a dot is refused here with a new name to
    give, rather than by gkrender halfway through a shot.
    """
    layers = [layer for layer in scene.view_layers if layer.use]
    if not layers:
        raise PipelineError("no view layer renders: tick View Layer Properties > "
                            "Use for Rendering on one")
    if len(layers) > 1:
        names = ", ".join(f"'{layer.name}'" for layer in layers)
        raise PipelineError(f"{len(layers)} view layers render ({names}); gkdenoise "
                            "denoises one: untick Use for Rendering on the others")
    name = layers[0].name
    if "." in name:
        raise PipelineError(f"view layer '{name}' has a '.' in its name, which makes "
                            "its EXR layers ambiguous; rename it (for example "
                            f"'{name.replace('.', '_')}')")
    return layers[0]


def settings_problems(scene):
    """What stops a render of this scene from being denoised, each with its fix."""
    problems = []
    if scene.render.engine != "CYCLES":
        problems.append("Render Engine is not Cycles (Render Properties > Render Engine)")
    if scene.render.image_settings.file_format != "OPEN_EXR_MULTILAYER":
        problems.append("File Format is not OpenEXR MultiLayer (Output Properties > Output)")
    try:
        layer = rendered_view_layer(scene)
    except PipelineError as error:
        return problems + [str(error)]
    for setting, label in PASS_SETTINGS:
        if not getattr(layer.cycles, setting):
            problems.append(f"the {label} pass is off (View Layer Properties > Passes > "
                            "Light > Volume)")
    return problems


def fix_settings(scene):
    """Turns on what a denoisable render needs; returns what it changed.

    Only settings that add to the render change: the volume passes and the
    multilayer file format. The engine and the view layers are the user's
    choice, so a problem with them stays an error.
    """
    if scene.render.engine != "CYCLES":
        raise PipelineError(f"scene '{scene.name}' renders with {scene.render.engine}; "
                            "gkdenoise denoises Cycles renders (Render Properties > "
                            "Render Engine)")
    layer = rendered_view_layer(scene)
    changes = []
    settings = scene.render.image_settings
    if settings.file_format != "OPEN_EXR_MULTILAYER":
        changes.append(f"File Format {settings.file_format} -> OpenEXR MultiLayer")
        settings.file_format = "OPEN_EXR_MULTILAYER"
    for setting, label in PASS_SETTINGS:
        if not getattr(layer.cycles, setting):
            setattr(layer.cycles, setting, True)
            changes.append(f"enabled the {label} pass of view layer '{layer.name}'")
    return changes


def require_settings(scene):
    problems = settings_problems(scene)
    if problems:
        raise PipelineError("; ".join(problems) + " (the Set Up Passes button fixes "
                            "the passes and the format)")


# --- one shot ---------------------------------------------------------------

def beauty_path(scene, frame):
    """Where Blender writes (or wrote) the frame: Output Properties > Output."""
    return os.path.abspath(bpy.path.abspath(scene.render.frame_path(frame=frame)))


def scene_frames(scene):
    return list(range(scene.frame_start, scene.frame_end + 1, scene.frame_step))


@dataclass
class Step:
    """A step about to run: for a progress bar and a status line."""
    done: int
    total: int
    text: str


class ShotJob:
    """Denoises the frames of a scene; iterate steps() to run it.

    A generator, so the interactive operator can run one step per timer
    event and keep Blender's window alive, while the command line and
    execute() simply run it through. Each Step is yielded before its work,
    so the status shows what is running. The scene's frame is restored
    however the job ends (finished, failed or cancelled).
    """

    def __init__(self, scene, frames, programs, options, render=False):
        if not frames:
            raise PipelineError("no frames to denoise")
        self.scene = scene
        self.frames = list(frames)
        self.programs = programs
        self.options = options
        self.render = render
        self.view_layer = rendered_view_layer(scene).name
        self.check_exportable()
        self.changes = fix_settings(scene) if render else []
        if not render:
            require_settings(scene)
        self.steps_per_frame = 3 if render else 2
        self.total = len(self.frames) * self.steps_per_frame
        self.finished = []
        self.warnings = []

    def steps(self):
        original = self.scene.frame_current
        try:
            for index, frame in enumerate(self.frames):
                yield from self.frame_steps(frame, index * self.steps_per_frame)
            yield Step(self.total, self.total, f"denoised {len(self.finished)} frame(s)")
        finally:
            if self.scene.frame_current != original:
                self.scene.frame_set(original)

    def frame_steps(self, frame, done):
        files = pipeline.frame_files(frame, beauty_path(self.scene, frame),
                                     self.options.output_dir)
        self.scene.frame_set(frame)
        if self.render:
            yield Step(done, self.total, f"frame {frame}: rendering with Cycles")
            render_frame(self.scene, files)
            done += 1
        pipeline.check_cycles_render(files.beauty, self.view_layer, frame)
        yield Step(done, self.total, f"frame {frame}: gkrender's guides")
        self.export(files)
        self.warn_all(pipeline.render_guides(self.programs, files, self.view_layer,
                                             self.options.guide_spp))
        yield Step(done + 1, self.total, f"frame {frame}: denoising")
        self.warn_all(pipeline.denoise(self.programs, files))
        if not self.options.keep_guides:
            pipeline.remove_guides(files)
        self.finished.append(files)

    def run(self):
        """Runs every step (for scripts); returns the FrameFiles denoised."""
        for _ in self.steps():
            pass
        return self.finished

    def check_exportable(self):
        """Refuses a scene gkrender cannot see before any frame is rendered."""
        if self.scene.camera is None:
            raise PipelineError(f"scene '{self.scene.name}' has no camera (Scene "
                                "Properties > Camera)")
        try:
            find_volume(self.scene, self.options.object_name or None, warn=lambda _: None)
        except ExportError as error:
            raise PipelineError(str(error)) from None

    def export(self, files):
        try:
            write_scene(self.scene, files.scene, self.options.object_name or None,
                        warn=lambda message: self.warn(f"export_scene: warning: {message}"))
        except ExportError as error:
            raise PipelineError(str(error)) from None
        except OSError as error:
            raise PipelineError(f"cannot write '{files.scene}': {error.strerror}") from None

    def warn(self, message):
        """Keeps each warning once: the same one for every frame is one."""
        if message not in self.warnings:
            self.warnings.append(message)

    def warn_all(self, messages):
        for message in messages:
            self.warn(message)


def render_frame(scene, files):
    """Renders the current frame with Cycles and writes it where Render
    Animation would (a still render with write_still leaves the frame
    number out of a path without '#', so the file is written here)."""
    result = bpy.ops.render.render(scene=scene.name)
    if "FINISHED" not in result:
        raise PipelineError(f"frame {scene.frame_current}: the Cycles render was cancelled")
    save_render_result(scene, files.beauty)


def save_render_result(scene, path=None):
    """Writes the Render Result where Render Animation writes the current frame.

    The denoiser reads files; this is how a render that has only been shown
    (F12) reaches it, and that path is where a user looks for the frame.
    """
    image = bpy.data.images.get("Render Result")
    if image is None or image.type != "RENDER_RESULT":
        raise PipelineError("there is no Render Result: render a frame first (F12)")
    path = path or beauty_path(scene, scene.frame_current)
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        image.save_render(filepath=path, scene=scene)
    except (OSError, RuntimeError) as error:
        raise PipelineError(f"cannot save the Render Result to '{path}': {error}") from None
    if not os.path.exists(path):
        raise PipelineError(f"Blender wrote no file at '{path}' (Output Properties > Output)")
    return path
