# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Shared helpers for the Mitsuba 3 cross-check and the render benchmark.

Builds the Mitsuba 3 scene dict that corresponds one-to-one to a gkrender scene
JSON (docs/mitsuba-mapping.md), converts the grid with vdb_to_vol.py, runs
gkrender, and reads EXRs. Runs under the Mitsuba venv's python; the grid
conversion runs under /usr/bin/python3 (Debian's python3-openvdb).
"""
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DEFAULT_GKRENDER = os.path.join(ROOT, "build-mitsuba", "bin", "gkrender")
SYSTEM_PYTHON = "/usr/bin/python3"
LLVM_CANDIDATES = [
    "/usr/lib/llvm-19/lib/libLLVM.so.1",
    "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1",
    "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
]


def setup_llvm_env():
    """DRJIT_LIBLLVM_PATH must be set before drjit is imported."""
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for path in LLVM_CANDIDATES:
        if os.path.exists(path):
            os.environ["DRJIT_LIBLLVM_PATH"] = path
            return path
    return None


def import_mitsuba(variant):
    if variant.startswith("llvm"):
        if not setup_llvm_env():
            sys.exit("libLLVM 19 not found: apt-get install -y libllvm19")
    import mitsuba as mi  # noqa: E402

    mi.set_variant(variant)
    return mi


def load_scene_json(path):
    with open(path) as f:
        return json.load(f)


def write_scene_json(scene, path):
    with open(path, "w") as f:
        json.dump(scene, f, indent=2)


def export_builtin(gkrender, name, vdb_path):
    """The built-in scene's grid as an OpenVDB file, via gkrender --write-vdb."""
    subprocess.run([gkrender, "--scene", name, "--write-vdb", vdb_path, "-q"], check=True)


def convert_grid(vdb_path, vol_path, grid="density"):
    """Returns the placement info written by vdb_to_vol.py."""
    info_path = vol_path + ".json"
    subprocess.run([SYSTEM_PYTHON, os.path.join(HERE, "vdb_to_vol.py"), vdb_path,
                    vol_path, "--grid", grid, "--json", info_path],
                   check=True, stdout=subprocess.DEVNULL)
    with open(info_path) as f:
        return json.load(f)


def builtin_cloud_scene(vdb_path, res=128, spp=64, density_scale=40.0, max_depth=1000,
                        seed=1):
    """The built-in `cloud` (procedural_scenes.cpp) written as a scene file."""
    return {
        "camera": {"position": [0, 0.3, 3.2], "target": [0, 0, 0], "up": [0, 1, 0],
                   "fov": 40, "resolution": [res, res]},
        "medium": {"vdb": os.path.abspath(vdb_path), "grid": "density",
                   "density_scale": density_scale, "albedo": [0.95, 0.95, 0.95],
                   "g": 0.6},
        "lights": [
            {"type": "directional", "direction": [-0.5, -1, -0.3],
             "irradiance": [3.0, 2.9, 2.7]},
            {"type": "environment", "radiance": [0.25, 0.3, 0.4]},
        ],
        "render": {"spp": spp, "max_depth": max_depth, "seed": seed,
                   "background": "visible"},
    }


def _rgb(v):
    if isinstance(v, (int, float)):
        v = [v, v, v]
    return [float(x) for x in v]


def mitsuba_dict(mi, scene, vol_path, placement, rr_depth=None, majorant_note=None):
    """The Mitsuba 3 scene dict that mirrors a gkrender scene JSON.

    The mapping (docs/mitsuba-mapping.md):
      camera.position/target/up -> perspective.to_world = look_at(...)
      camera.fov                -> perspective.fov, fov_axis = "smaller"
      camera.resolution         -> hdrfilm width/height, rfilter box
      medium.vdb/grid           -> gridvolume (voxel-centred .vol) placed by to_world
      medium.density_scale      -> heterogeneous.scale
      medium.albedo             -> heterogeneous.albedo (constant RGB volume)
      medium.g                  -> hg.g
      directional               -> directional.direction / irradiance
      environment               -> constant.radiance
      render.max_depth (N scatterings) -> volpath.max_depth = N + 1
      render.background visible/transparent -> hide_emitters false/true
    """
    T = mi.ScalarTransform4f
    cam = scene["camera"]
    med = scene["medium"]
    rnd = scene.get("render", {})
    width, height = cam["resolution"]
    d = {
        "type": "scene",
        "integrator": {
            "type": "volpath",
            "max_depth": int(rnd.get("max_depth", 1000)) + 1,
            "hide_emitters": rnd.get("background", "visible") == "transparent",
        },
        "sensor": {
            "type": "perspective",
            "fov": float(cam["fov"]),
            "fov_axis": "smaller",
            "to_world": T().look_at(origin=cam["position"], target=cam["target"],
                                    up=cam["up"]),
            "film": {"type": "hdrfilm", "width": int(width), "height": int(height),
                     "pixel_format": "rgb", "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": int(rnd.get("spp", 64))},
        },
        "medium_box": {
            "type": "cube",
            "to_world": T(np.array(placement["cube_to_world"])),
            "bsdf": {"type": "null"},
            "interior": {
                "type": "heterogeneous",
                "sigma_t": {"type": "gridvolume", "filename": vol_path,
                            "filter_type": "trilinear", "wrap_mode": "clamp",
                            "to_world": T(np.array(placement["gridvolume_to_world"]))},
                "scale": float(med.get("density_scale", 40)),
                "albedo": {"type": "constvolume",
                           "value": {"type": "rgb", "value": _rgb(med.get("albedo", 0.95))}},
                "phase": {"type": "hg", "g": float(med.get("g", 0.6))},
                "sample_emitters": True,
                # sigma_t is grey: lets volpath skip the spectral-MIS branch.
                "has_spectral_extinction": False,
            },
        },
    }
    if rr_depth is not None:
        d["integrator"]["rr_depth"] = int(rr_depth)
    for i, light in enumerate(scene.get("lights", [])):
        if light["type"] == "directional":
            d[f"light{i}"] = {"type": "directional",
                              "direction": [float(x) for x in light["direction"]],
                              "irradiance": {"type": "rgb",
                                             "value": _rgb(light["irradiance"])}}
        elif light["type"] == "environment":
            d[f"light{i}"] = {"type": "constant",
                              "radiance": {"type": "rgb", "value": _rgb(light["radiance"])}}
        else:
            raise ValueError(f"light type {light['type']} has no mapping")
    return d


PATHS_RE = re.compile(r"in ([0-9.]+)s \(([0-9.]+) camera paths/s\)")


def run_gkrender(gkrender, scene_path, out_exr, extra=(), env=None):
    """Runs gkrender; returns (render seconds, camera paths/s) from its stderr."""
    cmd = [gkrender, "--scene", scene_path, "-o", out_exr] + list(extra)
    p = subprocess.run(cmd, check=True, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                       text=True, env=env)
    m = PATHS_RE.search(p.stderr)
    if not m:
        raise RuntimeError("no timing in gkrender output:\n" + p.stderr)
    return float(m.group(1)), float(m.group(2))


def read_exr_layers(mi, path, names):
    """Reads channels `names` (e.g. ['R','G','B'] or ['variance.R', ...]) of a
    multi-layer EXR as an HxWxC float64 array."""
    bmp = mi.Bitmap(path)
    layers = {}
    for layer, sub in bmp.split():
        arr = np.array(sub, copy=False).reshape(sub.height(), sub.width(), -1)
        prefix = "" if layer == "<root>" else layer + "."
        for i, field in enumerate(sub.struct_()):
            layers[prefix + field.name] = arr[..., i]
    out = []
    for name in names:
        if name not in layers:
            raise KeyError(f"{path} has no channel {name} (has {sorted(layers)})")
        out.append(layers[name])
    return np.stack(out, axis=-1).astype(np.float64)


def render_mitsuba(mi, scene_obj, spp, seed):
    """One Mitsuba render; returns (HxWx3 array, seconds including eval)."""
    import drjit as dr

    t0 = time.perf_counter()
    img = mi.render(scene_obj, spp=spp, seed=seed)
    arr = np.array(img, dtype=np.float64)  # forces evaluation
    dr.sync_thread()
    return arr, time.perf_counter() - t0
