#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Independent check of gkrender against Mitsuba 3's volpath.

Renders one scene with gkrender and with Mitsuba 3 (the one-to-one mapping of
docs/mitsuba-mapping.md) and tests that the converged images agree within
noise:

  * per pixel: z = (gk - mi) / sqrt(var_gk + var_mi), where var_gk is
    gkrender's own `variance.{R,G,B}` (variance of the pixel mean) and var_mi
    is estimated from K independent Mitsuba seeds (sample variance of the K
    images / K). For agreement, z is ~N(0,1): about 99.7% within 3 sigma.
  * image mean per channel: difference and its standard error (the pixels are
    independent, so the errors add in quadrature). This is the sensitive test
    for a small global bias.

Writes under --out: side-by-side PNG (gkrender | Mitsuba | z map), a z-score
histogram in the markdown report, and the raw numbers as JSON.

Run (about 4-9 minutes on 2 shared cores with the defaults):
    .venv-mitsuba/bin/python bench/render/compare_mitsuba.py
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mitsuba_scene as ms  # noqa: E402


def srgb8(img, exposure=1.0):
    x = np.clip(img * exposure, 0, None)
    x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return (np.clip(x, 0, 1) * 255 + 0.5).astype(np.uint8)


def zmap_rgb8(z):
    """Signed z of the luminance-like mean over channels: blue < 0 < red,
    saturated at |z| = 4."""
    zz = np.clip(z / 4.0, -1, 1)
    out = np.zeros(z.shape + (3,), dtype=np.float64)
    out[..., 0] = np.where(zz > 0, 1, 1 + zz)
    out[..., 1] = 1 - np.abs(zz)
    out[..., 2] = np.where(zz < 0, 1, 1 - zz)
    return (out * 255 + 0.5).astype(np.uint8)


def write_png(mi, path, rgb8):
    bmp = mi.Bitmap(np.ascontiguousarray(rgb8), pixel_format=mi.Bitmap.PixelFormat.RGB)
    bmp.write(path)


def stats(gk, var_gk, mit, var_mit):
    diff = gk - mit
    # Float32 accumulation leaves a rounding floor (relative ~1e-5 at these
    # spp) below which a difference is not meaningful; without it, pixels that
    # are the exact environment in both (sky) get absurd z from 1e-8 rounding.
    floor = (1e-5 * np.maximum(np.abs(gk), np.abs(mit))) ** 2
    var = var_gk + var_mit + floor
    # "Constant" pixels: both renderers have (numerically) zero variance, e.g.
    # sky seen past the medium. They are not z-tested, but must be equal.
    ok = (var_gk + var_mit) > floor
    const_mismatch = int(np.sum(~ok & (np.abs(diff) > 5 * np.sqrt(floor) + 1e-7)))
    z = diff / np.sqrt(np.maximum(var, 1e-30))
    zs = z[ok]
    npix = gk.shape[0] * gk.shape[1]
    res = {
        "pixels_tested": int(np.sum(ok)),
        "constant_pixels": int(np.sum(~ok)),
        "constant_pixels_mismatched": const_mismatch,
        "frac_within_1sigma": float(np.mean(np.abs(zs) < 1)),
        "frac_within_2sigma": float(np.mean(np.abs(zs) < 2)),
        "frac_within_3sigma": float(np.mean(np.abs(zs) < 3)),
        "z_mean": float(zs.mean()),
        "z_std": float(zs.std()),
        "z_max_abs": float(np.abs(zs).max()),
        "channels": {},
    }
    for c, name in enumerate("RGB"):
        m_gk, m_mi = gk[..., c].mean(), mit[..., c].mean()
        se = np.sqrt(var[..., c].sum()) / npix
        res["channels"][name] = {
            "mean_gkrender": float(m_gk),
            "mean_mitsuba": float(m_mi),
            "mean_diff": float(m_gk - m_mi),
            "mean_diff_rel": float((m_gk - m_mi) / m_mi),
            "mean_diff_stderr": float(se),
            "mean_diff_z": float((m_gk - m_mi) / se) if se > 0 else 0.0,
            "rmse": float(np.sqrt(np.mean(diff[..., c] ** 2))),
            "expected_rmse_from_noise": float(np.sqrt(np.mean(var[..., c]))),
        }
    hist_edges = np.arange(-5, 5.5, 0.5)
    counts, _ = np.histogram(np.clip(zs, -4.99, 4.99), bins=hist_edges)
    res["z_hist_edges"] = hist_edges.tolist()
    res["z_hist_counts"] = counts.tolist()
    # expected N(0,1) counts for the same bins
    from math import erf, sqrt
    cdf = [0.5 * (1 + erf(e / sqrt(2))) for e in hist_edges]
    cdf[0], cdf[-1] = 0.0, 1.0  # the end bins hold the clipped tails
    res["z_hist_expected"] = [zs.size * (cdf[i + 1] - cdf[i]) for i in range(len(counts))]
    return res, z


