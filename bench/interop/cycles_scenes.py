# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The Cycles scenes of bench/interop: three VDB media, rendered as a Blender
user renders them, with Cycles' default pixel filter (Blackman-Harris 1.5 px)
and film (opaque: the world is seen through and around the medium).

What differs from a new Blender scene's defaults, and why:
- the sample count is fixed and adaptive sampling is off, so that "16 spp"
  means 16 samples in every pixel;
- volume bounces are raised to 64 (and the total to 64), since with
  Cycles' default of 0 a cloud has no multiple scattering at all;
- the Volume Direct and Volume Indirect passes are on, and the output is a
  32-bit multilayer EXR, as gkdenoise's Cycles preset needs.

Each scene places its VDB with a rotation, a scale and an offset, and sees
it through a 4:3 camera with Blender's sensor fit, so that the exporter
(scripts/blender/export_scene.py) has a transform to carry over.
"""

import math
import os

import bpy
from mathutils import Euler, Vector

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# name: the VDB, its placement, its Principled Volume, the camera.
SCENES = {
    "cloud": {
        "vdb": os.path.join(ROOT, "testdata", "cloud.vdb"),
        "rotation": (90, 0, 20), "scale": 1.2, "location": (0.1, 0.0, 0.2),
        "density": 40.0 / 1.2, "color": 0.95, "anisotropy": 0.6,
        "camera": (0.3, -3.4, 0.5), "target": (0.1, 0.0, 0.2), "angle": 50,
    },
    "smoke": {
        "vdb": os.path.join(ROOT, "testdata", "smoke.vdb"),
        "rotation": (90, 0, -15), "scale": 1.0, "location": (0.0, 0.0, 0.0),
        "density": 60.0, "color": 0.85, "anisotropy": 0.4,
        "camera": (0.2, -3.3, 0.3), "target": (0.0, 0.0, 0.0), "angle": 50,
    },
    # Made by bench/interop/make_wisps.py (it needs Debian's python3-openvdb).
    "wisps": {
        "vdb": None,
        "rotation": (90, 0, 10), "scale": 1.1, "location": (0.0, 0.0, 0.1),
        "density": 90.0, "color": 0.9, "anisotropy": 0.5,
        "camera": (0.0, -3.0, 0.4), "target": (0.0, 0.0, 0.1), "angle": 42,
    },
}

SUN_DIRECTION = (-0.5, 0.3, -1.0)
SUN_STRENGTH = 3.0
SUN_COLOR = (1.0, 0.967, 0.9)
SKY = (0.25, 0.3, 0.4)


def configure_render(scene, width, height):
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.cycles.volume_bounces = 64
    scene.cycles.max_bounces = 64
    scene.cycles.use_adaptive_sampling = False
    scene.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"
    scene.view_settings.view_transform = "Standard"
    layer = scene.view_layers[0]
    layer.cycles.use_pass_volume_direct = True
    layer.cycles.use_pass_volume_indirect = True


def add_volume(scene, desc, vdb_path):
    volume = bpy.data.volumes.new("Medium")
    volume.filepath = vdb_path
    medium = bpy.data.objects.new("Medium", volume)
    scene.collection.objects.link(medium)
    medium.rotation_euler = Euler([math.radians(a) for a in desc["rotation"]], "XYZ")
    medium.scale = (desc["scale"],) * 3
    medium.location = desc["location"]
    material = bpy.data.materials.new("MediumVolume")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    principled = nodes.new("ShaderNodeVolumePrincipled")
    principled.inputs["Density"].default_value = desc["density"]
    principled.inputs["Color"].default_value = (desc["color"],) * 3 + (1,)
    principled.inputs["Anisotropy"].default_value = desc["anisotropy"]
    principled.inputs["Absorption Color"].default_value = (0, 0, 0, 1)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(principled.outputs["Volume"], output.inputs["Volume"])
    volume.materials.append(material)


def add_lights(scene):
    sun_data = bpy.data.lights.new("Sun", "SUN")
    sun_data.energy = SUN_STRENGTH
    sun_data.color = SUN_COLOR
    sun_data.angle = 0.0
    sun = bpy.data.objects.new("Sun", sun_data)
    scene.collection.objects.link(sun)
    sun.rotation_euler = Vector(SUN_DIRECTION).to_track_quat("-Z", "Y").to_euler()
    world = bpy.data.worlds.new("Sky")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = SKY + (1,)
    background.inputs["Strength"].default_value = 1.0
    scene.world = world


def add_camera(scene, desc):
    camera_data = bpy.data.cameras.new("Camera")
    camera_data.sensor_fit = "AUTO"
    camera_data.angle = math.radians(desc["angle"])
    camera = bpy.data.objects.new("Camera", camera_data)
    scene.collection.objects.link(camera)
    camera.location = desc["camera"]
    camera.rotation_euler = (Vector(desc["target"]) - camera.location).to_track_quat(
        "-Z", "Y").to_euler()
    scene.camera = camera


def build_scene(name, width, height, vdb_path=None):
    """A fresh Blender scene of `name` at width x height; `vdb_path`
    overrides the scene's VDB (the wisps have none in testdata)."""
    desc = SCENES[name]
    vdb_path = vdb_path or desc["vdb"]
    if not vdb_path or not os.path.exists(vdb_path):
        raise SystemExit(f"cycles_scenes: scene '{name}' has no VDB at '{vdb_path}'")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    configure_render(scene, width, height)
    add_volume(scene, desc, vdb_path)
    add_lights(scene)
    add_camera(scene, desc)
    return scene
