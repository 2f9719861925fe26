# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""Writes a gkrender scene file (docs/scene-format.md) from a Blender scene.

Run inside Blender:
    blender --background shot.blend --python scripts/blender/export_scene.py -- shot.json
or with the bpy module from PyPI (Blender 4.2 LTS):
    python scripts/blender/export_scene.py shot.blend shot.json [--object Cloud]

What it carries over: the scene camera (matrix_world, field of view and
sensor fit, resolution), one volume object (its VDB file for the current
frame, grid and matrix_world, and its material's density, colour and
anisotropy when they are plain values), sun lamps (direction and
irradiance) and a constant world colour, and Cycles' pixel filter. It says
what it cannot carry over (other lamp types, textured worlds) instead of
guessing.

The VDB is named relative to the scene file when it lies beside it or below
it (gkrender resolves such paths against the scene file), so a shot folder
moves between machines; elsewhere it is absolute.

So that gkrender's guides line up with the Cycles render, both must place
the VDB alike: Blender applies the object's matrix_world after the grid's
own transform, and so does gkrender's medium.transform.

This module lives in the gkdenoise Blender extension, which runs it for
every frame; scripts/blender/export_scene.py is a shim that runs it.
"""

import argparse
import json
import math
import os
import sys

import bpy

from .pipeline import path_for_scene_file

__all__ = ["ExportError", "export_scene", "write_scene", "main"]


class ExportError(Exception):
    """The scene cannot be exported as it is; the message says what to change.

    An exception rather than SystemExit, because inside Blender SystemExit
    would end the program the user is working in.
    """


def print_warning(message):
    print(f"export_scene: warning: {message}", file=sys.stderr)


def matrix_rows(matrix):
    return [[round(float(v), 9) for v in row] for row in matrix]


def export_camera(scene, warn):
    camera = scene.camera
    if camera is None:
        raise ExportError("export_scene: the scene has no camera (Scene > Camera)")
    data = camera.data
    if data.type != "PERSP":
        raise ExportError(f"export_scene: camera '{camera.name}' is {data.type}; "
                          "gkrender has a perspective camera only")
    render = scene.render
    scale = render.resolution_percentage / 100.0
    width = int(render.resolution_x * scale)
    height = int(render.resolution_y * scale)
    # Blender's sensor fit: Auto spans the longer axis with data.angle.
    fit = data.sensor_fit
    if fit == "AUTO":
        axis, angle = "longer", data.angle
    elif fit == "HORIZONTAL":
        axis, angle = "horizontal", data.angle_x
    else:
        axis, angle = "vertical", data.angle_y
    if abs(data.shift_x) > 1e-6 or abs(data.shift_y) > 1e-6:
        warn("camera lens shift is not exported; gkrender's camera has none")
    if render.pixel_aspect_x != render.pixel_aspect_y:
        warn("non-square pixels are not exported")
    return {
        "matrix": matrix_rows(camera.matrix_world),
        "fov": math.degrees(angle),
        "fov_axis": axis,
        "resolution": [width, height],
    }


def find_volume(scene, name, warn):
    volumes = [o for o in scene.objects if o.type == "VOLUME" and not o.hide_render]
    if name:
        volumes = [o for o in volumes if o.name == name]
        if not volumes:
            raise ExportError(f"export_scene: no rendered volume object '{name}'")
    if not volumes:
        raise ExportError("export_scene: the scene has no rendered volume object "
                          "(add one with Add > Volume > Import OpenVDB)")
    if len(volumes) > 1:
        warn(f"{len(volumes)} volume objects; exporting '{volumes[0].name}' "
             "(choose with --object)")
    return volumes[0]


def node_input(node, names):
    for name in names:
        if name in node.inputs and not node.inputs[name].is_linked:
            return node.inputs[name].default_value
    return None


def export_material(volume, medium, warn):
    """Density, albedo and anisotropy from a Principled Volume, when plain."""
    material = volume.active_material
    if material is None or not material.use_nodes:
        warn(f"volume '{volume.name}' has no node material; keeping gkrender's "
             "density_scale, albedo and g")
        return
    nodes = [n for n in material.node_tree.nodes if n.type == "PRINCIPLED_VOLUME"]
    if not nodes:
        warn(f"material '{material.name}' has no Principled Volume; keeping "
             "gkrender's density_scale, albedo and g")
        return
    node = nodes[0]
    density = node_input(node, ["Density"])
    colour = node_input(node, ["Color"])
    anisotropy = node_input(node, ["Anisotropy"])
    absorption = node_input(node, ["Absorption Color"])
    if density is not None:
        medium["density_scale"] = float(density)
    if colour is not None:
        medium["albedo"] = [float(c) for c in list(colour)[:3]]
    if anisotropy is not None:
        medium["g"] = float(anisotropy)
    if absorption is not None and any(float(c) > 0 for c in list(absorption)[:3]):
        warn("Principled Volume's Absorption Color is not exported; the albedo "
             "is its Color alone")


def half_voxel_shift(grids, grid_name):
    """Blender renders a VDB with its voxel centres half a voxel up from
    OpenVDB's (where index i is a voxel centre): measured on the cloud, the
    centroid of Cycles' alpha sits (+1.0, -0.85) px from gkrender's without
    this shift and within 0.16 px with it (docs/interop.md)."""
    from mathutils import Matrix, Vector
    by_name = {g.name: g for g in grids}
    if grid_name not in by_name:
        return Matrix.Identity(4)
    index_to_object = by_name[grid_name].matrix_object
    half = index_to_object @ Vector((0.5, 0.5, 0.5)) - index_to_object @ Vector((0, 0, 0))
    return Matrix.Translation(half)


def volume_file(volume, data):
    """The VDB the volume shows at the current frame, as an absolute path.

    A VDB sequence names a file per frame; Blender's evaluated copy knows
    which one the current frame loads, so each frame's export names its own.
    """
    if data.packed_file is not None:
        raise ExportError(f"export_scene: volume '{volume.name}' is packed into the "
                          ".blend; gkrender reads files: File > External Data > Unpack "
                          "Resources")
    path = data.filepath
    if data.is_sequence:
        evaluated = volume.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        path = evaluated.grids.frame_filepath or path
    path = os.path.abspath(bpy.path.abspath(path, library=data.library))
    if not data.filepath or not os.path.exists(path):
        raise ExportError(f"export_scene: volume '{volume.name}' has no VDB file on disk "
                          f"('{data.filepath}' -> '{path}')")
    return path


def loaded_grids(volume, data):
    """The grids of the frame being exported (a sequence's change per frame)."""
    if data.is_sequence:
        data = volume.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    if not (data.grids.is_loaded or data.grids.load()):
        return []
    return list(data.grids)


def export_medium(scene, name, scene_path, warn):
    volume = find_volume(scene, name, warn)
    data = volume.data
    path = volume_file(volume, data)
    grids = loaded_grids(volume, data)
    grid = "density"
    names = [g.name for g in grids]
    if names and grid not in names:
        grid = names[0]
        warn(f"no grid 'density' in {path}; exporting grid '{grid}'")
    medium = {
        "vdb": path_for_scene_file(path, scene_path) if scene_path else path,
        "grid": grid,
        "transform": {"matrix": matrix_rows(volume.matrix_world
                                            @ half_voxel_shift(grids, grid))},
    }
    export_material(volume, medium, warn)
    return medium


def export_lights(scene, warn):
    from mathutils import Vector
    lights = []
    for obj in scene.objects:
        if obj.type != "LIGHT" or obj.hide_render:
            continue
        light = obj.data
        if light.type != "SUN":
            warn(f"light '{obj.name}' is a {light.type} lamp; only suns are exported")
            continue
        # A sun shines down its local -Z; its strength is irradiance in W/m^2.
        direction = obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
        irradiance = [light.energy * c for c in light.color]
        lights.append({"type": "directional",
                       "direction": [float(v) for v in direction.normalized()],
                       "irradiance": irradiance})
    world = scene.world
    if world is not None and world.use_nodes:
        background = [n for n in world.node_tree.nodes if n.type == "BACKGROUND"]
        if background:
            colour = node_input(background[0], ["Color"])
            strength = node_input(background[0], ["Strength"])
            if colour is None or strength is None:
                warn("the world's colour is a texture; exporting no environment")
            else:
                lights.append({"type": "environment",
                               "radiance": [float(c) * strength for c in list(colour)[:3]]})
    return lights


def export_render(scene):
    settings = {"background": "transparent" if scene.render.film_transparent else "visible"}
    if scene.render.engine == "CYCLES":
        cycles = scene.cycles
        settings["spp"] = int(cycles.samples)
        settings["max_depth"] = int(cycles.volume_bounces) + 1
        # gkrender's pixel filters take Cycles' names and widths.
        filter_types = {"BOX": "box", "GAUSSIAN": "gaussian",
                        "BLACKMAN_HARRIS": "blackman-harris"}
        settings["pixel_filter"] = {"type": filter_types[cycles.pixel_filter_type],
                                    "width": float(cycles.filter_width)}
    return settings


def export_scene(scene, object_name=None, scene_path=None, warn=print_warning):
    """The scene at its current frame as a gkrender scene (a dict).

    Pass `scene_path`, where the file will be written, to name the VDB
    relative to it where it can be; without it the VDB path is absolute.
    `warn` receives each thing that could not be carried over.
    """
    # matrix_world is only current after the depsgraph has been evaluated.
    bpy.context.view_layer.update()
    return {
        "camera": export_camera(scene, warn),
        "medium": export_medium(scene, object_name, scene_path, warn),
        "lights": export_lights(scene, warn),
        "render": export_render(scene),
    }


def write_scene(scene, path, object_name=None, warn=print_warning):
    """Exports the scene to `path`, atomically (a killed job leaves no half file)."""
    description = export_scene(scene, object_name, path, warn)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    temporary = f"{path}.{os.getpid()}.tmp"
    with open(temporary, "w") as out:
        json.dump(description, out, indent=2)
    os.replace(temporary, path)
    return description


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    if bpy.app.binary_path and "--" in sys.argv:  # inside blender --python
        argv = sys.argv[sys.argv.index("--") + 1:]
        parser.add_argument("output")
    else:
        parser.add_argument("blend")
        parser.add_argument("output")
    parser.add_argument("--object", help="the volume object to export")
    args = parser.parse_args(argv)
    try:
        if getattr(args, "blend", None):
            bpy.ops.wm.open_mainfile(filepath=args.blend)
        write_scene(bpy.context.scene, args.output, args.object)
    except ExportError as error:
        raise SystemExit(str(error)) from None
    print(f"export_scene: wrote {args.output}")


if __name__ == "__main__":
    main(sys.argv[1:])
