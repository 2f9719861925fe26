#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Reproduce the paper's Table 1 and Figs. 1-7 on gkrender's Cloud and Smoke.

Run through scripts/reproduce-paper, which sets up the venv. Every number in
the results.md it writes comes from this run (or from the cached references,
whose render time gkrender stored in their metadata).
"""

import argparse
import itertools
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

# The paper's section 3 parameters (13x13 window, radius 6).
FILTERS = ["bilateral", "extbilateral", "trilateral", "gradient"]
PAPER_PARAMS = {
    "bilateral": {"sigma_d": 2, "sigma_l": 20},
    "extbilateral": {"sigma_d": 3, "sigma_l": 10},
    "trilateral": {"sigma_s": 2, "sigma_s2": 2.236, "sigma_i": 40, "sigma_j": 50},
    "gradient": {"sigma_d": 2, "sigma_l": 10, "sigma_g": 3},
}
LABEL = {
    "PT": "PT",
    "bilateral": "Bilateral",
    "extbilateral": "Ext-bilateral",
    "trilateral": "Trilateral",
    "gradient": "Proposed",
    "bilateral_tuned": "Bilateral (tuned)",
    "gradient_tuned": "Proposed (tuned)",
    "volume": "Volume (ours)",
    "oidn": "OIDN (beauty)",
    "oidn_aux": "OIDN (albedo+normal)",
    "oidn_guides": "OIDN (our guides)",
    "oidn_split": "OIDN (direct+indirect)",
    "floor": "floor: PT direct + ref. indirect",
}
# The new whole-frame denoiser (a plugin of its own, no sigma parameters, run without modifiers). It is
# skipped with a warning where the gkdenoise under test has no such plugin (older builds).
VOLUME = "volume"
OIDN_METHODS = ["oidn", "oidn_aux", "oidn_guides", "oidn_split"]
# Table 1 of the paper: (RMS, runtime s) per scene, spp, method.
PAPER_TABLE = {
    "cloud": {
        16: {"PT": (8.62, None), "bilateral": (2.09, 65), "extbilateral": (1.78, 73), "trilateral": (1.56, 438), "gradient": (1.67, 76)},
        36: {"PT": (5.79, None), "bilateral": (1.86, 62), "extbilateral": (1.54, 72), "trilateral": (1.21, 443), "gradient": (1.34, 75)},
        64: {"PT": (4.33, None), "bilateral": (1.66, 63), "extbilateral": (1.33, 72), "trilateral": (1.08, 444), "gradient": (1.21, 75)},
    },
    "smoke": {
        16: {"PT": (8.15, None), "bilateral": (2.23, 64), "extbilateral": (2.14, 76), "trilateral": (2.12, 477), "gradient": (2.06, 78)},
        36: {"PT": (5.57, None), "bilateral": (1.859, 62), "extbilateral": (1.82, 75), "trilateral": (1.82, 479), "gradient": (1.67, 78)},
        64: {"PT": (4.23, None), "bilateral": (1.74, 62), "extbilateral": (1.66, 76), "trilateral": (1.62, 487), "gradient": (1.47, 79)},
    },
}
REF_SEED = 7919          # reference 1's seed: the RMS (eq. 3) is against it, as before
REF_SEED2 = 7920         # reference 2: same spp, independent noise, for the reference-noise-free estimate
PT_SEED_BASE = 1000      # test image seed = 1000 + spp: independent of the reference's


def log(*a):
    print("[reproduce-paper %s]" % time.strftime("%H:%M:%S"), *a, file=sys.stderr, flush=True)


class Tools:
    def __init__(self, root, threads, snapshot):
        """Copies build/bin/{gkrender,gkdenoise}, the plugins and the OCIO config into snapshot/, in the
        layout the binaries expect, so that a rebuild of build/ during the run cannot mix two builds."""
        if snapshot.exists():
            shutil.rmtree(snapshot)
        for sub in ("lib/gkdenoise", "share/gkdenoise"):
            shutil.copytree(root / "build" / sub, snapshot / sub, copy_function=shutil.copy2)
        (snapshot / "bin").mkdir(parents=True)
        for b in ("gkrender", "gkdenoise"):
            shutil.copy2(root / "build/bin" / b, snapshot / "bin" / b)
        self.render = str(snapshot / "bin/gkrender")
        self.denoise = str(snapshot / "bin/gkdenoise")
        self.threads = threads

    def run(self, cmd):
        ok, txt = self.try_run(cmd)
        if not ok:
            sys.exit(txt)
        return txt

    def try_run(self, cmd):
        """(True, output) or (False, the failure as a message)."""
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            return False, "command failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr)
        return True, p.stdout + p.stderr

    def channels(self, path):
        """The channel names of an image, as gkdenoise --info lists them."""
        m = re.search(r"channel list: (.*)", self.run([self.denoise, str(path), "--info"]))
        return [c.strip() for c in m.group(1).split(",")]

    def filters(self):
        """{name: description} of the filter plugins this gkdenoise finds (--list-filters)."""
        out = {}
        for line in self.run([self.denoise, "--list-filters"]).splitlines():
            parts = line.split(None, 1)
            if parts and re.fullmatch(r"[A-Za-z0-9_]+", parts[0]):
                out[parts[0]] = parts[1].strip() if len(parts) > 1 else ""
        return out

    def rms(self, a, b):
        return parse_rms(self.run([self.denoise, "-q", str(a), str(b), "--rmslab"]))[0]


def parse_rms(text):
    v = [float(m) for m in re.findall(r"RMS Lab error \(eq\. 3\) of .* vs .*: ([-+0-9.eE]+|nan|inf)", text)]
    if not v:
        sys.exit("no RMS in gkdenoise output:\n" + text)
    return v


def indirect_rms(tools, img, layer, ref):
    """Eq. 3 on the indirect light alone: img's LAYER (indirect or indirect_denoised) vs ref's indirect."""
    ch = lambda l: "R=%s.R,G=%s.G,B=%s.B" % (l, l, l)
    return parse_rms(tools.run([tools.denoise, "-q", str(img), "--ch", ch(layer), str(ref), "--ch", ch("indirect"),
                                "--rmslab"]))[0]


def modifiers(params):
    return ":".join("%s=%g" % kv for kv in params.items())


def exr_read(path, names):
    import OpenEXR
    with OpenEXR.File(str(path), separate_channels=True) as f:
        ch = f.channels()
        return np.stack([np.asarray(ch[n].pixels, dtype=np.float32) for n in names], axis=-1)


def exr_header(path):
    import OpenEXR
    with OpenEXR.File(str(path), header_only=True) as f:
        return dict(f.header())


def exr_write_rgb(path, rgb):
    import OpenEXR
    rgb = np.ascontiguousarray(rgb, dtype=np.float32)
    channels = {"R": rgb[..., 0].copy(), "G": rgb[..., 1].copy(), "B": rgb[..., 2].copy(),
                "A": np.ones(rgb.shape[:2], np.float32)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    tmp = str(path) + ".tmp.exr"
    with OpenEXR.File(header, channels) as f:
        f.write(tmp)
    os.replace(tmp, path)


# ---------------------------------------------------------------- CIE Lab in numpy, as gkdenoise computes it

def _xyz_of_xy(x, y):
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


# src/denoise/color.h: the white the Lab formula is relative to is the Rec.709 white (0.3127, 0.3290) with
# Y = 1, so linear RGB (1, 1, 1) is exactly L* = 100 (not ASTM E308's tabulated 0.95047 / 1.08883).
D65_WHITE = _xyz_of_xy(0.3127, 0.3290)


def rec709_to_xyz_matrix():
    """Linear Rec.709 -> CIE XYZ D65 from the Rec.709 primaries and that white. gkdenoise takes the
    conversion from the shipped OCIO config (config/ocio/config.ocio): lin_rec709 -> ACEScg (OCIO's
    Bradford D65 -> ACES white) -> ACES2065-1 -> CIE-XYZ-D65 (Bradford ACES white -> D65). The two
    adaptations cancel, so the whole chain is this primaries matrix; OCIO's float32 values agree with it
    to ~1e-7, and main() checks the result against gkdenoise --rmslab before using it."""
    p = np.stack([_xyz_of_xy(0.64, 0.33), _xyz_of_xy(0.30, 0.60), _xyz_of_xy(0.15, 0.06)], axis=1)
    return p * np.linalg.solve(p, D65_WHITE)


REC709_TO_XYZ = rec709_to_xyz_matrix()
LAB_DELTA = 6.0 / 29.0


def lab(rgb):
    """Linear Rec.709 (..., 3) -> CIE L*a*b* (float64), the exact CIE formula of src/denoise/color.cpp:
    cube root above (6/29)^3, the tangent line below it (negative values included), no clamping."""
    t = (np.asarray(rgb, np.float64) @ REC709_TO_XYZ.T) / D65_WHITE
    f = np.where(t > LAB_DELTA ** 3, np.cbrt(t), t / (3.0 * LAB_DELTA ** 2) + 4.0 / 29.0)
    return np.stack([116.0 * f[..., 1] - 16.0, 500.0 * (f[..., 0] - f[..., 1]), 200.0 * (f[..., 1] - f[..., 2])],
                    axis=-1)


def rgb_names(layer=None):
    return ["R", "G", "B"] if not layer else ["%s.%s" % (layer, c) for c in "RGB"]


def lab_of(path, layer=None):
    return lab(exr_read(path, rgb_names(layer)))


def lab_rms(la, lb):
    """Eq. 3: RMS over pixels of the Lab distance (what gkdenoise --rmslab prints)."""
    return math.sqrt(float(np.mean(np.sum((la - lb) ** 2, axis=-1))))


def ref_free(lx, l1, l2):
    """The reference-noise-free estimate against two independent references,
    E = sqrt(mean over pixels of sum over L, a, b of (x - r1)(x - r2)). The noise of r1 and of r2 is
    independent of each other and of x, so the cross terms average out and E^2 estimates the squared error
    against the true image; unlike RMS^2 vs one reference it carries no reference-noise term. Being an
    estimate it can come out negative for an image very close to the truth: the mean is clamped at 0 before
    the square root. Returns (E, the mean before the clamp)."""
    m = float(np.mean(np.sum((lx - l1) * (lx - l2), axis=-1)))
    return math.sqrt(max(m, 0.0)), m


# ---------------------------------------------------------------- renders

def render(tools, scene, res, spp, seed, out, channels=None):
    """Renders out unless it is cached. With channels (the list this gkrender writes), a cached file with
    another channel set was written by an older renderer (e.g. before new layers were added) and is
    rendered again; the references are not checked, only their beauty and indirect layers are read."""
    if out.exists() and channels is not None and set(tools.channels(out)) != set(channels):
        have = set(tools.channels(out))
        log("cached %s has other channels than this gkrender writes (missing: %s; extra: %s): rendering it again" % (
            out.name, ", ".join(sorted(set(channels) - have)) or "none", ", ".join(sorted(have - set(channels))) or "none"))
        out.unlink()
    if out.exists():
        return float(exr_header(out).get("gkrender:render_time", float("nan"))), True
    out.parent.mkdir(parents=True, exist_ok=True)
    log("rendering %s %s %d spp seed %d -> %s" % (scene, res, spp, seed, out))
    t0 = time.perf_counter()
    tools.run([tools.render, "-q", "--scene", scene, "--res", res, "--spp", str(spp), "--seed", str(seed),
               "--threads", str(tools.threads), "-o", str(out)])
    wall = time.perf_counter() - t0
    t = float(exr_header(out).get("gkrender:render_time", wall))
    log("  %.1f s" % t)
    return t, False


def render_channels(tools, scene, work):
    """The channels this gkrender writes for scene: an 8x8, 1 spp probe render (well under a second)."""
    probe = work / ("probe_%s.exr" % scene)
    tools.run([tools.render, "-q", "--scene", scene, "--res", "8x8", "--spp", "1", "--seed", "1",
               "--threads", str(tools.threads), "-o", str(probe)])
    ch = tools.channels(probe)
    probe.unlink()
    return ch


# ---------------------------------------------------------------- filters

def timing_input(tools, pt, out):
    """pt with mask.Y = 1 everywhere: --denoise then runs the chosen filter
    alone over the whole frame (the mask rule's bilateral fallback runs only
    where mask < 1), which is what Table 1's runtime is about."""
    if not out.exists():
        chans = re.search(r"channel list: (.*)", tools.run([tools.denoise, str(pt), "--info"])).group(1)
        chans = ",".join("mask.Y=1.0" if c.strip() == "mask.Y" else c.strip() for c in chans.split(","))
        tools.run([tools.denoise, "-q", str(pt), "--ch", chans, "-o", str(out)])
    return out


