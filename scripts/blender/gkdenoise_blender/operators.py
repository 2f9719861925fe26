# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""The operators: set up the passes, denoise rendered frames (or render and
denoise them), and denoise the Render Result.

Interactively a job runs as a modal operator, one step per timer event, so
the window keeps redrawing the progress and Esc stops it between steps.
From a script or in the background, execute() runs it through. Expected
failures come back as one ERROR report naming the file and the fix (and, in
a script, as the RuntimeError bpy.ops raises for it), never as a traceback.
"""

import os
import sys

import bpy

from . import pipeline, preferences, properties, shot
from .pipeline import PipelineError


class GKDENOISE_OT_setup_passes(bpy.types.Operator):
    """Turns on what gkdenoise reads in a Cycles render, saying what changed."""
    bl_idname = "gkdenoise.setup_passes"
    bl_label = "Set Up Passes for gkdenoise"
    bl_description = ("Enable the Volume Direct and Indirect passes and OpenEXR "
                      "MultiLayer output, which gkdenoise reads")
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        try:
            changes = shot.fix_settings(context.scene)
        except PipelineError as error:
            self.report({"ERROR"}, f"gkdenoise: {error}")
            return {"CANCELLED"}
        self.report({"INFO"}, "gkdenoise: " + ("; ".join(changes) if changes
                                               else "the passes were already set up"))
        return {"FINISHED"}


class ShotOperator:
    """Runs a ShotJob: through in execute(), step by step when invoked."""

    def make_job(self, context):
        raise NotImplementedError

    def after_job(self, context, job):
        """What to do with the finished frames besides reporting them."""

    # --- execute: scripts, the background, the command line ---

    def execute(self, context):
        try:
            job = self.make_job(context)
        except PipelineError as error:
            return self.fail(error)
        self.report_changes(job)
        manager = context.window_manager
        manager.progress_begin(0, job.total)
        try:
            for step in job.steps():
                manager.progress_update(step.done)
                if bpy.app.background:
                    print(f"gkdenoise: {step.text} ({step.done}/{job.total})", flush=True)
        except PipelineError as error:
            return self.fail(error)
        finally:
            manager.progress_end()
        return self.succeed(context, job)

    # --- invoke + modal: the interactive UI ---

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        try:
            self._job = self.make_job(context)
        except PipelineError as error:
            return self.fail(error)
        self.report_changes(self._job)
        self._steps = self._job.steps()
        manager = context.window_manager
        manager.progress_begin(0, self._job.total)
        self._timer = manager.event_timer_add(0.05, window=context.window)
        manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            self._steps.close()  # restores the scene's frame
            self.stop(context)
            done = len(self._job.finished)
            self.report({"WARNING"}, f"gkdenoise: cancelled after {done} frame(s)")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            step = next(self._steps)
        except StopIteration:
            self.stop(context)
            return self.succeed(context, self._job)
        except PipelineError as error:
            self.stop(context)
            return self.fail(error)
        except Exception:
            self.stop(context)
            raise
        context.window_manager.progress_update(step.done)
        context.workspace.status_text_set(
            f"gkdenoise: {step.text} ({step.done}/{self._job.total}) - Esc to stop")
        return {"RUNNING_MODAL"}

    def stop(self, context):
        manager = context.window_manager
        if getattr(self, "_timer", None) is not None:
            manager.event_timer_remove(self._timer)
            self._timer = None
        manager.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    # --- reports ---

    def fail(self, error):
        if error.details:
            print(error.details, file=sys.stderr)
        self.report({"ERROR"}, f"gkdenoise: {error}")
        return {"CANCELLED"}

    def report_changes(self, job):
        """Says what Render & Denoise turned on, before it renders with it."""
        for change in job.changes:
            self.report({"INFO"}, f"gkdenoise: {change}")

    def succeed(self, context, job):
        if job.warnings:
            # Each names its source: export_scene, gkrender or gkdenoise.
            self.report({"WARNING"}, "; ".join(job.warnings))
        self.after_job(context, job)
        if job.finished:
            last = job.finished[-1].denoised
            self.report({"INFO"}, f"gkdenoise: denoised {len(job.finished)} frame(s) "
                                  f"into {os.path.dirname(last)} (last: "
                                  f"{os.path.basename(last)})")
        return {"FINISHED"}


class GKDENOISE_OT_denoise_frames(ShotOperator, bpy.types.Operator):
    """Denoises a frame range, rendering it first when `render` is set."""
    bl_idname = "gkdenoise.denoise_frames"
    bl_label = "Denoise Rendered Frames"
    bl_description = "Denoise the frames Blender rendered, with gkrender's guides for each"
    bl_options = {"REGISTER"}

    render: bpy.props.BoolProperty(
        name="Render First",
        description="Render each frame with Cycles first (turning on the Volume "
                    "passes and OpenEXR MultiLayer if they are off)",
        default=False, options={"SKIP_SAVE"},
    )
    frames: bpy.props.StringProperty(
        name="Frames",
        description="The frames, as gkrender spells them: 1-10, 1-10x2, 3,5,7. "
                    "Empty: the range in Output Properties > gkdenoise",
        default="", options={"SKIP_SAVE"},
    )

    @classmethod
    def description(cls, context, properties):
        if properties.render:
            return ("Render each frame with Cycles (turning on the Volume passes and "
                    "OpenEXR MultiLayer), then denoise it with gkrender's guides")
        return cls.bl_description

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def make_job(self, context):
        scene = context.scene
        programs = preferences.programs(context)
        frames = (pipeline.parse_frames(self.frames) if self.frames
                  else properties.settings_frames(scene))
        return shot.ShotJob(scene, frames, programs, properties.settings_options(scene),
                            render=self.render)


class GKDENOISE_OT_denoise_render_result(ShotOperator, bpy.types.Operator):
    """Denoises what F12 rendered: the Render Result is saved first, because
    gkrender and gkdenoise read files."""
    bl_idname = "gkdenoise.denoise_render_result"
    bl_label = "Denoise Render Result"
    bl_description = ("Save the Render Result to the output path and denoise it "
                      "with gkrender's guides")
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None and "Render Result" in bpy.data.images

    def make_job(self, context):
        scene = context.scene
        programs = preferences.programs(context)
        options = properties.settings_options(scene)
        shot.require_settings(scene)
        shot.save_render_result(scene)
        return shot.ShotJob(scene, [scene.frame_current], programs, options)

    def after_job(self, context, job):
        """Shows the result where the render was shown: the Render Result
        itself cannot be written from Python, so the denoised file is loaded
        as an image and put in the Image Editors that show the render."""
        if bpy.app.background or not job.finished:
            return
        image = load_image(job.finished[-1].denoised)
        for window in context.window_manager.windows:
            for area in window.screen.areas:
                space = area.spaces.active
                if area.type == "IMAGE_EDITOR" and space.image is not None \
                        and space.image.type == "RENDER_RESULT":
                    space.image = image
        self.report({"INFO"}, f"gkdenoise: showing '{image.name}' (Image Editor > "
                              "Browse Image switches back to the Render Result)")


def load_image(path):
    image = bpy.data.images.load(path, check_existing=True)
    image.reload()
    return image


CLASSES = (
    GKDENOISE_OT_setup_passes,
    GKDENOISE_OT_denoise_frames,
    GKDENOISE_OT_denoise_render_result,
)