def run_case(args, mi, tag, max_depth, gk_spp, mi_spp, mi_seeds, vol_path, placement):
    out = args.out
    scene = ms.builtin_cloud_scene(args.vdb, res=args.res, spp=gk_spp,
                                   density_scale=args.density_scale,
                                   max_depth=max_depth, seed=args.seed)
    scene_path = os.path.join(out, f"scene_{tag}.json")
    ms.write_scene_json(scene, scene_path)

    gk_exr = os.path.join(out, f"gkrender_{tag}.exr")
    t_gk, pps = ms.run_gkrender(args.gkrender, scene_path, gk_exr,
                                ["--threads", str(args.threads)])
    gk = ms.read_exr_layers(mi, gk_exr, ["R", "G", "B"])
    var_gk = ms.read_exr_layers(mi, gk_exr, ["variance.R", "variance.G", "variance.B"])
    print(f"[{tag}] gkrender {gk_spp} spp: {t_gk:.1f}s", flush=True)

    mdict = ms.mitsuba_dict(mi, scene, vol_path, placement)
    mscene = mi.load_dict(mdict)
    imgs, t_mi = [], 0.0
    for k in range(mi_seeds):
        img, dt = ms.render_mitsuba(mi, mscene, mi_spp, seed=1000 + 7919 * k)
        imgs.append(img)
        t_mi += dt
        print(f"[{tag}] mitsuba seed {k + 1}/{mi_seeds} ({mi_spp} spp): {dt:.1f}s", flush=True)
    stack = np.stack(imgs)
    mit = stack.mean(axis=0)
    var_mit = stack.var(axis=0, ddof=1) / mi_seeds

    res, z = stats(gk, var_gk, mit, var_mit)
    res.update({"tag": tag, "max_depth_scatterings": max_depth,
                "mitsuba_max_depth": max_depth + 1, "gkrender_spp": gk_spp,
                "mitsuba_spp_per_seed": mi_spp, "mitsuba_seeds": mi_seeds,
                "gkrender_seconds": t_gk, "mitsuba_seconds": t_mi})

    # side by side: gkrender | mitsuba | z of the channel mean
    zc = z.mean(axis=-1) * np.sqrt(3)  # channels are strongly correlated: a display only
    tile = np.concatenate([srgb8(gk), srgb8(mit), zmap_rgb8(zc)], axis=1)
    png = os.path.join(out, f"side_by_side_{tag}.png")
    write_png(mi, png, tile)
    res["png"] = os.path.basename(png)
    # write the Mitsuba mean too, for inspection
    np.save(os.path.join(out, f"mitsuba_{tag}.npy"), mit.astype(np.float32))
    np.save(os.path.join(out, f"mitsuba_var_{tag}.npy"), var_mit.astype(np.float32))
    return res


