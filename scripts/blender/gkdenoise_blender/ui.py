# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""The panel (Output Properties > gkdenoise) and the Render menu entries.

The panel says first whether the scene's renders can be denoised and, if
not, what to change, with the button that changes it; then where the
results will go, so nobody has to guess the file names.
"""

import os

import bpy

from . import pipeline, shot


class GKDENOISE_PT_output(bpy.types.Panel):
    bl_label = "gkdenoise"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "output"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        scene = context.scene
        layout = self.layout
        draw_readiness(layout, scene)
        draw_settings(layout, scene.gkdenoise)
        column = layout.column(align=True)
        column.operator("gkdenoise.denoise_frames", icon="RENDER_RESULT").render = False
        column.operator("gkdenoise.denoise_frames", text="Render & Denoise Frames",
                        icon="RENDER_ANIMATION").render = True
        column.operator("gkdenoise.denoise_render_result", icon="IMAGE")
        draw_destination(layout, scene)


def draw_readiness(layout, scene):
    problems = shot.settings_problems(scene)
    box = layout.box()
    if not problems:
        box.label(text="Ready: Cycles, OpenEXR MultiLayer, volume passes", icon="CHECKMARK")
        return
    column = box.column(align=True)
    column.alert = True
    for problem in problems:
        column.label(text=problem, icon="ERROR")
    box.operator("gkdenoise.setup_passes", icon="MODIFIER")


def draw_settings(layout, settings):
    layout.use_property_split = True
    layout.use_property_decorate = False
    column = layout.column()
    column.prop(settings, "use_scene_range")
    if not settings.use_scene_range:
        row = column.row(align=True)
        row.prop(settings, "frame_start")
        row.prop(settings, "frame_end")
    column.prop(settings, "output_dir")
    column.prop(settings, "volume_object")
    column.prop(settings, "guide_spp")
    column.prop(settings, "keep_guides")


def draw_destination(layout, scene):
    settings = scene.gkdenoise
    output_dir = bpy.path.abspath(settings.output_dir) if settings.output_dir else ""
    files = pipeline.frame_files(scene.frame_current,
                                 shot.beauty_path(scene, scene.frame_current), output_dir)
    column = layout.column(align=True)
    column.label(text=f"Writes {os.path.basename(files.denoised)}", icon="FILE_IMAGE")
    column.label(text=f"in {os.path.dirname(files.denoised)}")


def draw_render_menu(self, context):
    layout = self.layout
    layout.separator()
    layout.operator("gkdenoise.denoise_render_result", icon="IMAGE")
    layout.operator("gkdenoise.denoise_frames", icon="RENDER_RESULT").render = False
    layout.operator("gkdenoise.denoise_frames", text="Render & Denoise Frames",
                    icon="RENDER_ANIMATION").render = True


def register():
    bpy.types.TOPBAR_MT_render.append(draw_render_menu)


def unregister():
    bpy.types.TOPBAR_MT_render.remove(draw_render_menu)


CLASSES = (GKDENOISE_PT_output,)
