# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""gkdenoise on Blender Cycles renders, against Cycles' own OIDN (docs/interop.md).

For each scene of bench/interop/cycles_scenes.py (cloud, smoke, wisps), with
Cycles' default pixel filter and film:
- renders, in Cycles (bpy 4.2 from PyPI), two independent references, and
  at 16 and 64 spp two seeds of: the noisy frame, the same frame through
  Cycles' OIDN (albedo + normal), and two renders of half the samples;
- exports the scene (scripts/blender/export_scene.py) and renders
  gkrender's guides for it;
- denoises each noisy frame with gkdenoise: on one render with the guides
  (the default), on one render without them, and on the two half renders
  with the guides;
- measures each result against the references: the reference-noise-free
  estimate E (docs/results.md) and RMS (paper eq. 3) over the image, E over
  the rim (pixels within 3 px of the medium's edge, where gkrender's
  transparent-film alpha crosses 0.02) and per ring of pixels by distance
  from that edge.

    python3 -m venv .venv-interop && .venv-interop/bin/pip install -r bench/interop/requirements.txt
    apt-get install python3-openvdb && /usr/bin/python3 bench/interop/make_wisps.py out/interop/wisps.vdb
    .venv-interop/bin/python bench/interop/run_interop.py --reference-spp 1024  # ~40 min, 2 cores
    .venv-interop/bin/python bench/interop/run_interop.py            # 2048 spp references, ~1 h
    .venv-interop/bin/python bench/interop/run_interop.py --quick    # 64x48, a minute
    .venv-interop/bin/python bench/interop/run_interop.py --timing   # each step at 128^2, 400^2, 1080p