def denoise_time(txt):
    m = re.search(r"--denoise took ([0-9.]+)s", txt)
    if not m:
        sys.exit("no --denoise time in:\n" + txt)
    return float(m.group(1))


def run_filter(tools, pt, ref, filt, params, out, reps, tinput):
    """Denoise pt into out; return (RMS, time of the whole --denoise step,
    min over reps of the filter alone on the whole frame)."""
    mod = "--denoise:filter=%s:radius=6:%s" % (filt, modifiers(params))
    txt = tools.run([tools.denoise, "--runstats", "--threads", str(tools.threads), str(pt), mod, "-o", str(out),
                     str(ref), "--rmslab"])
    rms, pipe = parse_rms(txt)[0], denoise_time(txt)
    ftimes = [denoise_time(tools.run([tools.denoise, "-q", "--runstats", "--threads", str(tools.threads),
                                      str(tinput), mod])) for _ in range(reps)]
    return rms, pipe, min(ftimes)


def run_volume(tools, pt, ref, out, reps):
    """The volume filter on pt (the normal PT image: it covers the whole frame itself, so no mask = 1 copy),
    with no modifiers. Returns ((RMS, time of the --denoise step, min over reps of the same step), None), or
    (None, the error) where gkdenoise fails (e.g. the input lacks a layer the plugin needs)."""
    mod = "--denoise:filter=" + VOLUME
    ok, txt = tools.try_run([tools.denoise, "--runstats", "--threads", str(tools.threads), str(pt), mod,
                             "-o", str(out), str(ref), "--rmslab"])
    if not ok:
        return None, txt
    rms, pipe = parse_rms(txt)[0], denoise_time(txt)
    ftimes = [denoise_time(tools.run([tools.denoise, "-q", "--runstats", "--threads", str(tools.threads),
                                      str(pt), mod])) for _ in range(reps)]
    return (rms, pipe, min(ftimes)), None


def sweep(tools, pt, ref, filt, grid, labs=None, tmp=None):
    """RMS of every parameter set in grid, in one gkdenoise process per chunk. With labs = (Lab of
    reference 1, of reference 2) and a tmp folder, each result's beauty is also written there (R,G,B only,
    uncompressed) and its reference-noise-free estimate computed: returns [(params, RMS, E or None)]."""
    results = []
    chunk = 24
    for i in range(0, len(grid), chunk):
        part = grid[i:i + chunk]
        cmd = [tools.denoise, "-q", "--threads", str(tools.threads)]
        outs = [tmp / ("sweep_%d.exr" % k) for k in range(len(part))] if labs is not None else [None] * len(part)
        for p, o in zip(part, outs):
            cmd += [str(pt), "--denoise:filter=%s:radius=6:%s" % (filt, modifiers(p))]
            if o is not None:
                cmd += ["--ch", "R,G,B", "-o:compression=none", str(o)]
            cmd += [str(ref), "--rmslab"]
        v = parse_rms(tools.run(cmd))
        if len(v) != len(part):
            sys.exit("sweep: expected %d RMS values, got %d" % (len(part), len(v)))
        es = []
        for o in outs:
            if o is None:
                es.append(None)
            else:
                es.append(ref_free(lab_of(o), *labs)[0])
                o.unlink()
        results += list(zip(part, v, es))
    return results


# ---------------------------------------------------------------- OIDN

def oidn_features(pt_path, medium_albedo, sky):
    """Albedo and normal for a volume, from gkrender's AOVs (see results.md)."""
    mask = exr_read(pt_path, ["mask.Y"])
    grad = exr_read(pt_path, ["gradient.X", "gradient.Y", "gradient.Z"])
    albedo = mask * np.asarray(medium_albedo, np.float32) + (1.0 - mask) * np.asarray(sky, np.float32)
    normal = -grad * mask   # outward normal of the density iso-surface, fading to 0 off the medium
    return np.ascontiguousarray(albedo, np.float32), np.ascontiguousarray(normal, np.float32)


def oidn_guides(pt_path, medium_albedo, sky):
    """'Our guides': the same mask-based albedo, and the gradient layer itself (unit, pointing into the
    medium, zero off it) as the normal."""
    albedo, _ = oidn_features(pt_path, medium_albedo, sky)
    normal = exr_read(pt_path, ["gradient.X", "gradient.Y", "gradient.Z"])
    return albedo, np.ascontiguousarray(normal, np.float32)


def run_oidn(pt_path, out_path, reps, albedo=None, normal=None, layers=(None,)):
    """OIDN on each colour layer of pt_path in layers (None = the beauty R,G,B; "direct" = direct.R,G,B),
    the results summed into out_path's beauty. Returns the minimum over reps of the wall time of all the
    layers' pyoidn.denoise calls together, after a warm-up call per layer."""
    import pyoidn
    colors = [np.ascontiguousarray(exr_read(pt_path, rgb_names(l))) for l in layers]
    kw = dict(hdr=True, quality="high")
    if albedo is not None:
        kw["clean_aux"] = True   # the AOVs are deterministic (docs/aovs.md), not noisy
    for color in colors:
        pyoidn.denoise(color, albedo, normal, **kw)   # warm-up: loads the weights, builds the filter
    times, outs = [], None
    for _ in range(reps):
        t0 = time.perf_counter()
        outs = [pyoidn.denoise(color, albedo, normal, **kw) for color in colors]
        times.append(time.perf_counter() - t0)
    exr_write_rgb(out_path, sum(np.asarray(o, np.float32) for o in outs))
    return min(times)


# ---------------------------------------------------------------- scaling with image size

TIME_V = "/usr/bin/time"
# One OIDN call in a child process, for its peak memory: prints ru_maxrss (kB) after loading the beauty (an
# .npy of the RGB alone, so that reading the EXR's other layers does not set the peak) and after the call,
# and the call's wall time (cold: the weights are loaded in it).
OIDN_CHILD = r"""
import resource, sys, time
import numpy as np, pyoidn
color = np.ascontiguousarray(np.load(sys.argv[1]))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
pyoidn.denoise(color, hdr=True, quality="high")
t = time.perf_counter() - t0
print("oidn-child %d %d %.6f" % (before, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, t))
"""


