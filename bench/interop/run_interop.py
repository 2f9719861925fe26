"""gkdenoise on Blender Cycles renders: the proof of bench/interop (docs/interop.md).

Builds a Blender scene around testdata/cloud.vdb (placed with a rotation, a
scale and an offset, seen by a 4:3 camera with Blender's sensor fit), renders
it in Cycles (bpy 4.2 from PyPI) at 16 and 64 spp, with Cycles' own OIDN, and
a high-spp reference; exports the scene with scripts/blender/export_scene.py;
renders gkrender's guides for it; joins and denoises with every filter; and
prints the Lab RMS (paper eq. 3) of each against the reference. It also
checks the alignment of gkrender's mask with Cycles' alpha.

    python -m venv .venv-interop && .venv-interop/bin/pip install -r bench/interop/requirements.txt
    .venv-interop/bin/python bench/interop/run_interop.py [--quick]

Results go to out/interop/ (EXRs, results.json, a PNG panel).
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np
import OpenEXR

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts", "blender"))

import bpy  # noqa: E402
from mathutils import Euler, Vector  # noqa: E402

import export_scene  # noqa: E402

GKRENDER = os.path.join(ROOT, "build", "bin", "gkrender")
GKDENOISE = os.path.join(ROOT, "build", "bin", "gkdenoise")
FILTERS = ["volume", "gradient", "trilateral", "extbilateral", "bilateral"]


def build_scene(width, height, pixel_filter=("BOX", 1.0)):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.cycles.pixel_filter_type, scene.cycles.filter_width = pixel_filter
    scene.cycles.volume_bounces = 64
    scene.cycles.max_bounces = 64
    scene.cycles.transparent_max_bounces = 64
    scene.cycles.use_adaptive_sampling = False
    scene.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"
    scene.view_settings.view_transform = "Standard"
    layer = scene.view_layers[0]
    layer.cycles.use_pass_volume_direct = True
    layer.cycles.use_pass_volume_indirect = True

    # The cloud, stood up (the VDB is modelled Y-up, Blender is Z-up),
    # enlarged and moved: the exporter must carry all of it.
    volume = bpy.data.volumes.new("Cloud")
    volume.filepath = os.path.join(ROOT, "testdata", "cloud.vdb")
    cloud = bpy.data.objects.new("Cloud", volume)
    scene.collection.objects.link(cloud)
    cloud.rotation_euler = Euler((math.radians(90), 0, math.radians(20)), "XYZ")
    cloud.scale = (1.2, 1.2, 1.2)
    cloud.location = (0.1, 0.0, 0.2)
    material = bpy.data.materials.new("CloudVolume")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    principled = nodes.new("ShaderNodeVolumePrincipled")
    principled.inputs["Density"].default_value = 40.0 / 1.2  # same optical depth as Cloud
    principled.inputs["Color"].default_value = (0.95, 0.95, 0.95, 1)
    principled.inputs["Anisotropy"].default_value = 0.6
    principled.inputs["Absorption Color"].default_value = (0, 0, 0, 1)
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(principled.outputs["Volume"], output.inputs["Volume"])
    volume.materials.append(material)

    sun_data = bpy.data.lights.new("Sun", "SUN")
    sun_data.energy = 3.0
    sun_data.color = (1.0, 0.967, 0.9)
    sun_data.angle = 0.0
    sun = bpy.data.objects.new("Sun", sun_data)
    scene.collection.objects.link(sun)
    sun.rotation_euler = Vector((-0.5, 0.3, -1.0)).to_track_quat("-Z", "Y").to_euler()

    world = bpy.data.worlds.new("Sky")
    world.use_nodes = True
    background = world.node_tree.nodes["Background"]
    background.inputs["Color"].default_value = (0.25, 0.3, 0.4, 1)
    background.inputs["Strength"].default_value = 1.0
    scene.world = world

    camera_data = bpy.data.cameras.new("Camera")
    camera_data.sensor_fit = "AUTO"
    camera_data.angle = math.radians(50)
    camera = bpy.data.objects.new("Camera", camera_data)
    scene.collection.objects.link(camera)
    camera.location = (0.3, -3.4, 0.5)
    camera.rotation_euler = (Vector((0.1, 0, 0.2)) - camera.location).to_track_quat(
        "-Z", "Y").to_euler()
    scene.camera = camera
    return scene


def render_cycles(scene, spp, path, seed, denoise=False):
    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.cycles.use_denoising = denoise
    if denoise:
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
        scene.cycles.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    scene.render.filepath = path
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - start


def read_layer(path, layer, channels="RGB"):
    exr = OpenEXR.InputFile(path)
    window = exr.header()["dataWindow"]
    w, h = window.max.x - window.min.x + 1, window.max.y - window.min.y + 1
    names = [f"{layer}.{c}" if layer else c for c in channels]
    planes = [np.frombuffer(exr.channel(n), dtype=np.float32).reshape(h, w) for n in names]
    return np.stack(planes, axis=-1)


def run(command):
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{result.stdout}{result.stderr}")
    return result.stdout + result.stderr


def rms_lab(image, reference, layer="ViewLayer.Combined"):
    text = run([GKDENOISE, image, reference, f"--rmslab:layer={layer}"])
    return float(re.search(r":\s*([0-9.eE+-]+)\s*$", text.strip()).group(1))


def rms_lab_of_mean(halves, reference, out, spp):
    """The error of the two half renders averaged, without denoising."""
    mean = os.path.join(out, f"cycles_{spp}_halves_mean.exr")
    run([GKDENOISE, "-q", halves[0], halves[1], "--halves", "-o", mean])
    return rms_lab(mean, reference)


def centroid_offset(image, reference):
    """Where `image`'s mass centre lies from `reference`'s, in pixels (x, y)."""
    h, w = image.shape
    yy, xx = np.mgrid[0:h, 0:w]
    def centre(a):
        return np.array([(a * xx).sum(), (a * yy).sum()]) / a.sum()
    return [float(v) for v in centre(image) - centre(reference)]


def alignment(mask, alpha, max_shift=2):
    """Mean |mask - alpha| at each shift; the best shift should be (0, 0)."""
    h, w = mask.shape
    m = max_shift
    scores = {}
    for dy in range(-m, m + 1):
        for dx in range(-m, m + 1):
            a = alpha[m + dy:h - m + dy, m + dx:w - m + dx]
            scores[(dx, dy)] = float(np.mean(np.abs(mask[m:h - m, m:w - m] - a)))
    return scores[(0, 0)], min(scores, key=scores.get)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small and few samples")
    parser.add_argument("--pixel-filter", default="BOX:1",
                        help="Cycles' pixel filter TYPE:WIDTH (BOX, GAUSSIAN, "
                        "BLACKMAN_HARRIS; Cycles' default is BLACKMAN_HARRIS:1.5); the "
                        "exporter carries it over to gkrender")
    args = parser.parse_args()
    filter_type, filter_width = args.pixel_filter.split(":")
    pixel_filter = (filter_type, float(filter_width))
    width, height = (96, 72) if args.quick else (240, 180)
    spps = [16] if args.quick else [16, 64]
    ref_spp = 256 if args.quick else 2048
    out = os.path.join(ROOT, "out", "interop")
    if pixel_filter != ("BOX", 1.0):
        out = os.path.join(out, f"{filter_type.lower()}_{filter_width}")
    os.makedirs(out, exist_ok=True)

    scene = build_scene(width, height, pixel_filter)
    scene_json = os.path.join(out, "cloud_from_blender.json")
    with open(scene_json, "w") as f:
        json.dump(export_scene.export_scene(scene), f, indent=2)

    timings, results = {}, {}
    ref = os.path.join(out, f"cycles_ref_{ref_spp}.exr")
    if not os.path.exists(ref):
        timings["reference"] = render_cycles(scene, ref_spp, ref, seed=99)
    guides = os.path.join(out, "guides.exr")
    run([GKRENDER, "--scene", scene_json, "--guides-only", "--layer-prefix", "ViewLayer",
         "--spp", "16", "-q", "-o", guides])
    # The alignment: gkrender's mask against Cycles' alpha of the same VDB.
    mask = read_layer(guides, "ViewLayer.mask", "Y")[..., 0]
    alpha = read_layer(ref, "ViewLayer.Combined", "A")[..., 0]
    mad, best = alignment(mask, alpha)
    results["alignment"] = {"mean_abs_mask_minus_alpha": mad, "best_shift": best,
                            "centroid_offset_px": centroid_offset(mask, alpha)}
    if pixel_filter != ("BOX", 1.0):
        # The same guides with gkrender's default 1-pixel box: what carrying
        # the pixel filter over buys.
        with open(scene_json) as f:
            boxed = json.load(f)
        boxed["render"]["pixel_filter"] = {"type": "box", "width": 1.0}
        boxed_json = os.path.join(out, "cloud_from_blender_box.json")
        with open(boxed_json, "w") as f:
            json.dump(boxed, f, indent=2)
        boxed_guides = os.path.join(out, "guides_box.exr")
        run([GKRENDER, "--scene", boxed_json, "--guides-only", "--layer-prefix",
             "ViewLayer", "--spp", "16", "-q", "-o", boxed_guides])
        box_mask = read_layer(boxed_guides, "ViewLayer.mask", "Y")[..., 0]
        box_mad, box_best = alignment(box_mask, alpha)
        results["alignment, guides with a 1-pixel box instead"] = {
            "mean_abs_mask_minus_alpha": box_mad, "best_shift": box_best}
    # An independent renderer: gkrender's own render of the exported scene,
    # its alpha (1 - transmittance, as Cycles') and its colour.
    own = os.path.join(out, "gkrender_ref.exr")
    run([GKRENDER, "--scene", scene_json, "--spp", str(min(ref_spp, 1024)), "--no-guides",
         "-q", "-o", own])
    renamed = os.path.join(out, "gkrender_ref_as_cycles.exr")
    run([GKDENOISE, own, "--ch", ",".join(f"ViewLayer.Combined.{c}={c}" for c in "RGBA"),
         "-o", renamed])
    own_alpha = read_layer(own, "", "A")[..., 0]
    own_mad, own_best = alignment(own_alpha, alpha)
    results["gkrender vs cycles"] = {
        "mean_abs_alpha_difference": own_mad,
        "best_shift": own_best,
        "alpha_centroid_offset_px": centroid_offset(own_alpha, alpha),
        "rms_lab": rms_lab(renamed, ref),
    }

    for spp in spps:
        noisy = os.path.join(out, f"cycles_{spp}.exr")
        oidn = os.path.join(out, f"cycles_{spp}_oidn.exr")
        timings[f"cycles_{spp}"] = render_cycles(scene, spp, noisy, seed=spp)
        timings[f"cycles_{spp}_oidn"] = render_cycles(scene, spp, oidn, seed=spp,
                                                      denoise=True)
        row = {"cycles noisy": rms_lab(noisy, ref), "cycles + OIDN": rms_lab(oidn, ref)}
        # The same samples as two renders of half as many, different seeds:
        # the half buffers the volume filter needs.
        halves = [os.path.join(out, f"cycles_{spp // 2}_seed{k}.exr") for k in (1, 2)]
        for k, path in enumerate(halves):
            timings[f"cycles_{spp // 2}_seed{k + 1}"] = render_cycles(
                scene, spp // 2, path, seed=1000 * (k + 1) + spp)
        dst = os.path.join(out, f"cycles_{spp}_halves_volume.exr")
        start = time.perf_counter()
        run([GKDENOISE, "-q", halves[0], halves[1], "--halves", guides, "--chappend",
             "--denoise", "-o", dst])
        timings[f"gkdenoise_{spp}_halves_volume"] = time.perf_counter() - start
        row["two half renders: mean"] = rms_lab_of_mean(halves, ref, out, spp)
        row["two half renders: gkdenoise volume"] = rms_lab(dst, ref)
        for name in ["default"] + FILTERS:
            dst = os.path.join(out, f"cycles_{spp}_{name}.exr")
            denoise = "--denoise" if name == "default" else f"--denoise:filter={name}"
            start = time.perf_counter()
            done = subprocess.run([GKDENOISE, noisy, guides, "--chappend", denoise, "-o",
                                   dst], capture_output=True, text=True)
            timings[f"gkdenoise_{spp}_{name}"] = time.perf_counter() - start
            if done.returncode != 0:  # volume needs half buffers Cycles does not write
                row[f"gkdenoise {name}"] = "refused: " + done.stderr.splitlines()[0]
                continue
            row[f"gkdenoise {name}"] = rms_lab(dst, ref)
        results[f"{spp} spp"] = row

    results["timings_s"] = timings
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(results, f, indent=2)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
