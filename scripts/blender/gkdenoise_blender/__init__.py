# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""gkdenoise for Blender: denoise Cycles renders of VDB volumes in one step.

For each frame it exports the scene as gkrender reads it, renders gkrender's
noise-free guides for the same VDB and camera, and runs gkdenoise on the
Cycles render joined with them, writing <name>_denoised.exr beside Blender's
output (docs/blender.md).

A Blender 4.2 extension (blender_manifest.toml) that also loads as a legacy
add-on (bl_info), so studios on either install path get the same code.
"""

bl_info = {
    "name": "gkdenoise",
    "author": "the gkdenoise project",
    "version": (0, 1, 0),
    "blender": (4, 2, 0),
    "location": "Properties > Output > gkdenoise; Render menu",
    "description": "Denoise Cycles renders of VDB volumes with gkrender's guides",
    "category": "Render",
}


def _modules():
    """The UI modules, imported here rather than at the top so that the
    package's bpy-free parts (pipeline, cli --help) import without Blender."""
    from . import operators, preferences, properties, ui
    return (preferences, properties, operators, ui)


def register():
    import bpy
    for module in _modules():
        for cls in module.CLASSES:
            bpy.utils.register_class(cls)
        if hasattr(module, "register"):
            module.register()


def unregister():
    import bpy
    for module in reversed(_modules()):
        if hasattr(module, "unregister"):
            module.unregister()
        for cls in reversed(module.CLASSES):
            bpy.utils.unregister_class(cls)