Renders are cached in out/interop/<scene>/ (delete them after changing a
scene); the results go to out/interop/results.json and, but for --quick,
into bench/interop/results/cycles_<size>.json, where the scenes of other
runs are kept (so scenes can be measured with references of different
sample counts).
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

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts", "blender"))
sys.path.insert(0, os.path.join(ROOT, "scripts", "paper"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

import cycles_scenes  # noqa: E402
import export_scene  # noqa: E402
from reproduce import exr_read, lab, lab_rms, ref_free  # noqa: E402

GKRENDER = os.path.join(ROOT, "build", "bin", "gkrender")
GKDENOISE = os.path.join(ROOT, "build", "bin", "gkdenoise")
LAYER = "ViewLayer"
COMBINED = f"{LAYER}.Combined"
SEEDS = (1, 2)
REFERENCE_SEEDS = (7919, 7920)
RIM_PIXELS = 3
# The camera rays per pixel of gkrender's guides (their mask, gradient and
# depth; the guides proper are noise-free), as the Blender extension's
# default: not the scene's Cycles samples, which the exporter carries over.
GUIDE_SPP = 16
EDGE_ALPHA = 0.02
# A ring counts as worse than the noisy input when its E is higher by more
# than this: a tenth of a just-noticeable difference. Cycles' sky beyond the
# pixel filter's reach is noise-free, so any filter that reaches across the
# edge is "worse" there by a few hundredths.
VISIBLE_LAB = 0.1


def log(*parts):
    print("run_interop:", *parts, flush=True)


def run(command):
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{result.stdout}{result.stderr}")
    return result.stdout + result.stderr


def timed(command):
    start = time.perf_counter()
    output = run(command)
    return time.perf_counter() - start, output


# ---------------------------------------------------------------- Cycles

def render_cycles(scene, spp, path, seed, denoise=False):
    """Renders `path` unless it is cached; returns the render's seconds (0
    when cached)."""
    if os.path.exists(path):
        return 0.0
    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.cycles.use_denoising = denoise
    if denoise:
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
        scene.cycles.denoising_input_passes = "RGB_ALBEDO_NORMAL"
    scene.render.filepath = path + ".partial.exr"
    start = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    os.replace(scene.render.filepath, path)
    seconds = time.perf_counter() - start
    log(f"rendered {os.path.relpath(path, ROOT)} ({spp} spp) in {seconds:.1f} s")
    return seconds


def render_references(scene, folder, ref_spp, renders):
    renders["references"] = []
    for k, seed in enumerate(REFERENCE_SEEDS):
        path = os.path.join(folder, f"reference_{ref_spp}_{k + 1}.exr")
        renders["timings"][f"reference {k + 1}"] = render_cycles(scene, ref_spp, path, seed)
        renders["references"].append(path)


def render_set(scene, folder, spps):
    """The test renders of one scene, by spp and seed."""
    renders = {"timings": {}}
    for spp in spps:
        for seed in SEEDS:
            key = (spp, seed)
            noisy = os.path.join(folder, f"cycles_{spp}_seed{seed}.exr")
            oidn = os.path.join(folder, f"cycles_{spp}_seed{seed}_oidn.exr")
            base = 100 * spp + 10 * seed
            renders["timings"][f"{spp} spp"] = render_cycles(scene, spp, noisy, base)
            render_cycles(scene, spp, oidn, base, denoise=True)
            halves = [os.path.join(folder, f"cycles_{spp // 2}_seed{seed}_half{h}.exr")
                      for h in (1, 2)]
            for h, path in enumerate(halves):
                render_cycles(scene, spp // 2, path, base + 5000 + h)
            renders[key] = {"noisy": noisy, "oidn": oidn, "halves": halves}
    return renders


# ---------------------------------------------------------------- gkrender

def export_and_guides(scene, folder, name):
    scene_json = os.path.join(folder, f"{name}.json")
    with open(scene_json, "w") as f:
        json.dump(export_scene.export_scene(scene), f, indent=2)
    guides = os.path.join(folder, "guides.exr")
    seconds, _ = timed([GKRENDER, "--scene", scene_json, "--guides-only", "--layer-prefix",
                        LAYER, "--spp", str(GUIDE_SPP), "-q", "-o", guides])
    return scene_json, guides, seconds


def transparent_alpha(scene_json, folder, spp):
    """gkrender's transparent-film alpha (the fraction of camera samples that
    scattered): what decides where the medium's edge is."""
    path = os.path.join(folder, f"gkrender_transparent_{spp}.exr")
    if not os.path.exists(path):
        with open(scene_json) as f:
            desc = json.load(f)
        desc["render"]["background"] = "transparent"
        desc["render"]["spp"] = spp
        transparent_json = os.path.join(folder, "transparent.json")
        with open(transparent_json, "w") as f:
            json.dump(desc, f, indent=2)
        run([GKRENDER, "--scene", transparent_json, "--no-guides", "-q", "-o", path])
    return exr_read(path, ["A"])[..., 0]


# ---------------------------------------------------------------- gkdenoise

def denoise_variants(renders, guides, folder, spp, seed):
    """Each gkdenoise run on one seed's renders: name -> (output, seconds,
    what it printed)."""
    r = renders[(spp, seed)]
    out = {}

    def variant(name, command):
        dst = os.path.join(folder, f"gk_{spp}_seed{seed}_{name}.exr")
        start = time.perf_counter()
        done = subprocess.run(command + ["-o", dst], capture_output=True, text=True)
        seconds = time.perf_counter() - start
        out[name] = (dst if done.returncode == 0 else None, seconds, done.stderr.strip())

    variant("one render + guides",
            [GKDENOISE, r["noisy"], guides, "--chappend", "--denoise"])
    variant("one render, no guides", [GKDENOISE, r["noisy"], "--denoise"])
    variant("two half renders + guides",
            [GKDENOISE, r["halves"][0], r["halves"][1], "--halves", guides, "--chappend",
             "--denoise"])
    return out


# ---------------------------------------------------------------- metrics

def shifted(mask, dy, dx):
    h, w = mask.shape
    out = np.zeros_like(mask)
    ys, yd = (slice(0, h - dy), slice(dy, h)) if dy >= 0 else (slice(-dy, h), slice(0, h + dy))
    xs, xd = (slice(0, w - dx), slice(dx, w)) if dx >= 0 else (slice(-dx, w), slice(0, w + dx))
    out[yd, xd] = mask[ys, xs]
    return out


def dilate(mask):
    """3x3 dilation: one pixel of Chebyshev distance."""
    out = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out |= shifted(mask, dy, dx)
    return out


def signed_distance(medium, reach):
    """Per pixel, its ring: -k for the k-th ring inside the medium's edge,
    +k outside, up to `reach` (0 beyond)."""
    ring = np.zeros(medium.shape, np.int32)
    outside, inside = medium.copy(), ~medium
    for k in range(1, reach + 1):
        grown_out, grown_in = dilate(outside), dilate(inside)
        ring[(grown_out & ~outside) & (ring == 0)] = k
        ring[(grown_in & ~inside) & (ring == 0)] = -k
        outside, inside = grown_out, grown_in
    return ring


def errors(image, refs, regions):
    """E and RMS of `image` (Lab) against the references, over each region."""
    out = {}
    for name, where in regions.items():
        if not where.any():
            continue
        x, r1, r2 = image[where], refs[0][where], refs[1][where]
        out[name] = {"E": ref_free(x, r1, r2)[0], "RMS": lab_rms(x, r1),
                     "pixels": int(where.sum())}
    return out


def regions_of(alpha, mask):
    medium = alpha >= EDGE_ALPHA
    ring = signed_distance(medium, RIM_PIXELS + 3)
    regions = {"image": np.ones(alpha.shape, bool),
               "rim": (ring != 0) & (np.abs(ring) <= RIM_PIXELS),
               "inside the mask": mask >= 0.5}
    for k in range(-RIM_PIXELS, RIM_PIXELS + 4):
        if k:
            regions[f"ring {k:+d}"] = ring == k
    return regions


def measure_scene(name, renders, guides, folder, spps, alpha):
    mask = exr_read(guides, [f"{LAYER}.mask.Y"])[..., 0]
    regions = regions_of(alpha, mask)
    refs = [lab(exr_read(p, [f"{COMBINED}.{c}" for c in "RGB"])) for p in renders["references"]]
    results = {"references E between them": lab_rms(refs[0], refs[1]) / math.sqrt(2),
               "rim pixels": int(regions["rim"].sum())}
    for spp in spps:
        per_method = {}
        for seed in SEEDS:
            r = renders[(spp, seed)]
            images = {"Cycles, noisy": r["noisy"], "Cycles + OIDN": r["oidn"]}
            variants = denoise_variants(renders, guides, folder, spp, seed)
            for method, (path, seconds, said) in variants.items():
                if path is None:
                    per_method.setdefault(method, {})["refused"] = said
                    continue
                images["gkdenoise, " + method] = path
                per_method.setdefault("gkdenoise, " + method, {}).setdefault(
                    "messages", said.splitlines()[:4])
            for method, path in images.items():
                x = lab(exr_read(path, [f"{COMBINED}.{c}" for c in "RGB"]))
                per_method.setdefault(method, {}).setdefault("seeds", []).append(
                    errors(x, refs, regions))
        results[f"{spp} spp"] = {m: summarise(v) for m, v in per_method.items()}
    return results


def summarise(per_seed):
    """The mean over the seeds of each region's E and RMS."""
    if "seeds" not in per_seed:
        return per_seed
    out = {k: v for k, v in per_seed.items() if k != "seeds"}
    for region in per_seed["seeds"][0]:
        values = [s[region] for s in per_seed["seeds"] if region in s]
        out[region] = {
            "E": float(np.mean([v["E"] for v in values])),
            "RMS": float(np.mean([v["RMS"] for v in values])),
            "pixels": values[0]["pixels"],
        }
    return out


# ---------------------------------------------------------------- pictures

def picture(paths, out):
    """The frames side by side, 4 px apart, each through OCIO to sRGB by
    gkdenoise (as scripts/paper's pictures are): a PNG to look at beside the
    tables."""
    from PIL import Image

    frames = []
    for k, path in enumerate(paths):
        png = f"{out}.{k}.png"
        run([GKDENOISE, "-q", path, "--ch",
             ",".join(f"{c}={COMBINED}.{c}" for c in "RGB"),
             "--colorconvert", "lin_rec709", "sRGB", "-d", "uint8", "-o", png])
        frames.append(np.asarray(Image.open(png).convert("RGB")))
        os.remove(png)
    gap = np.full((frames[0].shape[0], 4, 3), 255, np.uint8)
    row = np.concatenate([x for f in frames for x in (f, gap)][:-1], axis=1)
    Image.fromarray(row).save(out)


# ---------------------------------------------------------------- timing

def timing(sizes, spp):
    """Each step's time at each size, the median of three runs (one Cycles
    render at 1080p, where it takes minutes): Cycles at `spp`, gkrender's
    guides, gkdenoise on one render with them."""
    folder = os.path.join(ROOT, "out", "interop", "timing")
    os.makedirs(folder, exist_ok=True)
    rows = {}
    for width, height in sizes:
        scene = cycles_scenes.build_scene("cloud", width, height)
        noisy = os.path.join(folder, f"cycles_{width}x{height}_{spp}.exr")
        cycles = []
        for _ in range(1 if width * height > 1e6 else 3):
            if os.path.exists(noisy):
                os.remove(noisy)
            cycles.append(render_cycles(scene, spp, noisy, 1))
        guides = [export_and_guides(scene, folder, f"cloud_{width}x{height}") for _ in range(3)]
        dst = os.path.join(folder, f"gk_{width}x{height}.exr")
        denoise = [timed([GKDENOISE, noisy, guides[0][1], "--chappend", "--denoise", "-o",
                          dst])[0] for _ in range(3)]
        row = {"cycles": float(np.median(cycles)),
               "guides": float(np.median([g[2] for g in guides])),
               "gkdenoise": float(np.median(denoise))}
        row["guides / cycles"] = row["guides"] / row["cycles"]
        rows[f"{width}x{height}"] = row
        log(f"{width}x{height}: {row}")
    return rows


def summary(results):
    """A table per scene and spp: E over the image and the rim, each as a
    ratio to Cycles + OIDN's, and the rings worse than the noisy input (by
    more than VISIBLE_LAB)."""
    lines = []
    for name, scene in results.items():
        if not isinstance(scene, dict) or "rim pixels" not in scene:
            continue
        for key, methods in scene.items():
            if not key.endswith(" spp"):
                continue
            lines.append(f"{name} {key}:")
            oidn, noisy = methods["Cycles + OIDN"], methods["Cycles, noisy"]
            for method, m in methods.items():
                if "image" not in m:
                    lines.append(f"  {method:34s} refused: {m.get('refused', '')[:90]}")
                    continue
                worse = [r for r in m if r.startswith("ring") and r in noisy and
                         m[r]["E"] > noisy[r]["E"] + VISIBLE_LAB]
                lines.append(
                    f"  {method:34s} E {m['image']['E']:.3f} ({m['image']['E'] / oidn['image']['E']:.2f}x)"
                    f"  rim {m['rim']['E']:.3f} ({m['rim']['E'] / oidn['rim']['E']:.2f}x)"
                    f"  RMS {m['image']['RMS']:.3f}"
                    + (f"  worse than noisy: {', '.join(worse)}" if worse else ""))
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64x48, 16 spp, refs of 256")
    parser.add_argument("--timing", action="store_true",
                        help="time each step at 128^2, 400^2 and 1920x1080 instead")
    parser.add_argument("--scenes", default="cloud,smoke,wisps")
    parser.add_argument("--reference-spp", type=int, default=2048,
                        help="samples of each of the two references (default 2048)")
    parser.add_argument("--cycles-only", action="store_true",
                        help="render (and cache) the Cycles frames only: they need no build")
    parser.add_argument("--wisps-vdb", default=os.path.join(ROOT, "out", "interop", "wisps.vdb"),
                        help="made by bench/interop/make_wisps.py")
    args = parser.parse_args()
    if args.timing:
        rows = timing([(128, 128), (400, 400), (1920, 1080)], 16)
        path = os.path.join(ROOT, "bench", "interop", "results", "cycles_timing.json")
        with open(path, "w") as f:
            json.dump(rows, f, indent=2)
        print(json.dumps(rows, indent=2))
        return
    width, height = (64, 48) if args.quick else (240, 180)
    spps = [16] if args.quick else [16, 64]
    ref_spp = 256 if args.quick else args.reference_spp
    top = os.path.join(ROOT, "out", "interop-quick" if args.quick else "interop")
    results = {"size": [width, height]}
    names = args.scenes.split(",")
    # The test renders of every scene first, then the slow references.
    renders = {}
    for name in names:
        folder = os.path.join(top, name)
        os.makedirs(folder, exist_ok=True)
        vdb = args.wisps_vdb if name == "wisps" else None
        renders[name] = render_set(cycles_scenes.build_scene(name, width, height, vdb),
                                   folder, spps)
    for name in names:
        folder = os.path.join(top, name)
        vdb = args.wisps_vdb if name == "wisps" else None
        scene = cycles_scenes.build_scene(name, width, height, vdb)
        render_references(scene, folder, ref_spp, renders[name])
        if args.cycles_only:
            continue
        scene_json, guides, guide_seconds = export_and_guides(scene, folder, name)
        alpha = transparent_alpha(scene_json, folder, 64 if args.quick else 256)
        results[name] = measure_scene(name, renders[name], guides, folder, spps, alpha)
        results[name]["reference samples"] = ref_spp
        if not args.quick:
            picture([renders[name][(16, SEEDS[0])]["noisy"],
                     renders[name][(16, SEEDS[0])]["oidn"],
                     os.path.join(folder, f"gk_16_seed{SEEDS[0]}_one render + guides.exr"),
                     renders[name]["references"][0]],
                    os.path.join(ROOT, "docs", "results", f"interop_{name}_16spp.png"))
        # Cached renders took no time in this run and are left out.
        timings = {k: v for k, v in renders[name]["timings"].items() if v > 0}
        results[name]["timings_s"] = dict(timings, guides=guide_seconds)
        log(f"{name}: done")
    if args.cycles_only:
        return
    with open(os.path.join(top, "results.json"), "w") as f:
        json.dump(results, f, indent=2)
    if not args.quick:
        # Scenes measured in another run (--scenes) keep their entries.
        path = os.path.join(ROOT, "bench", "interop", "results", f"cycles_{width}x{height}.json")
        if os.path.exists(path):
            with open(path) as f:
                results = dict(json.load(f), **results)
        with open(path, "w") as f:
            json.dump(results, f, indent=2)
    print(summary(results))


if __name__ == "__main__":
    main()
