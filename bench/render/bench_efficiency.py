#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Efficiency of gkrender builds against each other, in one alternating run:
render time times per-pixel variance, on the same scene, seeds 1..N each.

    python bench/render/bench_efficiency.py OLD/gkrender build/bin/gkrender --seeds 4

The variance of a pixel is its spread across the seeds (unbiased, N - 1),
averaged over pixels and channels; for an unbiased renderer it is the MSE.
Efficiency is 1 / (variance x median render time), reported relative to the
first build: how much sooner a build reaches the first one's noise. The time
is gkrender's own ("in X s": the render, without loading the scene). A
change of sampling that keeps the expectation shows as equal means (within
the printed standard error) and a different variance; a change of speed alone
as equal variance. Needs numpy and OpenEXR (PyPI; .venv-paper has both).
"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

import Imath
import numpy as np
import OpenEXR

TIME_RE = re.compile(r" in ([0-9.]+)s ")


def read_rgb(path):
    exr = OpenEXR.InputFile(path)
    window = exr.header()["dataWindow"]
    width, height = window.max.x - window.min.x + 1, window.max.y - window.min.y + 1
    float_type = Imath.PixelType(Imath.PixelType.FLOAT)
    return np.stack([np.frombuffer(exr.channel(c, float_type), np.float32).reshape(height, width)
                     for c in "RGB"], axis=-1)


def render(gkrender, args, seed, out):
    command = [gkrender, "--scene", args.scene, "--res", args.res, "--spp", str(args.spp),
               "--seed", str(seed), "--threads", str(args.threads), "--no-guides", "-o", out]
    try:
        result = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise SystemExit(f"cannot run {gkrender}: {error}")
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{result.stdout}{result.stderr}")
    match = TIME_RE.search(result.stderr)
    if not match:
        raise SystemExit(f"no render time in the output of {gkrender}:\n{result.stderr}")
    return float(match.group(1)), read_rgb(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("gkrender", nargs="+", help="builds to compare; the first is the baseline")
    parser.add_argument("--scene", default="cloud")
    parser.add_argument("--res", default="200x200")
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    if args.seeds < 2:
        parser.error("--seeds must be at least 2: the variance is the spread across seeds")

    builds = list(enumerate(args.gkrender))  # by index: the same binary twice is an A/A check
    times = {index: [] for index, _ in builds}
    images = {index: [] for index, _ in builds}
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as work:
        for seed in range(1, args.seeds + 1):
            # Alternating, in reverse order every other seed: drift hits all alike.
            for index, build in builds if seed % 2 else builds[::-1]:
                seconds, rgb = render(build, args, seed, os.path.join(work, f"{index}.exr"))
                times[index].append(seconds)
                images[index].append(rgb)

    print(f"{args.scene} {args.res}, {args.spp} spp, {args.threads} threads, seeds 1..{args.seeds}, "
          f"load {load_before:.1f} before, {os.getloadavg()[0]:.1f} after")
    baseline = None
    for index, build in builds:
        stack = np.stack(images[index]).astype(np.float64)
        pixel_variance = stack.var(axis=0, ddof=1)
        variance = pixel_variance.mean()
        mean = stack.mean()
        # The image mean's standard error, from the variances of the pixels'
        # channel means (pixels are independent, their channels are not; the
        # few image means alone would give a shaky one).
        pixel_means = stack.mean(axis=3)
        mean_error = (np.sqrt(pixel_means.var(axis=0, ddof=1).sum() / args.seeds) /
                      pixel_means[0].size)
        seconds = statistics.median(times[index])
        efficiency = 1.0 / (variance * seconds)
        if baseline is None:
            baseline = efficiency
        runs = " ".join(f"{t:.2f}" for t in times[index])
        print(f"{build}: median {seconds:.2f} s (runs {runs}), pixel variance {variance:.6f}, "
              f"image mean {mean:.5f} +- {mean_error:.5f}, efficiency x{efficiency / baseline:.2f}")


if __name__ == "__main__":
    main()
