#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Renderer benchmark: gkrender vs Mitsuba 3 volpath, side by side in one run,
plus how gkrender's time grows with resolution, spp and density scale.

The figure: camera paths per second on the built-in cloud, 400x400, 16 spp,
2 threads. Both renderers render the same scene (the built-in cloud exported
with `gkrender --write-vdb`, mapped one-to-one onto Mitsuba as in
docs/mitsuba-mapping.md), alternating run by run so that machine noise hits
both alike; each run uses a different seed.

Equal quality: equal spp on the same scene, AND the measured per-pixel
variance of each renderer's 16-spp image (the spread across the runs' seeds,
averaged over pixels and channels) is reported, with the efficiency ratio
  (t_mitsuba * var_mitsuba) / (t_gkrender * var_gkrender)
= the ratio of times needed to reach equal per-pixel variance (MSE, both
estimators being unbiased). Times are render times only: gkrender's own
"in X s" (excludes scene load and grid build), Mitsuba's mi.render() after a
warm-up render (excludes scene load and JIT compilation, which is cached).

Run (about 6-8 minutes on 2 cores):
    .venv-mitsuba/bin/python bench/render/bench_render.py
"""
import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_scene as ms  # noqa: E402


def gk_time(args, scene, tag, seed, out_dir):
    scene = json.loads(json.dumps(scene))
    scene["render"]["seed"] = seed
    path = os.path.join(out_dir, f"bench_{tag}.json")
    ms.write_scene_json(scene, path)
    exr = os.path.join(out_dir, f"bench_{tag}.exr")
    secs, pps = ms.run_gkrender(args.gkrender, path, exr, ["--threads", str(args.threads), "--no-guides"])
    return secs, pps, exr


def scaling(args, vdb, out_dir, label, configs):
    rows = []
    for cfg in configs:
        scene = ms.builtin_cloud_scene(vdb, res=cfg["res"], spp=cfg["spp"],
                                       density_scale=cfg["density_scale"])
        ts = [gk_time(args, scene, "scale", 1 + r, out_dir)[0] for r in range(args.scale_reps)]
        t = statistics.median(ts)
        rows.append(dict(cfg, seconds=t,
                         paths_per_s=cfg["res"] ** 2 * cfg["spp"] / t,
                         all_seconds=ts))
        print(f"[{label}] {cfg}: median {t:.2f}s  ({rows[-1]['paths_per_s']:.0f} paths/s)",
              flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gkrender", default=ms.DEFAULT_GKRENDER)
    ap.add_argument("--out", default=os.path.join(ms.ROOT, "out", "bench-render"))
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--res", type=int, default=400)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--scale-reps", type=int, default=3)
    ap.add_argument("--no-scaling", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    mi = ms.import_mitsuba(args.variant)
    import drjit as dr
    if args.variant.startswith("llvm"):
        dr.set_thread_count(args.threads)

    vdb = os.path.join(args.out, "cloud.vdb")
    ms.export_builtin(args.gkrender, "cloud", vdb)
    vol = os.path.join(args.out, "cloud.vol")
    placement = ms.convert_grid(vdb, vol)
    scene = ms.builtin_cloud_scene(vdb, res=args.res, spp=args.spp)
    mscene = mi.load_dict(ms.mitsuba_dict(mi, scene, vol, placement))

    # Warm-up: Mitsuba compiles its kernel on the first render (cached after).
    t0 = time.perf_counter()
    ms.render_mitsuba(mi, mscene, args.spp, seed=0)
    warmup = time.perf_counter() - t0
    print(f"mitsuba warm-up render (with JIT compile): {warmup:.1f}s", flush=True)

    paths = args.res * args.res * args.spp
    gk_t, mi_t, gk_imgs, mi_imgs = [], [], [], []
    for r in range(args.reps):
        secs, _, exr = gk_time(args, scene, "main", 1 + r, args.out)
        gk_t.append(secs)
        gk_imgs.append(ms.read_exr_layers(mi, exr, ["R", "G", "B"]))
        img, msecs = ms.render_mitsuba(mi, mscene, args.spp, seed=1 + r)
        mi_t.append(msecs)
        mi_imgs.append(img)
        print(f"run {r + 1}/{args.reps}: gkrender {secs:.2f}s ({paths / secs:.0f} paths/s), "
              f"mitsuba {msecs:.2f}s ({paths / msecs:.0f} paths/s), "
              f"ratio {msecs / secs:.2f}", flush=True)
    gk_med, mi_med = statistics.median(gk_t), statistics.median(mi_t)
    # per-pixel variance of a single args.spp image, across the seeds
    var_gk = float(np.stack(gk_imgs).var(axis=0, ddof=1).mean())
    var_mi = float(np.stack(mi_imgs).var(axis=0, ddof=1).mean())
    mean_gk = float(np.stack(gk_imgs).mean())
    mean_mi = float(np.stack(mi_imgs).mean())
    result = {
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores "
                   f"(shared), {args.threads} threads",
        "mitsuba": f"{mi.__version__} {args.variant}",
        "scene": f"built-in cloud, {args.res}x{args.res}, {args.spp} spp",
        "gkrender_seconds": gk_t, "mitsuba_seconds": mi_t,
        "gkrender_median_s": gk_med, "mitsuba_median_s": mi_med,
        "gkrender_paths_per_s": paths / gk_med, "mitsuba_paths_per_s": paths / mi_med,
        "speed_ratio": mi_med / gk_med,
        "ratio_per_run": [m / g for m, g in zip(mi_t, gk_t)],
        "pixel_variance_gkrender": var_gk, "pixel_variance_mitsuba": var_mi,
        "image_mean_gkrender": mean_gk, "image_mean_mitsuba": mean_mi,
        "efficiency_ratio": (mi_med * var_mi) / (gk_med * var_gk),
        "mitsuba_warmup_s": warmup,
    }
    print(json.dumps({k: v for k, v in result.items() if not isinstance(v, list)}, indent=2),
          flush=True)

    if not args.no_scaling:
        base = {"res": 100, "spp": 16, "density_scale": 40.0}
        result["scaling_resolution"] = scaling(
            args, vdb, args.out, "res",
            [dict(base, res=r) for r in (100, 200, 400)])
        result["scaling_spp"] = scaling(
            args, vdb, args.out, "spp", [dict(base, spp=s) for s in (4, 16, 64)])
        result["scaling_density"] = scaling(
            args, vdb, args.out, "density",
            [dict(base, density_scale=d) for d in (10.0, 20.0, 40.0, 80.0, 160.0)])

    with open(os.path.join(args.out, "bench_render.json"), "w") as f:
        json.dump(result, f, indent=2)
    print("wrote", os.path.join(args.out, "bench_render.json"))


if __name__ == "__main__":
    main()