def report_md(results, args, setup):
    lines = [f"# gkrender vs Mitsuba 3 volpath ({time.strftime('%Y-%m-%d')})", ""]
    lines += [f"- scene: built-in `cloud` via `--write-vdb` + scene JSON, {args.res}x{args.res},"
              f" density_scale {args.density_scale}",
              f"- Mitsuba {setup['mitsuba']} variant `{args.variant}`; gkrender {args.gkrender}",
              f"- machine: {setup['machine']}",
              "- z = (gk - mi) / sqrt(var_gk + var_mi); var_gk from gkrender's `variance.*`,"
              " var_mi from the spread of independent Mitsuba seeds", ""]
    for r in results:
        lines += [f"## {r['tag']}: max_depth {r['max_depth_scatterings']} scatterings "
                  f"(Mitsuba max_depth {r['mitsuba_max_depth']})", "",
                  f"gkrender {r['gkrender_spp']} spp ({r['gkrender_seconds']:.1f}s); Mitsuba "
                  f"{r['mitsuba_seeds']} seeds x {r['mitsuba_spp_per_seed']} spp "
                  f"({r['mitsuba_seconds']:.1f}s).", "",
                  f"![side by side]({r['png']}) (gkrender | Mitsuba | z, blue<0<red, +-4)", "",
                  "| channel | mean gkrender | mean Mitsuba | diff | rel | stderr | z | RMSE | RMSE expected from noise |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for name, c in r["channels"].items():
            lines.append(f"| {name} | {c['mean_gkrender']:.5f} | {c['mean_mitsuba']:.5f} | "
                         f"{c['mean_diff']:+.5f} | {100 * c['mean_diff_rel']:+.3f}% | "
                         f"{c['mean_diff_stderr']:.5f} | {c['mean_diff_z']:+.2f} | "
                         f"{c['rmse']:.5f} | {c['expected_rmse_from_noise']:.5f} |")
        lines += ["", f"Per-pixel z over {r['pixels_tested']} pixel-channels: within 1/2/3 sigma "
                  f"{100 * r['frac_within_1sigma']:.1f}% / {100 * r['frac_within_2sigma']:.1f}% / "
                  f"{100 * r['frac_within_3sigma']:.2f}% (N(0,1): 68.3 / 95.4 / 99.73); "
                  f"mean z {r['z_mean']:+.3f}, std {r['z_std']:.3f}, max |z| {r['z_max_abs']:.1f}; "
                  f"constant (zero-variance) pixel-channels not z-tested: {r['constant_pixels']}, "
                  f"of which differ: {r['constant_pixels_mismatched']}.", "",
                  "z histogram (observed vs N(0,1) expected; end bins hold the tails):", "",
                  "| bin | observed | expected |", "|---|---|---|"]
        e = r["z_hist_edges"]
        for i, cnt in enumerate(r["z_hist_counts"]):
            lines.append(f"| [{e[i]:+.1f}, {e[i + 1]:+.1f}) | {cnt} | {r['z_hist_expected'][i]:.0f} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description="gkrender vs Mitsuba 3 volpath")
    ap.add_argument("--gkrender", default=ms.DEFAULT_GKRENDER)
    ap.add_argument("--out", default=os.path.join(ms.ROOT, "out", "mitsuba-check"))
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--density-scale", type=float, default=40.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--gk-spp", type=int, default=1024)
    ap.add_argument("--mi-spp", type=int, default=128, help="spp per Mitsuba seed")
    ap.add_argument("--mi-seeds", type=int, default=8)
    ap.add_argument("--cases", default="full,single",
                    help="full = max_depth 1000; single = max_depth 1 (single scattering)")
    ap.add_argument("--single-spp-divisor", type=int, default=4,
                    help="the single-scattering case uses spp / this")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if not os.access(args.gkrender, os.X_OK):
        sys.exit(f"{args.gkrender} not found: build it (docs/benchmarks.md, Renderer)")

    mi = ms.import_mitsuba(args.variant)
    import drjit as dr
    if args.variant.startswith("llvm"):
        dr.set_thread_count(args.threads)

    args.vdb = os.path.join(args.out, "cloud.vdb")
    ms.export_builtin(args.gkrender, "cloud", args.vdb)
    vol_path = os.path.join(args.out, "cloud.vol")
    placement = ms.convert_grid(args.vdb, vol_path)

    setup = {"mitsuba": mi.__version__,
             "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
                        f"{args.threads} threads used"}
    results = []
    for case in args.cases.split(","):
        if case == "full":
            results.append(run_case(args, mi, "full", 1000, args.gk_spp, args.mi_spp,
                                    args.mi_seeds, vol_path, placement))
        elif case == "single":
            d = args.single_spp_divisor
            results.append(run_case(args, mi, "single", 1, args.gk_spp // d,
                                    args.mi_spp // d, args.mi_seeds, vol_path, placement))
        else:
            sys.exit(f"unknown case {case}")
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({"setup": setup, "results": results}, f, indent=2)
    md = report_md(results, args, setup)
    with open(os.path.join(args.out, "report.md"), "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
