#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Flicker on the built-in animated shot, cloud-anim (issue 10, part 3).

Run through scripts/measure-flicker, which sets up the venv. For each sample
count it renders the shot, denoises it four ways -- none (the noisy frames),
Intel Open Image Denoise per frame (pyoidn, hdr, beauty), our spatial filter
(--denoise) and our temporal window (--denoise:frames=K) -- and measures, in
CIE Lab:
  * the mean per-frame RMS, and
  * the temporal error: the RMS over pixels and frames of
    (d_t - d_{t-1}) - (r_t - r_{t-1}), d the denoised frame and r the
    reference, with frame t-1 reprojected onto frame t along the motion_prev
    AOV (the camera orbits) before the differences are taken.
Both are reference-noise-free estimates against two independent references
(the mean of the product of the errors against each, as in
scripts/paper/reproduce.py's ref_free), so the references' own noise does not
count. Time per frame is the wall time of each whole gkdenoise --frames run
over the number of frames, measured in the same run.
"""

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "paper"))
from reproduce import Tools, exr_read, lab, rgb_names  # noqa: E402

METHODS = ["noisy", "oidn", "spatial", "temporal"]
LABEL = {"noisy": "noisy (PT)", "oidn": "OIDN per frame", "spatial": "ours, spatial",
         "temporal": "ours, temporal"}
REF_SEEDS = (7919, 7920)   # two independent references
NOISY_SEED = 1000          # + spp


def log(*a):
    print("[measure-flicker %s]" % time.strftime("%H:%M:%S"), *a, file=sys.stderr, flush=True)


def frame_file(pattern, frame):
    return Path(str(pattern).replace("####", "%04d" % frame))


def render(tools, pattern, args, spp, seed):
    tools.run([tools.render, "-q", "--scene", "cloud-anim", "--res", args.res, "--spp", str(spp),
               "--seed", str(seed), "--frames", "%d-%d" % (args.first, args.last),
               "--threads", str(tools.threads), "-o", str(pattern)])


def denoise_shot(tools, noisy, out, args, window):
    """Wall seconds per frame of one gkdenoise run over the whole shot."""
    modifiers = ":frames=%d" % window if window else ""
    t0 = time.perf_counter()
    tools.run([tools.denoise, "-q", "--threads", str(tools.threads), str(noisy).replace("####", "#"),
               "--denoise" + modifiers, "-o", str(out).replace("####", "#"),
               "--frames", "%d-%d" % (args.first, args.last)])
    return (time.perf_counter() - t0) / (args.last - args.first + 1)


def oidn_shot(noisy, frames):
    """OIDN on each frame's beauty; the frames and the seconds per frame."""
    import pyoidn
    colours = [np.ascontiguousarray(exr_read(frame_file(noisy, f), rgb_names())) for f in frames]
    pyoidn.denoise(colours[0], hdr=True, quality="high")   # warm-up: loads the weights
    t0 = time.perf_counter()
    out = [np.asarray(pyoidn.denoise(c, hdr=True, quality="high"), np.float32) for c in colours]
    return out, (time.perf_counter() - t0) / len(frames)


def reproject(previous, motion):
    """`previous` (H, W, C) seen from this frame: bilinear at x + motion_prev,
    and where that falls inside the image."""
    h, w = previous.shape[:2]
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    fx, fy = xs + motion[..., 0], ys + motion[..., 1]
    valid = (fx >= 0) & (fx <= w - 1) & (fy >= 0) & (fy <= h - 1)
    fx, fy = np.clip(fx, 0, w - 1), np.clip(fy, 0, h - 1)
    x0 = np.minimum(np.floor(fx).astype(int), w - 2)
    y0 = np.minimum(np.floor(fy).astype(int), h - 2)
    tx, ty = (fx - x0)[..., None], (fy - y0)[..., None]
    out = (previous[y0, x0] * (1 - tx) * (1 - ty) + previous[y0, x0 + 1] * tx * (1 - ty) +
           previous[y0 + 1, x0] * (1 - tx) * ty + previous[y0 + 1, x0 + 1] * tx * ty)
    return out, valid


def ref_free_mean(e1, e2, valid=None):
    """Mean over pixels of sum over L, a, b of e1 * e2 (errors against two
    independent references): an estimate of the squared error to the truth."""
    prod = np.sum(e1 * e2, axis=-1)
    return float(np.mean(prod if valid is None else prod[valid]))


def change(frames, motions, t):
    """Frame t less frame t-1 reprojected onto it, and where that is defined."""
    previous, valid = reproject(frames[t - 1], motions[t])
    return frames[t] - previous, valid


def metrics(denoised, refs, motions):
    """Mean per-frame RMS and the temporal error, both reference-noise free."""
    per_frame = [math.sqrt(max(0.0, ref_free_mean(d - r1, d - r2)))
                 for d, r1, r2 in zip(denoised, refs[0], refs[1])]
    squared = []
    for t in range(1, len(denoised)):
        dd, valid = change(denoised, motions, t)
        squared.append(ref_free_mean(dd - change(refs[0], motions, t)[0],
                                     dd - change(refs[1], motions, t)[0], valid))
    return mean_of(per_frame), math.sqrt(max(0.0, mean_of(squared)))


def mean_of(values):
    return float(np.mean(values)) if values else float("nan")


def srgb8(rgb):
    c = np.clip(rgb, 0, 1)
    c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return (c * 255 + 0.5).astype(np.uint8)


def write_strips(rows, diff_rows, png, diff_png):
    """Rows of consecutive frames (one per method, the reference last), and
    of the change from the frame before, reprojected: |d_t - d_t-1| in
    Delta E, black 0 to white 10. What is not black in a still region is
    flicker (the reference's own row shows its noise and the cloud's real
    change)."""
    from PIL import Image
    gap = 2

    def sheet(images):
        h, w = images[0][0].shape[:2]
        out = np.full(((h + gap) * len(images) - gap, (w + gap) * len(images[0]) - gap, 3), 255, np.uint8)
        for r, row in enumerate(images):
            for c, img in enumerate(row):
                out[r * (h + gap):r * (h + gap) + h, c * (w + gap):c * (w + gap) + w] = img
        return out

    Image.fromarray(sheet([[srgb8(f) for f in row] for row in rows])).save(png)
    grey = lambda e: np.repeat((np.clip(e / 10, 0, 1) * 255 + 0.5).astype(np.uint8)[..., None], 3, -1)
    Image.fromarray(sheet([[grey(e) for e in row] for row in diff_rows])).save(diff_png)


def section(results, command):
    """docs/results.md's "Animation" section, from this run's numbers."""
    L = ["## Animation", "",
         "The built-in shot `cloud-anim` (docs/scene-format.md): %s, frames %d-%d, the cloud evolving under a"
         " 24-degree orbit. Each method against two independent references of %d spp each, with"
         " reference-noise-free estimates (the references' own noise, RMS %.2f each, does not count). The"
         " temporal error is the RMS over pixels and frames of (d_t - d_t-1) - (r_t - r_t-1), frame t-1"
         " reprojected onto frame t along `motion_prev`. Ours, temporal, is `--denoise:frames=%d`. Time per"
         " frame is the wall time of the whole run over the frames (%d threads, this shared 2-core machine;"
         " OIDN is pyoidn's call alone, ours includes reading and writing the EXRs). Made by `%s`."
         % (results["res"], results["frames"][0], results["frames"][1], results["ref_spp"],
            results["reference_noise"], results["window"], results["threads"], command), "",
         "The shot at 400² (`scripts/measure-flicker --showcase`): frames 1, 24 and 48 at 64 spp, noisy"
         " above, `--denoise:frames=1` below:", "", "![cloud-anim at 400x400](results/cloud_anim_400.png)", ""]
    for spp, row in results["spp"].items():
        L += ["### %s spp" % spp, "", "| method | per-frame RMS (Lab) | temporal error (Lab) | s / frame |",
              "|---|---|---|---|"]
        for m in METHODS:
            t = row[m]["seconds_per_frame"]
            L.append("| %s | %.3f | %.3f | %s |" % (LABEL[m], row[m]["rms"], row[m]["temporal"],
                                                   "%.3f" % t if t else "-"))
        te = row["temporal"]["temporal"] / row["oidn"]["temporal"]
        rms = row["temporal"]["rms"] / row["spatial"]["rms"]
        cost = row["temporal"]["seconds_per_frame"] / row["spatial"]["seconds_per_frame"]
        L += ["", "Targets (issue 10): temporal error %.2fx OIDN's (target <= 0.5: %s); per-frame RMS %.2fx the"
              " spatial filter's (target <= 1: %s); time per frame %.2fx the spatial filter's (target <= 2: %s)."
              % (te, "met" if te <= 0.5 else "missed", rms, "met" if rms <= 1 else "missed",
                 cost, "met" if cost <= 2 else "missed"), "",
              "Frames %s, top to bottom: noisy, OIDN, ours spatial, ours temporal, reference; then the change"
              " from the frame before (reprojected), |d_t - d_t-1| in Delta E, black 0 to white 10, in the same"
              " order:" % results["strip"], "",
              "![frames](results/animation_strip_%sspp.png)" % spp, "",
              "![changes](results/animation_strip_diff_%sspp.png)" % spp, ""]
    return "\n".join(L) + "\n"


def splice_section(results_md, text):
    """Replaces the Animation section of results.md, or adds it before the run-time section."""
    md = results_md.read_text() if results_md.exists() else ""
    start = md.find("## Animation\n")
    if start >= 0:
        end = md.find("\n## ", start + 1)
        md = md[:start] + text + (md[end + 1:] if end >= 0 else "")
    else:
        at = md.find("## Run time of this reproduction")
        md = md[:at] + text + md[at:] if at >= 0 else md + "\n" + text
    results_md.write_text(md)


def showcase(tools, work, root, spp=64, size="400x400", frames=(1, 24, 48)):
    """docs/results/cloud_anim_400.png: frames of the shot at 400², noisy above and denoised
    with --denoise:frames=1 below (each frame rendered with its two neighbours)."""
    from PIL import Image
    pattern = work / ("show_%s_%d.####.exr" % (size, spp))
    rows = [[], []]
    for f in frames:
        lo, hi = max(1, f - 1), min(48, f + 1)
        tools.run([tools.render, "-q", "--scene", "cloud-anim", "--res", size, "--spp", str(spp),
                   "--threads", str(tools.threads), "--frames", "%d-%d" % (lo, hi), "-o", str(pattern)])
        out = work / ("show_dn_%s_%d.####.exr" % (size, spp))
        tools.run([tools.denoise, "-q", "--threads", str(tools.threads), str(pattern).replace("####", "#"),
                   "--denoise:frames=1", "-o", str(out).replace("####", "#"), "--frames", str(f)])
        rows[0].append(srgb8(exr_read(frame_file(pattern, f), rgb_names())))
        rows[1].append(srgb8(exr_read(frame_file(out, f), rgb_names())))
    h, w = rows[0][0].shape[:2]
    sheet = np.full((2 * h + 2, len(frames) * (w + 2) - 2, 3), 255, np.uint8)
    for r, row in enumerate(rows):
        for c, img in enumerate(row):
            sheet[r * (h + 2):r * (h + 2) + h, c * (w + 2):c * (w + 2) + w] = img
    Image.fromarray(sheet).save(root / "docs" / "results" / "cloud_anim_400.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", required=True, type=Path)
    ap.add_argument("--res", default="128x128")
    ap.add_argument("--first", type=int, default=1)
    ap.add_argument("--last", type=int, default=48)
    ap.add_argument("--spp", default="16,64")
    ap.add_argument("--ref-spp", type=int, default=256, help="of each of the two references")
    ap.add_argument("--window", type=int, default=2, help="K of --denoise:frames=K")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--strip", default="20-24", help="the frames the strips show")
    ap.add_argument("--out", type=Path, default=None, help="work folder (default out/flicker)")
    ap.add_argument("--docs", action="store_true", help="write docs/results/animation*")
    ap.add_argument("--quick", action="store_true", help="48x48, frames 1-6, tiny references")
    ap.add_argument("--showcase", action="store_true",
                    help="only docs/results/cloud_anim_400.png: frames 1, 24, 48 at 400², 64 spp")
    args = ap.parse_args()
    if args.quick:
        args.res, args.first, args.last, args.ref_spp, args.spp, args.strip = "48x48", 1, 6, 32, "4,16", "2-5"
    work = args.out or args.root / "out" / ("flicker-quick" if args.quick else "flicker")
    work.mkdir(parents=True, exist_ok=True)
    tools = Tools(args.root, args.threads, work / "snapshot")
    if args.showcase:
        return showcase(tools, work, args.root)
    frames = list(range(args.first, args.last + 1))

    refs, motions = [], []
    for i, seed in enumerate(REF_SEEDS):
        pattern = work / ("ref%d_%s_%d.####.exr" % (i + 1, args.res, args.ref_spp))
        if not frame_file(pattern, args.last).exists():
            log("reference %d: %s, %d spp, frames %d-%d" % (i + 1, args.res, args.ref_spp, args.first, args.last))
            render(tools, pattern, args, args.ref_spp, seed)
        refs.append([exr_read(frame_file(pattern, f), rgb_names()) for f in frames])
        if i == 0:
            motions = [exr_read(frame_file(pattern, f), ["motion_prev.X", "motion_prev.Y"]) for f in frames]
    ref_lab = [[lab(f) for f in r] for r in refs]
    ref_noise = math.sqrt(mean_of([float(np.mean(np.sum((a - b) ** 2, axis=-1))) / 2
                                           for a, b in zip(*ref_lab)]))
    log("reference noise (RMS of one reference): %.3f" % ref_noise)

    strip = [f for f in frames if args.strip and int(args.strip.split("-")[0]) <= f <= int(args.strip.split("-")[1])]
    results = {"res": args.res, "frames": [args.first, args.last], "ref_spp": args.ref_spp, "strip": args.strip,
               "window": args.window, "reference_noise": ref_noise, "threads": args.threads, "spp": {}}
    for spp in [int(s) for s in args.spp.split(",")]:
        noisy = work / ("noisy_%s_%d.####.exr" % (args.res, spp))
        log("noisy shot, %d spp" % spp)
        render(tools, noisy, args, spp, NOISY_SEED + spp)
        out = {"noisy": [exr_read(frame_file(noisy, f), rgb_names()) for f in frames]}
        seconds = {}
        out["oidn"], seconds["oidn"] = oidn_shot(noisy, frames)
        for method, window in (("spatial", 0), ("temporal", args.window)):
            pattern = work / ("%s_%s_%d.####.exr" % (method, args.res, spp))
            seconds[method] = denoise_shot(tools, noisy, pattern, args, window)
            out[method] = [exr_read(frame_file(pattern, f), rgb_names()) for f in frames]
        row, lab_of = {}, {}
        for method in METHODS:
            lab_of[method] = [lab(f) for f in out[method]]
            rms, temporal = metrics(lab_of[method], ref_lab, motions)
            row[method] = {"rms": rms, "temporal": temporal, "seconds_per_frame": seconds.get(method)}
            log("%3d spp %-16s per-frame RMS %.3f  temporal error %.3f%s" % (
                spp, LABEL[method], rms, temporal,
                "  %.3fs/frame" % seconds[method] if method in seconds else ""))
        results["spp"][str(spp)] = row
        shown = [frames.index(f) for f in strip if f > args.first]
        if shown:
            rows = [[out[m][t] for t in shown] for m in METHODS] + [[refs[0][t] for t in shown]]
            diffs = [[np.sqrt(np.sum(change(lab_frames, motions, t)[0] ** 2, axis=-1)) for t in shown]
                     for lab_frames in [lab_of[m] for m in METHODS] + [ref_lab[0]]]
            png, diff_png = work / ("strip_%dspp.png" % spp), work / ("strip_diff_%dspp.png" % spp)
            write_strips(rows, diffs, png, diff_png)
            if args.docs:
                for p in (png, diff_png):
                    shutil.copy2(p, args.root / "docs" / "results" / ("animation_" + p.name))
    results_path = work / "animation.json"
    results_path.write_text(json.dumps(results, indent=1) + "\n")
    if args.docs:
        shutil.copy2(results_path, args.root / "docs" / "results" / "animation.json")
        text = section(results, "scripts/measure-flicker --docs")
        (args.root / "docs" / "results" / "animation.md").write_text(text)
        splice_section(args.root / "docs" / "results.md", text)
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