def time_v(cmd):
    """Runs cmd under /usr/bin/time -v: (its output, its peak resident set size in MB)."""
    p = subprocess.run([TIME_V, "-v"] + cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("command failed (%d): %s\n%s%s" % (p.returncode, " ".join(cmd), p.stdout, p.stderr))
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    if not m:
        sys.exit("no 'Maximum resident set size' from %s -v:\n%s" % (TIME_V, p.stderr))
    return p.stdout + p.stderr, int(m.group(1)) / 1024.0


def scaling_inputs(tools, src, sizes, folder):
    """src resized to each NxN of sizes with oiiotool --resize:filter=box (every channel; upscaling with a
    box filter repeats source pixels, i.e. nearest neighbour), src itself where it already has that size."""
    w0 = exr_read(src, ["mask.Y"]).shape[1]
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for n in sizes:
        if n == w0:
            paths[n] = src
            continue
        out = folder / ("scale_%dx%d.exr" % (n, n))
        tools.run(["oiiotool", str(src), "--resize:filter=box", "%dx%d" % (n, n), "-o", str(out)])
        paths[n] = out
    return paths


def run_scaling(tools, inputs, filters, reps, do_oidn, tmp):
    """Time and peak memory of gkdenoise --denoise per filter, and of OIDN (beauty), per input size.
    gkdenoise: the --runstats '--denoise took' line of the normal (mask rule) run, minimum of reps runs
    at every size (the per-pixel ratios compare sizes, so each takes the same estimator: one run at
    4096^2 against the minimum of three at 400^2 biased them up; the 4K volume step took 27.6-31.1 s
    in one afternoon), each under /usr/bin/time -v for its peak RSS (the maximum is kept).
    OIDN: in-process wall time after a warm-up call (minimum as above), and the peak RSS of a child
    process that loads the beauty (from an .npy in tmp) and runs one call."""
    out = {}
    for n, path in sorted(inputs.items()):
        row = {"reps": reps}
        for f in filters:
            mod = "--denoise:filter=" + (VOLUME if f == VOLUME else "%s:radius=6:%s" % (f, modifiers(PAPER_PARAMS[f])))
            ts, mems = [], []
            for _ in range(reps):
                txt, mem = time_v([tools.denoise, "-q", "--runstats", "--threads", str(tools.threads), str(path), mod])
                ts.append(denoise_time(txt))
                mems.append(mem)
            row[f] = {"time": min(ts), "mem": max(mems)}
            log("scaling %dx%d %-9s --denoise %.3f s, peak RSS %.0f MB" % (n, n, f, min(ts), max(mems)))
        if do_oidn:
            import pyoidn
            color = np.ascontiguousarray(exr_read(path, ["R", "G", "B"]))
            pyoidn.denoise(color, hdr=True, quality="high")   # warm-up at this size
            ts = []
            for _ in range(reps):
                t0 = time.perf_counter()
                pyoidn.denoise(color, hdr=True, quality="high")
                ts.append(time.perf_counter() - t0)
            npy = tmp / ("oidn_child_%d.npy" % n)
            np.save(npy, color)
            del color
            # under /usr/bin/time, which forks it: a child forked from this (large) process would start with
            # this process's resident size as its ru_maxrss (Linux keeps the high-water mark across fork + exec)
            txt, mem = time_v([sys.executable, "-c", OIDN_CHILD, str(npy)])
            npy.unlink()
            m = re.search(r"oidn-child (\d+) (\d+) ([0-9.]+)", txt)
            if not m:
                sys.exit("OIDN child printed no result:\n" + txt)
            row["oidn"] = {"time": min(ts), "mem": mem, "mem_before": int(m.group(1)) / 1024.0,
                           "mem_child": int(m.group(2)) / 1024.0, "cold": float(m.group(3))}
            log("scaling %dx%d OIDN      %.3f s, peak RSS %.0f MB (%.0f MB before the call)" % (
                n, n, min(ts), row["oidn"]["mem"], row["oidn"]["mem_before"]))
        out[n] = row
    return out


# ---------------------------------------------------------------- pictures

def to_png(tools, exr, png):
    """Beauty through the OCIO display transform (sRGB display, Standard view)."""
    tools.run([tools.denoise, "-q", str(exr), "--ch", "R,G,B", "--colorconvert", "lin_rec709", "sRGB",
               "-d", "uint8", "-o", str(png)])


def pick_crops(ref_path, size):
    """A smooth region and a fluctuating contour, chosen from the gradient AOV:
    the window fully inside the medium whose gradients vary least, and the
    window (mostly on the medium, its silhouette allowed) whose gradients vary
    most. Variation = mean 1 - cos between medium pixels and their right/down
    medium neighbours, so the silhouette itself does not count."""
    mask = exr_read(ref_path, ["mask.Y"])[..., 0]
    g = exr_read(ref_path, ["gradient.X", "gradient.Y", "gradient.Z"])
    h, w = mask.shape
    med = mask > 0.5
    var = np.zeros((h, w), np.float32)
    cnt = np.zeros((h, w), np.float32)
    both = med[:, 1:] & med[:, :-1]
    var[:, 1:] += np.where(both, 1 - np.sum(g[:, 1:] * g[:, :-1], axis=-1), 0)
    cnt[:, 1:] += both
    both = med[1:] & med[:-1]
    var[1:] += np.where(both, 1 - np.sum(g[1:] * g[:-1], axis=-1), 0)
    cnt[1:] += both
    step = max(1, size // 8)
    best_smooth, best_contour = None, None
    for y in range(0, h - size + 1, step):
        for x in range(0, w - size + 1, step):
            c = float(cnt[y:y + size, x:x + size].sum())
            if c == 0:
                continue
            v = float(var[y:y + size, x:x + size].sum()) / c
            m = mask[y:y + size, x:x + size]
            if m.min() > 0.99 and (best_smooth is None or v < best_smooth[0]):
                best_smooth = (v, x, y)
            if float(med[y:y + size, x:x + size].mean()) > 0.7 and (best_contour is None or v > best_contour[0]):
                best_contour = (v, x, y)
    if best_smooth is None:
        best_smooth = (0, (w - size) // 2, (h - size) // 2)
    if best_contour is None:
        best_contour = (0, 0, 0)
    return (best_smooth[1], best_smooth[2]), (best_contour[1], best_contour[2])


def panel(pngs, titles, crops, size, out, heading):
    from PIL import Image, ImageDraw
    imgs = [Image.open(p).convert("RGB") for p in pngs]
    w, h = imgs[0].size
    zoom = max(1, int(round((w / 2) / size)))
    cz = size * zoom
    cols = 4
    rows = (len(imgs) + cols - 1) // cols
    tile_w, tile_h = max(w, 2 * cz), 18 + h + cz
    sheet = Image.new("RGB", (cols * tile_w, 24 + rows * tile_h), (255, 255, 255))
    d = ImageDraw.Draw(sheet)
    d.text((6, 5), heading, fill=(0, 0, 0))
    colours = [(40, 200, 40), (240, 60, 200)]
    for i, (im, title) in enumerate(zip(imgs, titles)):
        ox, oy = (i % cols) * tile_w, 24 + (i // cols) * tile_h
        d.text((ox + 4, oy + 3), title, fill=(0, 0, 0))
        full = im.copy()
        fd = ImageDraw.Draw(full)
        for (cx, cy), col in zip(crops, colours):
            fd.rectangle([cx, cy, cx + size - 1, cy + size - 1], outline=col, width=max(1, w // 200))
        sheet.paste(full, (ox + (tile_w - w) // 2, oy + 18))
        for k, ((cx, cy), col) in enumerate(zip(crops, colours)):
            c = im.crop((cx, cy, cx + size, cy + size)).resize((cz, cz), Image.NEAREST)
            px, py = ox + (tile_w - 2 * cz) // 2 + k * cz, oy + 18 + h
            sheet.paste(c, (px, py))
            d.rectangle([px, py, px + cz - 1, py + cz - 1], outline=col, width=2)
    sheet.save(out)


def gradient_png(ref_path, out):
    """Fig. 1: the gradient AOV as colour, RGB = (G + 1) / 2 (data, not colour-managed)."""
    from PIL import Image
    mask = exr_read(ref_path, ["mask.Y"])
    g = exr_read(ref_path, ["gradient.X", "gradient.Y", "gradient.Z"])
    rgb = np.where(mask > 0, (g + 1) * 0.5, 1.0)
    Image.fromarray(np.clip(rgb * 255 + 0.5, 0, 255).astype(np.uint8)).save(out)


def plot_rms(res, spps, scenes, methods, out, show_paper, key="rms", ylabel="RMS, eq. 3 (CIE Lab)"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(scenes), figsize=(6 * len(scenes) + 2.5, 4.5), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        for m in methods:
            ys = [res[scene][s].get(m, {}).get(key) for s in spps]
            if all(y is not None for y in ys):
                ls = "--" if m.endswith("_tuned") else ("-." if m.startswith("oidn") else "-")
                kw = dict(color="black", ls=":", marker="x") if m == "floor" else dict(marker="o", ls=ls)
                if m == VOLUME:
                    kw.update(color="red", lw=2.5)
                if key == "E":   # E is clamped at 0; a log axis cannot show 0
                    ys = [max(y, 1e-3) for y in ys]
                ax.plot(spps, ys, label=LABEL[m], **kw)
        if show_paper:
            for m in ["PT"] + FILTERS:
                ax.plot([16, 36, 64], [PAPER_TABLE[scene][s][m][0] for s in (16, 36, 64)],
                        ls=":", color="grey", lw=1)
            ax.plot([], [], ls=":", color="grey", lw=1, label="paper's Table 1 (its own scenes)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter
        ax.set_xticks(spps)
        ax.set_xticklabels([str(s) for s in spps])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("samples per pixel")
        ax.set_ylabel(ylabel)
        ax.set_title(scene.capitalize())
        ax.grid(True, which="both", alpha=0.3)
    axes[0][-1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--quick", action="store_true",
                    help="tiny run (64x64, references 256 spp, 4/8/16 spp) into out/paper-quick/")
    ap.add_argument("--res", default="400x400")
    ap.add_argument("--ref-spp", default="2000",
                    help="reference spp: N, or per scene as cloud=N,smoke=M (default 2000, the paper's)")
    ap.add_argument("--spp", default="16,36,64")
    ap.add_argument("--scenes", default="cloud,smoke")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=3, help="timing repetitions (the minimum is reported)")
    ap.add_argument("--note", help="a sentence of provenance to add to results.md's Code line")
    ap.add_argument("--no-oidn", action="store_true")
    ap.add_argument("--no-sweep", action="store_true")
    ap.add_argument("--no-check", action="store_true", help="skip the small ctest-sized run")
    ap.add_argument("--no-scaling", action="store_true", help="skip the table of time and memory against image size")
    ap.add_argument("--docs", type=Path, help="where results.md and results/ go (default docs/)")
    ap.add_argument("--cache", type=Path, help="reference cache (default out/paper-cache/)")
    args = ap.parse_args()
    root = args.root.resolve()
    t_start = time.perf_counter()
    if args.quick:
        args.res, args.ref_spp, args.spp = "64x64", "256", "4,8,16"
        args.reps = 1
        args.docs = args.docs or root / "out/paper-quick/docs"
    docs = (args.docs or root / "docs").resolve()
    cache = (args.cache or root / "out/paper-cache").resolve()
    work = root / ("out/paper-quick/work" if args.quick else "out/paper-work")
    pics = docs / "results"
    for d in (cache, work, pics):
        d.mkdir(parents=True, exist_ok=True)
    spps = [int(s) for s in args.spp.split(",")]
    scenes = args.scenes.split(",")
    prov = provenance(root)   # before the copy, so it describes what was copied
    tools = Tools(root, args.threads, work / "tools")
    if "=" in args.ref_spp:
        ref_spp = {k: int(v) for k, v in (kv.split("=") for kv in args.ref_spp.split(","))}
    else:
        ref_spp = {s: int(args.ref_spp) for s in scenes}
    args.ref_spp_of = ref_spp
    w, h = (int(v) for v in args.res.lower().split("x"))
    crop = max(16, w // 5)
    res = {s: {p: {} for p in spps} for s in scenes}
    info = {"refs": {}, "pt_render": {}, "prov": prov}
    timings = {}

    # 0. what this gkdenoise and gkrender have
    filters_found = tools.filters()
    info["volume_desc"] = filters_found.get(VOLUME)
    if VOLUME not in filters_found:
        log("WARNING: this gkdenoise has no filter plugin '%s' (--list-filters: %s): skipping it everywhere" % (
            VOLUME, ", ".join(sorted(filters_found))))
        info["volume_skip"] = "this gkdenoise has no `%s` plugin (`--list-filters`: %s)" % (
            VOLUME, ", ".join(sorted(filters_found)))

    # 1. references (cached) and test images
    t0 = time.perf_counter()
    info["refs2"], info["lab"], info["ref_stale"] = {}, {}, []
    for scene in scenes:
        pt_channels = render_channels(tools, scene, work)
        ref = cache / ("ref_%s_%s_%dspp_seed%d.exr" % (scene, args.res, ref_spp[scene], REF_SEED))
        t, cached = render(tools, scene, args.res, ref_spp[scene], REF_SEED, ref)
        info["refs"][scene] = {"path": ref, "time": t, "cached": cached}
        ref2 = cache / ("ref_%s_%s_%dspp_seed%d.exr" % (scene, args.res, ref_spp[scene], REF_SEED2))
        t, cached = render(tools, scene, args.res, ref_spp[scene], REF_SEED2, ref2)
        info["refs2"][scene] = {"path": ref2, "time": t, "cached": cached}
        for r in (ref, ref2):
            if set(tools.channels(r)) != set(pt_channels):
                # only their beauty and indirect layers are read, so they are kept; but an older renderer wrote them
                log("WARNING: the cached reference %s has other channels than this gkrender writes: an older"
                    " renderer wrote it. Kept (only its beauty and indirect layers are used); delete"
                    " out/paper-cache/ if the renderer's images changed." % r.name)
                info["ref_stale"].append(r.name)
        info["lab"][scene] = {"beauty": (lab_of(ref), lab_of(ref2)),
                              "indirect": (lab_of(ref, "indirect"), lab_of(ref2, "indirect"))}
        for spp in spps:
            pt = cache / ("pt_%s_%s_%dspp_seed%d.exr" % (scene, args.res, spp, PT_SEED_BASE + spp))
            t, _ = render(tools, scene, args.res, spp, PT_SEED_BASE + spp, pt, channels=pt_channels)
            info["pt_render"][(scene, spp)] = t
            res[scene][spp]["PT"] = {"rms": tools.rms(pt, ref), "time": None, "path": pt}
            if "lab_check" not in info:
                # once, on the first test image: the numpy Lab must give gkdenoise's own eq. 3
                ours = lab_rms(lab_of(pt), info["lab"][scene]["beauty"][0])
                theirs = res[scene][spp]["PT"]["rms"]
                rel = abs(ours - theirs) / max(abs(theirs), 1e-12)
                if not rel <= 1e-3:
                    sys.exit("the numpy CIE Lab conversion does not reproduce gkdenoise --rmslab on %s vs %s:"
                             " numpy RMS %.6f, gkdenoise %.6f (relative difference %.2e > 1e-3). Has"
                             " src/denoise/color.cpp or config/ocio/config.ocio changed? Update lab() in"
                             " scripts/paper/reproduce.py to match before trusting the reference-noise-free"
                             " estimate." % (pt.name, ref.name, ours, theirs, rel))
                info["lab_check"] = (pt.name, ours, theirs, rel)
                log("numpy Lab check on %s: RMS %.6f vs gkdenoise's %.6f (relative %.1e)" % (pt.name, ours, theirs, rel))
            # what a perfect indirect-only filter would leave: the PT image's direct light (not filtered by
            # any of the four) plus the reference's indirect light
            txt = tools.run([tools.denoise, "-q", str(pt), "--ch", "R=direct.R,G=direct.G,B=direct.B", str(ref),
                             "--ch", "R=indirect.R,G=indirect.G,B=indirect.B", "--add", str(ref), "--rmslab"])
            res[scene][spp]["floor"] = {"rms": parse_rms(txt)[0], "time": None}
            res[scene][spp]["PT"]["ind"] = indirect_rms(tools, pt, "indirect", ref)
    timings["renders (this run, cached ones excluded)"] = time.perf_counter() - t0

    # 2. the four filters with the paper's parameters
    t0 = time.perf_counter()
    for scene in scenes:
        ref = info["refs"][scene]["path"]
        for spp in spps:
            pt = res[scene][spp]["PT"]["path"]
            tin = timing_input(tools, pt, work / ("%s_%d_mask1.exr" % (scene, spp)))
            for f in FILTERS:
                out = work / ("%s_%d_%s.exr" % (scene, spp, f))
                r, pipe, t = run_filter(tools, pt, ref, f, PAPER_PARAMS[f], out, args.reps, tin)
                res[scene][spp][f] = {"rms": r, "time": t, "pipe": pipe, "path": out, "params": PAPER_PARAMS[f],
                                      "ind": indirect_rms(tools, out, "indirect_denoised", ref)}
                log("%s %3d spp %-12s RMS %.3f  filter %.3f s, --denoise %.3f s" % (scene, spp, f, r, t, pipe))
    timings["four filters, paper parameters"] = time.perf_counter() - t0

    # 2b. the volume filter, where this gkdenoise has it
    if "volume_skip" not in info:
        t0 = time.perf_counter()
        for scene in scenes:
            ref = info["refs"][scene]["path"]
            for spp in spps:
                pt = res[scene][spp]["PT"]["path"]
                out = work / ("%s_%d_%s.exr" % (scene, spp, VOLUME))
                r, err = run_volume(tools, pt, ref, out, args.reps)
                if r is None:
                    log("WARNING: the %s filter failed on %s; skipping it everywhere:\n%s" % (VOLUME, pt.name, err))
                    lines = [l.strip() for l in err.splitlines()[1:] if l.strip() and not set(l.strip()) <= {"^"}]
                    msg = [l for l in lines if "error" in l.lower()] or lines[-1:] or ["(no message)"]
                    info["volume_skip"] = "`gkdenoise %s --denoise:filter=%s` failed: `%s`" % (
                        pt.name, VOLUME, " ".join(msg).replace("`", "'"))
                    break
                rms, pipe, t = r
                e = {"rms": rms, "time": t, "pipe": pipe, "path": out}
                if "indirect_denoised.R" in tools.channels(out):
                    e["ind"] = indirect_rms(tools, out, "indirect_denoised", ref)
                res[scene][spp][VOLUME] = e
                log("%s %3d spp %-12s RMS %.3f  --denoise %.3f s (min of %d)" % (scene, spp, VOLUME, rms, t, args.reps))
            if "volume_skip" in info:
                break
        if "volume_skip" in info:   # all cells or none, so that every table has the same rows
            for scene in scenes:
                for spp in spps:
                    res[scene][spp].pop(VOLUME, None)
        timings["volume filter"] = time.perf_counter() - t0

    # 3. OIDN
    if not args.no_oidn:
        t0 = time.perf_counter()
        for scene in scenes:
            sj = json.loads((root / "testdata" / (scene + ".json")).read_text())
            medium_albedo = sj["medium"]["albedo"]
            sky = [l["radiance"] for l in sj["lights"] if l["type"] == "environment"][0]
            info.setdefault("oidn_albedo", {})[scene] = (medium_albedo, sky)
            ref = info["refs"][scene]["path"]
            for spp in spps:
                pt = res[scene][spp]["PT"]["path"]
                out = work / ("%s_%d_oidn.exr" % (scene, spp))
                t = run_oidn(pt, out, args.reps)
                res[scene][spp]["oidn"] = {"rms": tools.rms(out, ref), "time": t, "path": out}
                albedo, normal = oidn_features(pt, medium_albedo, sky)
                out = work / ("%s_%d_oidn_aux.exr" % (scene, spp))
                t = run_oidn(pt, out, args.reps, albedo, normal)
                res[scene][spp]["oidn_aux"] = {"rms": tools.rms(out, ref), "time": t, "path": out}
                albedo, normal = oidn_guides(pt, medium_albedo, sky)
                out = work / ("%s_%d_oidn_guides.exr" % (scene, spp))
                t = run_oidn(pt, out, args.reps, albedo, normal)
                res[scene][spp]["oidn_guides"] = {"rms": tools.rms(out, ref), "time": t, "path": out}
                out = work / ("%s_%d_oidn_split.exr" % (scene, spp))
                t = run_oidn(pt, out, args.reps, albedo, normal, layers=("direct", "indirect"))
                res[scene][spp]["oidn_split"] = {"rms": tools.rms(out, ref), "time": t, "path": out}
                log("%s %3d spp OIDN RMS %.3f, with albedo+normal %.3f, our guides %.3f, direct+indirect %.3f" %
                    (scene, spp, *(res[scene][spp][m]["rms"] for m in OIDN_METHODS)))
        timings["OIDN"] = time.perf_counter() - t0

    # 4. sweep
    sweeps = {}
    if not args.no_sweep:
        t0 = time.perf_counter()
        grids = {
            "gradient": [dict(sigma_d=d, sigma_l=l, sigma_g=g) for d, l, g in
                         itertools.product([1, 2, 3], [5, 10, 20, 40], [0.05, 0.1, 0.2, 0.5, 1, 3])],
            "bilateral": [dict(sigma_d=d, sigma_l=l) for d, l in
                          itertools.product([1, 2, 3], [5, 10, 20, 40, 80])],
        }
        for scene in scenes:
            ref = info["refs"][scene]["path"]
            for spp in spps:
                pt = res[scene][spp]["PT"]["path"]
                for f, grid in grids.items():
                    s = sweep(tools, pt, ref, f, grid, info["lab"][scene]["beauty"], work)
                    sweeps[(scene, spp, f)] = [(prm, v) for prm, v, _ in s]
                    sweeps[(scene, spp, f, "E")] = [(prm, e) for prm, _, e in s]
                    best = min(s, key=lambda pv: pv[1])[0]
                    out = work / ("%s_%d_%s_tuned.exr" % (scene, spp, f))
                    tin = work / ("%s_%d_mask1.exr" % (scene, spp))
                    r, pipe, t = run_filter(tools, pt, ref, f, best, out, args.reps, tin)
                    res[scene][spp][f + "_tuned"] = {"rms": r, "time": t, "pipe": pipe, "path": out, "params": best,
                                                     "ind": indirect_rms(tools, out, "indirect_denoised", ref)}
                    log("%s %3d spp %s tuned %s RMS %.3f" % (scene, spp, f, modifiers(best), r))
        timings["parameter sweep"] = time.perf_counter() - t0

    # 4b. the reference-noise-free estimate of every result, and each reference's own noise
    t0 = time.perf_counter()
    info["ref_noise"], info["E_negative"], devs = {}, [], []
    for scene in scenes:
        L1, L2 = info["lab"][scene]["beauty"]
        I1, I2 = info["lab"][scene]["indirect"]
        info["ref_noise"][scene] = {"beauty": lab_rms(L1, L2) / math.sqrt(2), "indirect": lab_rms(I1, I2) / math.sqrt(2)}
        for spp in spps:
            for m, e in res[scene][spp].items():
                if "path" not in e:
                    continue
                ind = e.get("ind") is not None
                layer = "indirect" if m == "PT" else "indirect_denoised"
                px = exr_read(e["path"], rgb_names() + (rgb_names(layer) if ind else []))   # one read for both
                lx = lab(px[..., :3])
                e["E"], e["E_mean"] = ref_free(lx, L1, L2)
                devs.append(abs(lab_rms(lx, L1) - e["rms"]) / max(e["rms"], 1e-12))
                if e["E_mean"] < 0:
                    info["E_negative"].append((scene, spp, m, "", e["E_mean"]))
                if ind:
                    e["E_ind"], e["E_ind_mean"] = ref_free(lab(px[..., 3:]), I1, I2)
                    if e["E_ind_mean"] < 0:
                        info["E_negative"].append((scene, spp, m, " (indirect light)", e["E_ind_mean"]))
        log("%s: noise of one reference %.3f Lab units (beauty), %.3f (indirect)" % (
            scene, info["ref_noise"][scene]["beauty"], info["ref_noise"][scene]["indirect"]))
    info["lab_dev_max"], info["lab_dev_n"] = max(devs), len(devs)
    for s_, p_, m_, l_, v_ in info["E_negative"]:
        log("note: %s %d spp %s%s: mean of (x - r1)(x - r2) is %.4g < 0, E clamped to 0" % (s_, p_, m_, l_, v_))
    timings["reference-noise-free estimates"] = time.perf_counter() - t0

    # 5. the ctest-sized check, for the record
    check = None
    if not args.no_check:
        t0 = time.perf_counter()
        cw = work / "check"
        tools.run(["bash", str(root / "tests/paper/paper_check.sh"), "render", tools.render, tools.denoise, str(cw)])
        check = [l.split() for l in (cw / "rms.txt").read_text().splitlines() if l.strip()]
        timings["ctest-sized check"] = time.perf_counter() - t0

    # 5b. scaling with image size
    scaling = None
    if not args.no_scaling:
        t0 = time.perf_counter()
        sizes = [64, 128] if args.quick else [400, 800, 1600, 4096]
        src_scene = "cloud" if "cloud" in scenes else scenes[0]
        src_spp = 16 if 16 in spps else spps[0]
        if not shutil.which("oiiotool"):
            log("WARNING: no oiiotool on PATH: skipping the scaling table")
            info["scaling_skip"] = "no `oiiotool` on PATH"
        elif not os.access(TIME_V, os.X_OK):
            log("WARNING: %s is missing (apt-get install time): skipping the scaling table" % TIME_V)
            info["scaling_skip"] = "`%s` is missing (Debian package `time`)" % TIME_V
        else:
            src = res[src_scene][src_spp]["PT"]["path"]
            inputs = scaling_inputs(tools, src, sizes, work / "scaling")
            sfilters = ["gradient"] + ([VOLUME] if VOLUME in res[scenes[0]][spps[0]] else [])
            scaling = {"src": src, "filters": sfilters, "channels": tools.channels(src),
                       "w0": exr_read(src, ["mask.Y"]).shape[1],
                       "what": "the %d spp %s test image%s" % (src_spp, src_scene.capitalize(), "" if (
                           src_scene, src_spp) == ("cloud", 16) else ", **not** the 16 spp Cloud one, which this run lacks"),
                       "rows": run_scaling(tools, inputs, sfilters, args.reps, not args.no_oidn, work / "scaling")}
            for n, pth in inputs.items():
                if pth != src:
                    pth.unlink()
        timings["scaling table"] = time.perf_counter() - t0

    # 6. pictures
    t0 = time.perf_counter()
    methods_shown = ["PT"] + FILTERS + [m for m in [VOLUME] + OIDN_METHODS if m in res[scenes[0]][spps[0]]]
    figs = {}
    for scene in scenes:
        ref = info["refs"][scene]["path"]
        ref_png = work / ("%s_ref.png" % scene)
        to_png(tools, ref, ref_png)
        gradient_png(ref, pics / ("fig1_gradient_%s.png" % scene))
        crops = pick_crops(ref, crop)
        info.setdefault("crops", {})[scene] = crops
        for spp in spps:
            pngs, titles = [ref_png], ["Reference 1 (%d spp)" % ref_spp[scene]]
            for m in methods_shown:
                p = work / ("%s_%d_%s.png" % (scene, spp, m))
                to_png(tools, res[scene][spp][m]["path"], p)
                pngs.append(p)
                titles.append("%s%s  RMS %.2f  E %.2f" % (LABEL[m], " (%d spp)" % spp if m == "PT" else "",
                                                          res[scene][spp][m]["rms"], res[scene][spp][m]["E"]))
            name = "panel_%s_%dspp.png" % (scene, spp)
            panel(pngs, titles, crops, crop, pics / name,
                  "%s, %d spp, %s: green = smooth region, magenta = fluctuating contour (zoomed below each image)"
                  % (scene.capitalize(), spp, args.res))
            figs[(scene, spp)] = name
    plot_methods = ["PT"] + FILTERS + ["gradient_tuned", "bilateral_tuned", VOLUME] + OIDN_METHODS + ["floor"]
    plot_rms(res, spps, scenes, plot_methods, pics / "rms_vs_spp.png", show_paper=(spps == [16, 36, 64]))
    plot_rms(res, spps, scenes, plot_methods, pics / "refnoisefree_vs_spp.png", show_paper=False, key="E",
             ylabel="reference-noise-free estimate E (CIE Lab)")
    timings["pictures"] = time.perf_counter() - t0
    timings["total (this run)"] = time.perf_counter() - t_start

    write_results(docs / "results.md", args, res, info, sweeps, check, figs, timings, scenes, spps, scaling)
    log("wrote %s" % (docs / "results.md"))


# ---------------------------------------------------------------- results.md

def fmt(v, nd=2):
    return "–" if v is None else ("%.*f" % (nd, v))


def write_results(path, args, res, info, sweeps, check, figs, timings, scenes, spps, scaling=None):
    L = []
    a = L.append
    paper_spps = all(s in (16, 36, 64) for s in spps)
    has = lambda m: m in res[scenes[0]][spps[0]]
    a("# Reproducing the paper's Table 1 and Figs. 1–7 on our Cloud and Smoke")
    a("")
    a("Written by `scripts/reproduce-paper`%s on %s; do not edit by hand: rerun it." %
      (" --quick" if args.quick else "", time.strftime("%Y-%m-%d")))
    a("")
    a("## Setup")
    a("")
    renders = [info[k][s]["path"] for k in ("refs", "refs2") for s in scenes] + \
        [res[s][p]["PT"]["path"] for s in scenes for p in spps]
    newest = max(f.stat().st_mtime for f in renders)
    oldest = min(f.stat().st_mtime for f in renders)
    a("- Code: " + info["prov"] + " The references and test images were written %s to %s." % (
        time.strftime("%H:%M", time.gmtime(oldest)), time.strftime("%H:%M UTC", time.gmtime(newest))) +
      (" " + args.note if args.note else ""))
    a("- Scenes: gkrender's built-in %s at %s (`testdata/*.json`)." % (" and ".join(s.capitalize() for s in scenes), args.res))
    a("- References: two per scene, independent: reference 1 at seed %d (the RMS is against it, as before) and"
      " reference 2 at seed %d with the same spp (for the reference-noise-free estimate), cached in"
      " `out/paper-cache/`. Render time (gkrender's own"
      " `gkrender:render_time`, %d threads, `nice -n 19` on a 2-core machine shared with other engineers'"
      " builds and benchmarks):" % (REF_SEED, REF_SEED2, args.threads))
    for s in scenes:
        for k, name in (("refs", "reference 1"), ("refs2", "reference 2")):
            r = info[k][s]
            a("  %s %s, %d spp%s: %.0f s (%.1f min)%s." % (
                s.capitalize(), name, args.ref_spp_of[s],
                "" if args.ref_spp_of[s] == 2000 else " (**not the paper's 2000**)",
                r["time"], r["time"] / 60, ", rendered before this run and read from the cache" if r["cached"] else ""))
    if len(spps) >= 2:
        a("- The reference's own noise. Against a noisy reference, RMS² ≈ (error vs the true image)² +"
          " (reference noise)². Fitting the PT rows as RMS² = a + b/spp gives the reference noise √a:")
        for s in scenes:
            x = np.array([1.0 / p for p in spps])
            y = np.array([res[s][p]["PT"]["rms"] ** 2 for p in spps])
            b, a0 = np.polyfit(x, y, 1)
            info.setdefault("floor", {})[s] = a0
            a("  %s: %s (a = %.3f, b = %.1f; the same model's b / %d spp gives %.2f)." % (
                s.capitalize(), ("≈ %.2f Lab units" % math.sqrt(a0)) if a0 > 0 else "the fit cannot tell (a ≤ 0)",
                a0, b, args.ref_spp_of[s], math.sqrt(max(b, 0) / args.ref_spp_of[s])))
        a("  A rough estimate: Lab is not linear and outliers do not fall as 1/spp. Every filtered RMS below includes this floor, which compresses the differences between the filters"
          " (the paper's numbers do too). The table is not corrected for it: subtracting a constant from every RMS² would"
          " not change which filter wins, only pull the ratios further from 1.")
    a("- The reference's own noise, measured with the two references: √(mean over pixels of |Lab(r1) − Lab(r2)|²)"
      " / √2 is the noise of one reference (the difference of two independent references has twice one's"
      " variance). " + "; ".join("%s: **%.2f** Lab units on the beauty (%.2f on the indirect layer)" % (
          s.capitalize(), info["ref_noise"][s]["beauty"], info["ref_noise"][s]["indirect"]) for s in scenes) +
      ". This is the floor every RMS against reference 1 carries; the reference-noise-free estimate E (below)"
      " does not carry it.")
    a("- Test images: %s spp, seed 1000 + spp (independent of the references'). A cached test image whose channel"
      " set differs from what this gkrender writes (an 8×8 probe render) is rendered again, so new layers reach"
      " the filters without clearing the cache by hand; the references are not re-rendered for that%s." % (
          "/".join(map(str, spps)), "" if not info["ref_stale"] else
          " (**this run**: %s were written by a gkrender with another channel set, i.e. an older one, and used"
          " as they were)" % ", ".join("`%s`" % n for n in info["ref_stale"])))
    a("- Filters: `gkdenoise --denoise:filter=NAME` with the paper's §3 parameters, radius 6 (13×13), CIE Lab,"
      " indirect layer only, mask rule (mask 0 → bilateral σD = 2 σL = 20, mask 1 → the filter, blended in linear"
      " light); beauty = direct + filtered indirect:")
    for f in FILTERS:
        a("  %s `%s`;" % (LABEL[f], modifiers(PAPER_PARAMS[f])))
    a("  trilateral's σr is not given in §3; gkdenoise uses the bilateral's 20.")
    if has(VOLUME):
        a("- Volume (ours): `gkdenoise --denoise:filter=%s` with no other modifier (%s). It denoises the direct and"
          " the indirect layer of the beauty separately, over the whole frame (no mask rule of the four filters)." % (
              VOLUME, info.get("volume_desc") or "no description"))
    else:
        a("- Volume (ours): **not run**: %s. Its rows and columns are left out of every table below." %
          info.get("volume_skip", "skipped"))
    a("- RMS: eq. 3, `gkdenoise OUT.exr REF.exr --rmslab` on the beauty RGB, against reference 1.")
    lc = info["lab_check"]
    a("- Reference-noise-free estimate: E = √(max(0, mean over pixels of Σ over L\\*, a\\*, b\\* of (Lab(x) − Lab(r1))"
      " · (Lab(x) − Lab(r2)))). The two references' noise is independent of each other and of x, so the cross"
      " terms average out and E² estimates the squared eq. 3 error against the true image, without the"
      " reference-noise term RMS² carries (RMS² ≈ E² + the noise of one reference²). Lab is computed in numpy"
      " the way gkdenoise does (src/denoise/color.cpp, config/ocio/config.ocio): linear Rec.709 → CIE XYZ by the"
      " Rec.709 primaries matrix with white (0.3127, 0.3290), Y = 1 (what the OCIO chain lin_rec709 → ACEScg →"
      " ACES2065-1 → CIE-XYZ-D65 reduces to: its two Bradford adaptations cancel), then the exact CIE formula"
      " (cube root above (6/29)³, linear below, unclamped) relative to that white. Checked at the start of the"
      " run: numpy's RMS of %s against reference 1 is %.5f, gkdenoise's %.5f (relative difference %.1e, limit"
      " 1e-3); over all %d result images the largest relative difference is %.1e. %s" % (
          lc[0], lc[1], lc[2], lc[3], info["lab_dev_n"], info["lab_dev_max"],
          ("The mean was negative, so E = 0, for: " + "; ".join(
              "%s %d spp %s%s (mean %.3g)" % (s.capitalize(), p, LABEL[m], l, v) for s, p, m, l, v in info["E_negative"]) + ".")
          if info["E_negative"] else "The mean was positive everywhere (no clamping)."))
    a("- Runtime: the filter alone over the whole frame, as `gkdenoise --runstats` reports the `--denoise` step"
      " on a copy of the PT image with `mask.Y` set to 1 (so the mask rule's bilateral fallback does not run;"
      " colour conversion to and from Lab included, file reading and writing excluded), %d threads, the minimum"
      " of %d runs. The real runs' `--denoise` times (with the fallback) are in a separate table.%s OIDN: `pyoidn.denoise`"
      " wall time after a warm-up call (CPU device, all cores), minimum of %d runs (direct+indirect: both calls)."
      " The machine was shared with"
      " other engineers' builds and benchmarks, so absolute times are noisy; ratios less so." %
      (args.threads, args.reps, (" Volume (ours): the `--denoise` step on the PT image itself (it has no mask rule"
                                 " to bypass), minimum of %d runs." % args.reps) if has(VOLUME) else "", args.reps))
    a("")

    # Table 1
    a("## Table 1: RMS and runtime")
    a("")
    a("Ours on our scenes; *paper* = the paper's Table 1 on its own Cloud and Smoke (other scenes, renderer and"
      " machine: a 2 GHz Pentium E2180, single-threaded C++), shown for the pattern, not for equality.")
    a("")
    hdr = "| SPP | Method |"
    sep = "| --- | --- |"
    for s in scenes:
        hdr += " %s RMS | paper | %s runtime (s) | paper |" % (s.capitalize(), s.capitalize())
        sep += " ---: | ---: | ---: | ---: |"
    a(hdr)
    a(sep)
    rows = ["PT"] + FILTERS + [m for m in ["bilateral_tuned", "gradient_tuned", VOLUME] + OIDN_METHODS if has(m)] + ["floor"]
    for spp in spps:
        for m in rows:
            line = "| %s | %s |" % ("spp=%d" % spp if m == "PT" else "", LABEL[m])
            for s in scenes:
                e = res[s][spp][m]
                p = PAPER_TABLE.get(s, {}).get(spp, {}).get(m, (None, None))
                line += " %s | %s | %s | %s |" % (fmt(e["rms"]), fmt(p[0]), fmt(e["time"], 3), fmt(p[1], 0))
            a(line)
    a("")
    a("**Table 1b: the reference-noise-free estimate E** (eq. 3's error against the true image, estimated with the"
      " two references; see Setup), same rows as Table 1 (the *floor* row has no E: its indirect light is"
      " reference 1's own, which correlates with reference 1). The noise of one reference, which Table 1's RMS"
      " carries and E does not: " + ", ".join("%s %.2f" % (s.capitalize(), info["ref_noise"][s]["beauty"]) for s in scenes) +
      " Lab units.")
    a("")
    hdr, sep = "| SPP | Method |", "| --- | --- |"
    for s in scenes:
        hdr += " %s E | %s RMS |" % (s.capitalize(), s.capitalize())
        sep += " ---: | ---: |"
    a(hdr)
    a(sep)
    for spp in spps:
        for m in rows:
            if m == "floor":
                continue
            a("| %s | %s |" % ("spp=%d" % spp if m == "PT" else "", LABEL[m]) + "".join(
                " %s | %s |" % (fmt(res[s][spp][m]["E"]), fmt(res[s][spp][m]["rms"])) for s in scenes))
    a("")
    for s in scenes:
        d = [math.sqrt(max(res[s][p][m]["rms"] ** 2 - res[s][p][m]["E"] ** 2, 0)) for p in spps for m in rows if m != "floor"]
        a("- %s: √(RMS² − E²) over these %d results is %.2f–%.2f (median %.2f); it should be close to the noise of"
          " one reference, %.2f, if both figures behave as the model RMS² = E² + noise² says." % (
              s.capitalize(), len(d), min(d), max(d), float(np.median(d)), info["ref_noise"][s]["beauty"]))
    a("")
    a("**The indirect light alone**, which is all the four filters change: eq. 3 between the filtered indirect"
      " layer (`indirect_denoised`) and the reference's `indirect` (both converted to Lab on their own, so L\\* is"
      " on the indirect light's scale). Proposed/Bilateral is the ratio of these.%s" % (
          "" if not has(VOLUME) or all(res[s][p][VOLUME].get("ind") is not None for s in scenes for p in spps) else
          " Volume (ours) is left out: its output has no `indirect_denoised` layer."))
    a("")
    im = ["PT"] + FILTERS + [m for m in ("bilateral_tuned", "gradient_tuned") if has(m)]
    if has(VOLUME) and all(res[s][p][VOLUME].get("ind") is not None for s in scenes for p in spps):
        im.append(VOLUME)
    a("| Scene | SPP | " + " | ".join(LABEL[m] for m in im) + " | Proposed/Bilateral |")
    a("| --- | ---: |" + " ---: |" * (len(im) + 1))
    for s in scenes:
        for spp in spps:
            e = res[s][spp]
            a("| %s | %d | " % (s.capitalize(), spp) + " | ".join(fmt(e[m]["ind"], 3) for m in im) +
              " | %.3f |" % (e["gradient"]["ind"] / e["bilateral"]["ind"]))
    a("")
    a("The same, as the reference-noise-free estimate E on the indirect layer (the two references' `indirect`"
      " layers; noise of one reference's indirect layer: " +
      ", ".join("%s %.2f" % (s.capitalize(), info["ref_noise"][s]["indirect"]) for s in scenes) + "):")
    a("")
    a("| Scene | SPP | " + " | ".join(LABEL[m] for m in im) + " | Proposed/Bilateral |")
    a("| --- | ---: |" + " ---: |" * (len(im) + 1))
    for s in scenes:
        for spp in spps:
            e = res[s][spp]
            a("| %s | %d | " % (s.capitalize(), spp) + " | ".join(fmt(e[m]["E_ind"], 3) for m in im) +
              " | %s |" % (fmt(e["gradient"]["E_ind"] / e["bilateral"]["E_ind"], 3) if e["bilateral"]["E_ind"] > 0 else "–"))
    a("")
    a("*floor*: the PT image's direct light (which none of the four filters touches) plus the reference's indirect"
      " light, against the reference: the RMS a perfect indirect-only filter would still have. OIDN filters the"
      " whole beauty and is not bound by it.")
    a("")
    if has("gradient_tuned"):
        a("Tuned rows: the best setting of the sweep below for that scene and spp (chosen against the same"
          " reference, so an upper bound on what tuning can give):")
        a("")
        a("| Scene | SPP | Bilateral (tuned) | Proposed (tuned) |")
        a("| --- | ---: | --- | --- |")
        for s in scenes:
            for spp in spps:
                a("| %s | %d | `%s` | `%s` |" % (s.capitalize(), spp, modifiers(res[s][spp]["bilateral_tuned"]["params"]),
                                                 modifiers(res[s][spp]["gradient_tuned"]["params"])))
        a("")

    # ratios
    a("## The ratios that carry the claim")
    a("")
    a("| Scene | SPP | Proposed/Bilateral RMS | paper | Proposed/Ext-bilateral RMS | paper |"
      " Trilateral/Proposed runtime | paper | Proposed/Ext-bilateral runtime | paper |"
      " Proposed/Bilateral E | Proposed/Ext-bilateral E |")
    a("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    eratio = lambda x, y: x / y if y > 0 else None
    ratio = {}
    for s in scenes:
        for spp in spps:
            e = res[s][spp]
            q = (e["gradient"]["rms"] / e["bilateral"]["rms"], e["gradient"]["rms"] / e["extbilateral"]["rms"],
                 e["trilateral"]["time"] / e["gradient"]["time"], e["gradient"]["time"] / e["extbilateral"]["time"])
            ratio[(s, spp)] = q
            p = PAPER_TABLE.get(s, {}).get(spp)
            pq = (p["gradient"][0] / p["bilateral"][0], p["gradient"][0] / p["extbilateral"][0],
                  p["trilateral"][1] / p["gradient"][1], p["gradient"][1] / p["extbilateral"][1]) if p else (None,) * 4
            a("| %s | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                s.capitalize(), spp, fmt(q[0], 3), fmt(pq[0], 3), fmt(q[1], 3), fmt(pq[1], 3),
                fmt(q[2], 2), fmt(pq[2], 2), fmt(q[3], 2), fmt(pq[3], 2),
                fmt(eratio(e["gradient"]["E"], e["bilateral"]["E"]), 3),
                fmt(eratio(e["gradient"]["E"], e["extbilateral"]["E"]), 3)))
    a("")

    a("Runtime of the whole `--denoise` step in the real runs (the chosen filter where mask > 0, the bilateral"
      " fallback where mask < 1, Lab conversions; one run each%s), s:" % (
          "; Volume (ours): its own whole-frame step" if has(VOLUME) else ""))
    a("")
    rf = FILTERS + ([VOLUME] if has(VOLUME) else [])
    a("| Scene | SPP | " + " | ".join(LABEL[f] for f in rf) + " |")
    a("| --- | ---: |" + " ---: |" * len(rf))
    for s in scenes:
        for spp in spps:
            a("| %s | %d | " % (s.capitalize(), spp) + " | ".join(fmt(res[s][spp][f]["pipe"], 3) for f in rf) + " |")
    a("")

    # claims
    a("## Which of the paper's claims hold on our scenes")
    a("")
    cells = [(s, spp) for s in scenes for spp in spps]

    def verdict(pred):
        ok = [c for c in cells if pred(*c)]
        if len(ok) == len(cells):
            return "**holds** in all %d cases" % len(cells)
        if not ok:
            return "**does not hold** in any of the %d cases" % len(cells)
        bad = [c for c in cells if c not in ok]
        return "**holds in %d of %d** cases (not for %s)" % (len(ok), len(cells),
                                                             ", ".join("%s %d spp" % (s.capitalize(), p) for s, p in bad))
    R = lambda s, p, m: res[s][p][m]["rms"]
    T = lambda s, p, m: res[s][p][m]["time"]
    a("1. *Every filter lowers the RMS of the path-traced image*: " +
      verdict(lambda s, p: all(R(s, p, f) < R(s, p, "PT") for f in FILTERS)) + ".")
    a("2. *The proposed filter removes more noise than the bilateral filter* (lower RMS, paper: all 6 cases): " +
      verdict(lambda s, p: R(s, p, "gradient") < R(s, p, "bilateral")) + ".")
    a("   On the indirect light alone (the table above), proposed < bilateral " +
      verdict(lambda s, p: res[s][p]["gradient"]["ind"] < res[s][p]["bilateral"]["ind"]) + ".")
    a("3. *... and than the extended bilateral filter* (paper: all 6 cases): " +
      verdict(lambda s, p: R(s, p, "gradient") < R(s, p, "extbilateral")) + ".")
    a("   On the indirect light alone, proposed < ext-bilateral " +
      verdict(lambda s, p: res[s][p]["gradient"]["ind"] < res[s][p]["extbilateral"]["ind"]) + ".")
    a("4. *The proposed filter is mostly better than the trilateral filter, a little worse in some cases* (paper:"
      " better on Smoke, worse on Cloud): proposed < trilateral " +
      verdict(lambda s, p: R(s, p, "gradient") < R(s, p, "trilateral")) + ".")
    a("5. *Its runtime is less than one-sixth of the trilateral's* (paper: 5.8–6.2×): " +
      verdict(lambda s, p: T(s, p, "trilateral") > 6 * T(s, p, "gradient")) + "; measured ratio %.2f–%.2f×." %
      (min(ratio[c][2] for c in cells), max(ratio[c][2] for c in cells)))
    a("6. *... and only a little worse than the extended bilateral's* (paper: 1.03–1.06×, here taken as ≤ 1.25×): " +
      verdict(lambda s, p: T(s, p, "gradient") <= 1.25 * T(s, p, "extbilateral")) + "; measured ratio %.2f–%.2f×." %
      (min(ratio[c][3] for c in cells), max(ratio[c][3] for c in cells)))
    a("   (How to read 5–6: runtimes compare implementations as much as methods. The trilateral filter is two"
      " passes plus an impulse statistic (ROAD) per pixel per pass, so for equally optimised code a few times a"
      " one-pass filter is what to expect; here all four are SIMD C++ plugins of one codebase (bilateral, trilateral and the proposed share one window driver), the paper's were"
      " its own single-threaded code on a 2008 CPU.)")
    a("7. *The order Bilateral > Ext-bilateral > Trilateral in RMS* (paper: all 6 cases, ties on Smoke): "
      "bilateral > ext-bilateral " + verdict(lambda s, p: R(s, p, "bilateral") > R(s, p, "extbilateral")) +
      "; ext-bilateral > trilateral " + verdict(lambda s, p: R(s, p, "extbilateral") > R(s, p, "trilateral")) + ".")
    if has("oidn"):
        a("8. *(not the paper's: next to OIDN)* the proposed filter beats OIDN on the beauty alone " +
          verdict(lambda s, p: R(s, p, "gradient") < R(s, p, "oidn")) + ", and OIDN with albedo+normal " +
          verdict(lambda s, p: R(s, p, "gradient") < R(s, p, "oidn_aux")) + ".")
    # the targets for the volume filter
    E = lambda s, p, m: res[s][p][m]["E"]
    present = [m for m in OIDN_METHODS if has(m)]
    if not has(VOLUME):
        a("9. *(the volume filter's targets)* not measured: %s." % info.get("volume_skip", "skipped"))
    elif not present:
        a("9. *(the volume filter's targets)* not measured: OIDN was not run (`--no-oidn`).")
    else:
        best = lambda s, p, f: min(present, key=lambda m: f(s, p, m))
        beats = lambda s, p: R(s, p, VOLUME) < R(s, p, best(s, p, R)) and E(s, p, VOLUME) < E(s, p, best(s, p, E))
        a("9. *(not the paper's: the volume filter's targets)* Volume (ours) beats the best OIDN variant (the lowest of"
          " %s in that cell, for each figure separately) on both RMS and E in every cell: %s." % (
              ", ".join(LABEL[m] for m in present),
              "**yes**" if all(beats(*c) for c in cells) else "**no**"))
        a("")
        a("   | Scene | SPP | Volume RMS | best OIDN RMS | Volume E | best OIDN E | Volume / best OIDN E | beats on both |")
        a("   | --- | ---: | ---: | --- | ---: | --- | ---: | --- |")
        for s, p in cells:
            br, be = best(s, p, R), best(s, p, E)
            a("   | %s | %d | %.3f | %.3f (%s) | %.3f | %.3f (%s) | %s | %s |" % (
                s.capitalize(), p, R(s, p, VOLUME), R(s, p, br), LABEL[br], E(s, p, VOLUME), E(s, p, be), LABEL[be],
                fmt(E(s, p, VOLUME) / E(s, p, be), 3) if E(s, p, be) > 0 else "–", "yes" if beats(s, p) else "**no**"))
        a("")
        n08 = [c for c in cells if E(*c, VOLUME) <= 0.8 * E(*c, best(*c, E))]
        a("10. *(the volume filter's targets)* Volume (ours) ≤ 0.8× the best OIDN variant's E in at least 4 of the %d"
          " cells: **%s** (%d of %d%s)." % (
              len(cells), "yes" if len(n08) >= 4 else "no", len(n08), len(cells),
              (": " + ", ".join("%s %d spp" % (s.capitalize(), p) for s, p in n08)) if n08 else ""))
        if any(E(s, p, VOLUME) == 0 for s, p in cells):
            a("    (E = 0 means the mean of (x − r1)(x − r2) was negative and clamped: within the estimate's own noise"
              " of the true image; see Setup.)")
    a("")
    fr = [res[s][p]["floor"]["rms"] / res[s][p]["gradient"]["rms"] for s, p in cells]
    a("Why the beauty ratios sit so close to 1 here: the direct light, which none of the four filters touches, and"
      " the reference's own noise leave a floor under all four. floor / proposed RMS = %.2f–%.2f over the %d cases"
      " (Table 1's *floor* row), so the filters only differ in the remainder; the paper's scenes, with PT RMS ~2×"
      " ours at the same spp, were dominated by indirect noise. On the indirect light alone the differences are"
      " larger (table under Table 1)." % (min(fr), max(fr), len(cells)))
    a("")
    a("The figures' qualitative claim (the proposed filter keeps detail better than ext-bilateral and"
      " trilateral) can be judged from the panels below; the crops are picked automatically from the gradient"
      " AOV, not by hand.")
    a("")

    # sweep
    if sweeps:
        a("## Parameter sweep")
        a("")
        a("13×13 window throughout. Proposed: σD ∈ {1, 2, 3}, σL ∈ {5, 10, 20, 40}, σG ∈ {0.05, 0.1, 0.2, 0.5, 1, 3}"
          " (72 settings). Bilateral: σD ∈ {1, 2, 3}, σL ∈ {5, 10, 20, 40, 80} (15 settings).")
        a("")
        a("**What σG = 3 contributes.** wG = exp(−(1 − cos θ)² / 2σG²) with 1 − cos θ ∈ [0, 2], so at σG = 3"
          " wG ≥ exp(−4/18) = 0.80 for every pair of gradients: it is nearly a constant ~0.9 added to wL, which turns"
          " the filter into roughly a bilateral plus a Gaussian blur of weight ~0.9 with σD, whatever the"
          " gradients. The table compares the paper's setting with the same σD = 2, σL = 10 without wG"
          " (the bilateral at those σ), with small σG where wG does depend on the angle, and with a plain"
          " bilateral at σL = 80 (close to a Gaussian blur):")
        a("")
        a("| Scene | SPP | Bilateral σD=2 σL=10 (no wG) | Proposed σG=3 (paper) | Proposed σG=0.2 | Proposed σG=0.05 | Bilateral σD=2 σL=80 | best Proposed | best Bilateral |")
        a("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")

        def lookup(s, p, f, *key, **kv):
            for prm, v in sweeps[(s, p, f) + key]:
                if all(abs(prm[k] - x) < 1e-9 for k, x in kv.items()):
                    return v
            return None

        def sweep_rows(*key):
            for s in scenes:
                for spp in spps:
                    a("| %s | %d | %s | %s | %s | %s | %s | %s | %s |" % (
                        s.capitalize(), spp,
                        fmt(lookup(s, spp, "bilateral", *key, sigma_d=2, sigma_l=10), 3),
                        fmt(lookup(s, spp, "gradient", *key, sigma_d=2, sigma_l=10, sigma_g=3), 3),
                        fmt(lookup(s, spp, "gradient", *key, sigma_d=2, sigma_l=10, sigma_g=0.2), 3),
                        fmt(lookup(s, spp, "gradient", *key, sigma_d=2, sigma_l=10, sigma_g=0.05), 3),
                        fmt(lookup(s, spp, "bilateral", *key, sigma_d=2, sigma_l=80), 3),
                        fmt(min(v for _, v in sweeps[(s, spp, "gradient") + key]), 3),
                        fmt(min(v for _, v in sweeps[(s, spp, "bilateral") + key]), 3)))
        sweep_rows()
        a("")
        a("The same settings as the reference-noise-free estimate E (every sweep result's beauty written and compared"
          " with both references; *best* = the lowest E of the sweep, which need not be the setting with the lowest"
          " RMS):")
        a("")
        a("| Scene | SPP | Bilateral σD=2 σL=10 (no wG) | Proposed σG=3 (paper) | Proposed σG=0.2 | Proposed σG=0.05 | Bilateral σD=2 σL=80 | best Proposed | best Bilateral |")
        a("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        sweep_rows("E")
        a("")
        a("Best σG per σD, σL (the σG column of the best proposed setting at each σD, σL; Cloud and Smoke at the"
          " highest spp):")
        a("")
        for s in scenes:
            spp = spps[-1]
            by = {}
            for prm, v in sweeps[(s, spp, "gradient")]:
                k = (prm["sigma_d"], prm["sigma_l"])
                if k not in by or v < by[k][1]:
                    by[k] = (prm["sigma_g"], v)
            a("- %s %d spp: " % (s.capitalize(), spp) + "; ".join(
                "σD %g σL %g → σG %g (RMS %.3f, E %s)" % (
                    k[0], k[1], g, v, fmt(lookup(s, spp, "gradient", "E", sigma_d=k[0], sigma_l=k[1], sigma_g=g), 3))
                for k, (g, v) in sorted(by.items())))
        a("")
        a("Tuned vs paper: proposed (tuned) / bilateral (tuned) RMS = " + ", ".join(
            "%s %d: %.3f" % (s.capitalize(), p, R(s, p, "gradient_tuned") / R(s, p, "bilateral_tuned")) for s, p in cells) +
          "; E = " + ", ".join("%s %d: %s" % (s.capitalize(), p, fmt(
              E(s, p, "gradient_tuned") / E(s, p, "bilateral_tuned") if E(s, p, "bilateral_tuned") > 0 else None, 3))
              for s, p in cells) + ". (The tuned settings are chosen by RMS against reference 1, as before.)")
        a("")

    # OIDN
    if has("oidn"):
        a("## Intel Open Image Denoise")
        a("")
        a("`pyoidn` %s (PyPI), `RT` filter, `hdr=True`, `quality=\"high\"`, CPU. It denoises the whole beauty (direct"
          " and indirect; our filters touch only the indirect layer)." % pyoidn_version())
        a("")
        a("- *OIDN (beauty)*: the noisy beauty alone.")
        a("- *OIDN (albedo+normal)*: with auxiliary features built from gkrender's AOVs, `cleanAux=True` because"
          " those AOVs are deterministic (found by ray marching, not by the random walk: docs/aovs.md):")
        a("  - **albedo** = mask · (medium single-scattering albedo) + (1 − mask) · (environment radiance)."
          " A volume has no surface albedo; what OIDN's albedo is for is telling texture from noise, and the"
          " closest volume analogue is the colour the medium would reflect under white light, weighted by how much"
          " of the pixel the medium covers (mask = opacity of the surface). For sky pixels OIDN asks for the"
          " background colour itself; the environment here is a constant colour.%s" % (
              "" if "oidn_albedo" not in info else " Values: " + "; ".join(
                  "%s medium %s, sky %s" % (s.capitalize(), v[0], v[1]) for s, v in info["oidn_albedo"].items())))
        a("  - **normal** = −gradient · mask: the gradient AOV points into the medium, so its negative is the outward"
          " normal of the density iso-surface the mask and gradient are defined on (the paper's \"surface\"), the"
          " closest thing a cloud has to a shading normal; it fades to zero where the pixel does not see the medium,"
          " as an anti-aliased normal does. World space (OIDN does not need a particular space).")
        a("- *OIDN (our guides)*: the beauty with the same mask-based **albedo** and, as the **normal**, the"
          " `gradient` layer itself (X, Y, Z: the unit density-gradient direction, pointing into the medium, zero"
          " where the pixel does not see it), `cleanAux=True`.")
        a("- *OIDN (direct+indirect)*: OIDN (`hdr=True`) run separately on the `direct` layer and on the `indirect`"
          " layer, each with the guides of *OIDN (our guides)* and `cleanAux=True`; the beauty is the sum of the two"
          " results. Its runtime is both calls together.")
        a("")

    # check
    if check:
        a("## The ctest-sized check (tests/paper)")
        a("")
        a("`ctest -R paper` runs the same pipeline small: 64×64, a 256 spp reference, 16 spp, the paper's"
          " parameters. This run's numbers (`tests/paper/paper_check.sh render`; RMS only: the check renders one"
          " reference, so it has no reference-noise-free estimate):")
        a("")
        a("| Scene | PT | Bilateral | Ext-bilateral | Trilateral | Proposed | Proposed < Bilateral? |")
        a("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
        d = {(r[0], r[1]): float(r[2]) for r in check}
        for s in sorted({r[0] for r in check}):
            a("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %s |" % (
                s.capitalize(), d[(s, "PT")], d[(s, "bilateral")], d[(s, "extbilateral")], d[(s, "trilateral")],
                d[(s, "gradient")], "yes" if d[(s, "gradient")] < d[(s, "bilateral")] else "**no**"))
        a("")
        a("`paper.filters_lower_rms` asserts the first four columns against PT; `paper.gradient_beats_bilateral.SCENE`"
          " asserts the last. Where the last column says **no**, the paper's claim fails at this size and the test is"
          " registered as an expected failure (`WILL_FAIL`, label `known_failure`, tests/paper/CMakeLists.txt): the"
          " assertion is not weakened, CI stays green, and the test turns red if the claim starts to hold.")
        a("")

    # scaling
    if scaling or "scaling_skip" in info:
        a("## Scaling with image size")
        a("")
    if "scaling_skip" in info:
        a("Not measured: %s." % info["scaling_skip"])
        a("")
    elif scaling:
        rows = scaling["rows"]
        sizes = sorted(rows)
        n0 = sizes[0]
        cols = scaling["filters"] + (["oidn"] if "oidn" in rows[n0] else [])
        name = lambda m: "OIDN (beauty)" if m == "oidn" else LABEL[m]
        reps_used = sorted({rows[n]["reps"] for n in sizes}, reverse=True)
        a("Inputs: `%s` (%s, %d×%d) resized to each other size with `oiiotool IN --resize:filter=box WxH -o OUT`"
          " (every channel; a box filter on upscaling repeats source pixels, i.e. nearest neighbour; the filters'"
          " cost hardly depends on the content). gkdenoise: the `--runstats` *--denoise took* time of the normal run"
          " (Proposed with the paper's parameters and the mask rule's bilateral fallback, as in the real runs;"
          " Volume (ours) with no modifiers), %d threads, and the peak resident set size of the whole process"
          " (`/usr/bin/time -v`, *Maximum resident set size*; it includes the input image, all %d channels"
          " read as float). OIDN (beauty): `pyoidn.denoise` wall time in this process after a warm-up call at that"
          " size (all cores), and the peak RSS (`ru_maxrss`, through `/usr/bin/time -v`) of a child Python process"
          " that loads the beauty (RGB float32, from an .npy) and runs one call (in brackets: its own `ru_maxrss`"
          " before the call, i.e. Python, numpy, pyoidn and the image). Time: minimum of %s"
          " runs. *per px* = time per pixel relative to %d×%d: 1.00 everywhere means linear in the pixel count." % (
              scaling["src"].name, scaling["what"], scaling["w0"], scaling["w0"], args.threads, len(scaling["channels"]),
              "/".join(map(str, reps_used)) + ("" if len(reps_used) == 1 else " (the smaller number at %d×%d)" % (
                  sizes[-1], sizes[-1])), n0, n0))
        a("")
        hdr, sep = "| Size | Mpixel |", "| --- | ---: |"
        for m in cols:
            hdr += " %s time (s) | per px | peak RSS (MB) |" % name(m)
            sep += " ---: | ---: | ---: |"
        a(hdr)
        a(sep)
        for n in sizes:
            line = "| %d×%d | %.2f |" % (n, n, n * n / 1e6)
            for m in cols:
                e, e0 = rows[n][m], rows[n0][m]
                rel = (e["time"] / (n * n)) / (e0["time"] / (n0 * n0)) if e0["time"] > 0 else None
                mem = "%.0f" % e["mem"] + (" (%.0f)" % e["mem_before"] if "mem_before" in e else "")
                line += " %s | %s | %s |" % (fmt(e["time"], 3), fmt(rel, 2), mem)
            a(line)
        a("")

    # pictures
    a("## Pictures")
    a("")
    a("All images are the beauty through the shipped OCIO config's display transform (display sRGB, view"
      " Standard: `gkdenoise X.exr --colorconvert lin_rec709 sRGB -d uint8`), no tone mapping. Below each image,"
      " zoomed ×%d (nearest neighbour): green = a smooth region (the window fully inside the medium whose"
      " gradients vary least), magenta = a fluctuating contour (the window, at least 70 %% medium, whose"
      " gradients vary most between neighbouring medium pixels)." % max(1, int(round((int(args.res.split("x")[0]) / 2) / max(16, int(args.res.split("x")[0]) // 5)))))
    a("")
    a("Fig. 1, the gradient AOV of the reference as colour, RGB = (G + 1)/2 of the world-space unit gradient"
      " (data, shown without colour management; white = no medium):")
    a("")
    a(" ".join("![%s gradient](results/fig1_gradient_%s.png)" % (s, s) for s in scenes))
    a("")
    for spp in sorted(spps, reverse=True):
        for s in scenes:
            a("%s, %d spp (like the paper's Figs. %s):" % (s.capitalize(), spp,
                                                          {64: "2–3", 36: "4–5", 16: "6–7"}.get(spp, "2–7")))
            a("")
            a("![%s %d spp](results/%s)" % (s, spp, figs[(s, spp)]))
            a("")
    a("RMS against spp, every method (dotted grey: the paper's Table 1, its own scenes):")
    a("")
    a("![RMS vs spp](results/rms_vs_spp.png)")
    a("")
    a("The reference-noise-free estimate E against spp, every method (no paper curves: the paper had one reference;"
      " E = 0, where the mean was clamped, is drawn at 0.001):")
    a("")
    a("![E vs spp](results/refnoisefree_vs_spp.png)")
    a("")

    # scripts/measure-flicker's section, kept across reproductions
    animation = path.parent / "results" / "animation.md"
    if animation.exists():
        L.extend(animation.read_text().rstrip("\n").split("\n"))
        a("")

    # timings
    a("## Run time of this reproduction")
    a("")
    for k, v in timings.items():
        a("- %s: %.0f s" % (k, v))
    refs = [info[k][s] for k in ("refs", "refs2") for s in scenes]
    ref_total = sum(r["time"] for r in refs)
    ref_new = sum(r["time"] for r in refs if not r["cached"])
    a("- references (both per scene): %.0f s = %.1f min, of which %.0f s rendered in this run and %.0f s earlier"
      " (cached)" % (ref_total, ref_total / 60, ref_new, ref_total - ref_new))
    total = timings["total (this run)"] + sum(r["time"] for r in refs if r["cached"])
    a("- whole reproduction, references included: %.0f s = %.1f min (budget: about 30 min)%s" % (
        total, total / 60, "" if total <= 1800 else ": **over budget**, see above for where the time goes"))
    a("")
    path.write_text("\n".join(L))


def provenance(root):
    def git(*a):
        p = subprocess.run(["git", "-C", str(root)] + list(a), capture_output=True, text=True)
        return p.stdout.strip() if p.returncode == 0 else "?"
    dirty = git("status", "--porcelain", "--", "src", "plugins", "include")
    parts = ["commit %s%s" % (git("rev-parse", "--short", "HEAD"),
                              " (with uncommitted changes under src/, plugins/ or include/)" if dirty else "")]
    for b in ("gkrender", "gkdenoise"):
        f = root / "build/bin" / b
        parts.append("build/bin/%s built %s (copied at the start of the run and used from the copy)" % (
            b, time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime(f.stat().st_mtime))))
    plugins = sorted((root / "build/lib/gkdenoise/plugins").glob("*.so"), key=lambda f: f.stat().st_mtime)
    if plugins:
        parts.append("newest filter plugin built %s" % time.strftime("%Y-%m-%d %H:%M UTC",
                                                                     time.gmtime(plugins[-1].stat().st_mtime)))
    return "; ".join(parts) + (". The reference cache is keyed by scene, size, spp and seed only: delete"
                               " `out/paper-cache/` after changing the renderer.")


def pyoidn_version():
    try:
        from importlib.metadata import version
        return version("pyoidn")
    except Exception:
        return "?"


if __name__ == "__main__":
    main()
