#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The whole --denoise step of gkdenoise's volume and gradient filters against
Intel Open Image Denoise (pyoidn, hdr, beauty) on the same gkrender image, in
one run, alternating, and the time gkrender spends on its guide layers. The
step is timed without its reading of the EXR file (gkdenoise --runstats
reports that part), as OIDN is timed on pixels already in memory.

    .venv-paper/bin/python bench/denoise/bench_denoisers.py [--res 400x400] [--reps 5]

Uses build/bin and the venv that scripts/reproduce-paper makes. Prints the
median and the range of each, and the ratios to OIDN's median. This machine is
shared: quote medians and the ratios measured in the same run.
"""

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "bin"


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(map(str, cmd)), p.stderr))
    return p.stdout + p.stderr


def denoise_seconds(exr, filt, threads, gkdenoise=BIN / "gkdenoise"):
    """The --denoise step less its reading of the EXR file: OIDN is timed on
    pixels already in memory."""
    out = run([gkdenoise, "-q", "--runstats", "--threads", str(threads), exr,
               "--denoise:filter=" + filt])
    step = re.search(r"--denoise took ([0-9.]+)s(?: \(reading its input ([0-9.]+)s\))?", out)
    return float(step.group(1)) - float(step.group(2) or 0)


def render_seconds(exr, res, spp, guides, threads):
    cmd = [BIN / "gkrender", "-q", "--scene", "cloud", "--res", res, "--spp", str(spp),
           "--threads", str(threads), "-o", exr] + ([] if guides else ["--no-guides"])
    t0 = time.perf_counter()
    run(cmd)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", default="400x400")
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--baseline", metavar="GKDENOISE",
                    help="another build's gkdenoise (its plugins beside it, as in build/): "
                         "its volume filter is timed in the same alternating runs")
    args = ap.parse_args()
    import numpy as np
    import OpenEXR
    import pyoidn

    work = Path(tempfile.mkdtemp(prefix="bench-denoisers-"))
    exr = str(work / "cloud.exr")
    # "volume:scale=1": the same filter fitted at full resolution (its default below 256^2).
    times = {"render (guides)": [], "render (--no-guides)": [], "volume": [],
             "volume:scale=1": [], "gradient": [], "OIDN": []}
    if args.baseline:
        times["volume (baseline)"] = []
    for _ in range(args.reps):
        times["render (--no-guides)"].append(render_seconds(exr, args.res, args.spp, False, args.threads))
        times["render (guides)"].append(render_seconds(exr, args.res, args.spp, True, args.threads))
    with OpenEXR.File(exr, separate_channels=True) as f:
        ch = f.channels()
        color = np.ascontiguousarray(np.stack([ch[c].pixels for c in "RGB"], -1), np.float32)
    pyoidn.denoise(color, hdr=True, quality="high")  # warm-up: loads the weights
    for _ in range(args.reps):
        for filt in ("volume", "volume:scale=1", "gradient"):
            times[filt].append(denoise_seconds(exr, filt, args.threads))
        if args.baseline:
            times["volume (baseline)"].append(
                denoise_seconds(exr, "volume", args.threads, args.baseline))
        t0 = time.perf_counter()
        pyoidn.denoise(color, hdr=True, quality="high")
        times["OIDN"].append(time.perf_counter() - t0)
    oidn = statistics.median(times["OIDN"])
    print("cloud %s, %d spp, %d threads, %d alternating runs" % (args.res, args.spp, args.threads, args.reps))
    for name, v in times.items():
        med = statistics.median(v)
        ratio = "  %.2fx OIDN" % (med / oidn) if name.split()[0].split(":")[0] in ("volume", "gradient", "OIDN") else ""
        print("  %-22s median %.3f s (%.3f-%.3f)%s" % (name, med, min(v), max(v), ratio))
    guides = statistics.median(times["render (guides)"]) - statistics.median(times["render (--no-guides)"])
    print("  guides cost %.2f s of the render" % guides)


if __name__ == "__main__":
    main()
