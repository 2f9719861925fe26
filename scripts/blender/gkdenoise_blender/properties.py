# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""The per-scene settings of the panel (scene.gkdenoise), saved in the .blend.

They belong to the shot rather than to the user: the frames to denoise, where
the results go, and how many samples gkrender's guides take. The command
line does not read them (a farm's Blender may not have the add-on enabled);
it takes the same choices as arguments.
"""

import bpy

from . import pipeline


class GKDenoiseSceneSettings(bpy.types.PropertyGroup):
    use_scene_range: bpy.props.BoolProperty(
        name="Scene Frame Range",
        description="Denoise the scene's frame range (Output Properties > Frame Range); "
                    "off: the range below",
        default=True,
    )
    frame_start: bpy.props.IntProperty(name="Start", default=1, min=0)
    frame_end: bpy.props.IntProperty(name="End", default=1, min=0)
    output_dir: bpy.props.StringProperty(
        name="Output Folder",
        description="Where the denoised frames go. Empty: beside Blender's output "
                    "(Output Properties > Output)",
        subtype="DIR_PATH",
    )
    guide_spp: bpy.props.IntProperty(
        name="Guide Samples",
        description="Samples per pixel of gkrender's guides (mask, gradient, depth); "
                    "0: the scene's Cycles samples",
        default=pipeline.DEFAULT_GUIDE_SPP, min=0, soft_max=256,
    )
    keep_guides: bpy.props.BoolProperty(
        name="Keep Guides",
        description="Keep gkrender's guide EXRs in the gkdenoise folder beside the "
                    "results (the scene files are always kept)",
        default=False,
    )
    # No poll= to offer volumes only: with one, bpy 4.2 from PyPI crashes
    # at exit (even after unregistering); a non-volume is refused when run.
    volume_object: bpy.props.PointerProperty(
        name="Volume",
        description="The volume object gkrender renders guides for. Empty: the "
                    "scene's first rendered volume",
        type=bpy.types.Object,
    )


def settings_frames(scene):
    settings = scene.gkdenoise
    if settings.use_scene_range:
        return list(range(scene.frame_start, scene.frame_end + 1, scene.frame_step))
    if settings.frame_end < settings.frame_start:
        raise pipeline.PipelineError(
            f"the gkdenoise frame range {settings.frame_start}-{settings.frame_end} "
            "runs backwards (Output Properties > gkdenoise)")
    return list(range(settings.frame_start, settings.frame_end + 1))


def settings_options(scene):
    settings = scene.gkdenoise
    return pipeline.Options(
        output_dir=bpy.path.abspath(settings.output_dir) if settings.output_dir else "",
        guide_spp=settings.guide_spp,
        keep_guides=settings.keep_guides,
        object_name=settings.volume_object.name if settings.volume_object else "",
    )


def register():
    bpy.types.Scene.gkdenoise = bpy.props.PointerProperty(type=GKDenoiseSceneSettings)


def unregister():
    del bpy.types.Scene.gkdenoise


CLASSES = (GKDenoiseSceneSettings,)
