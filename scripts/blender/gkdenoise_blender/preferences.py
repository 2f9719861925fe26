# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""Add-on preferences: where gkrender and gkdenoise are.

Empty fields mean "find it": $GKDENOISE_BIN_DIR, then PATH, so a studio that
installs both programs on PATH (or sets the variable in its launcher) needs
no per-user setup. The panel shows which file each lookup found, so a wrong
install is seen before a render, not after it.
"""

import bpy

from . import pipeline


class GKDenoisePreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    gkrender_path: bpy.props.StringProperty(
        name="gkrender",
        description="The gkrender program, or the folder that holds it. Empty: "
                    f"${pipeline.BIN_DIR_ENV}, then PATH",
        subtype="FILE_PATH",
    )
    gkdenoise_path: bpy.props.StringProperty(
        name="gkdenoise",
        description="The gkdenoise program, or the folder that holds it. Empty: "
                    f"${pipeline.BIN_DIR_ENV}, then PATH",
        subtype="FILE_PATH",
    )

    def draw(self, context):
        layout = self.layout
        for name in pipeline.PROGRAM_NAMES:
            column = layout.column(align=True)
            column.prop(self, f"{name}_path")
            try:
                found = pipeline.find_program(name, configured_path(self, name))
                column.label(text=f"Uses {found}", icon="CHECKMARK")
            except pipeline.PipelineError as error:
                column.alert = True
                column.label(text=str(error), icon="ERROR")


def configured_path(preferences, name):
    value = getattr(preferences, f"{name}_path", "") if preferences else ""
    return bpy.path.abspath(value) if value else ""


def addon_preferences(context):
    """The add-on's preferences, or None when its module was registered by
    hand (a test, a script) rather than enabled as an add-on."""
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def programs(context):
    """The two programs, or a PipelineError that says how to point at them."""
    preferences = addon_preferences(context)
    return pipeline.find_programs(configured_path(preferences, "gkrender"),
                                  configured_path(preferences, "gkdenoise"))


CLASSES = (GKDenoisePreferences,)
