#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Times gkdenoise's whole --denoise step on a gkrender frame against OpenCV's
bilateral kernel on an image of the same size, alternating, in one run
(issue 12's first target: the step within 1.5x the kernel).

    gkrender --scene cloud --res 2000x2000 --spp 2 -o frame2k.exr
    python bench/denoise/bench_denoise_step.py frame2k.exr --reps 7
    python bench/denoise/bench_denoise_step.py frame2k.exr --baseline OLD/bin/gkdenoise
    python bench/denoise/bench_denoise_step.py frame400.exr frame2k.exr frame4k.exr

(--baseline times another build's step in the same alternating runs. Several
frames are timed in turn within each rep, and the last lines compare their
medians per pixel: issue 12's target of a time per pixel flat within 15 %.)

Needs numpy and opencv-python-headless (PyPI). The --denoise time is the one
`--runstats` prints for that command (layer lookup, checks, Lab, filters,
blend and assembly), less the reading of the input that it does itself. OpenCV gets a
float32 3-channel image of the frame's size, d = 13 (the gradient filter's
13x13 window), on the same number of threads.
"""
import argparse
import os
import re
import statistics
import subprocess
import time

import cv2
import numpy as np


def denoise_step_seconds(gkdenoise, frame, filter_name, threads, whole_frame=False):
    env = dict(os.environ)
    if whole_frame:
        env["GKDENOISE_WHOLE_FRAME"] = "1"
    result = subprocess.run(
        [gkdenoise, frame, "--threads", str(threads), "--runstats",
         f"--denoise:filter={filter_name}"],
        capture_output=True, text=True, check=True, env=env)
    match = re.search(r"--denoise took ([0-9.]+)s( \(reading its input ([0-9.]+)s\))?",
                      result.stderr)
    if not match:
        raise SystemExit("no --denoise time in:\n" + result.stderr)
    # A file read right before --denoise is read by it (with room for the
    # layers it adds); that reading is not the step's.
    stages = {name: float(seconds) for name, seconds in re.findall(
        r"(layers|Lab|filters|assembly|[a-z]+) ([0-9.]+)s",
        result.stderr[result.stderr.find("--denoise: "):].split("\n")[0])}
    return float(match.group(1)) - float(match.group(3) or 0), stages


def opencv_seconds(image):
    start = time.perf_counter()
    cv2.bilateralFilter(image, d=13, sigmaColor=20.0, sigmaSpace=2.0)
    return time.perf_counter() - start


def frame_size(frame):
    return tuple(int(v) for v in subprocess.run(
        ["oiiotool", frame, "--echo", "{TOP.width} {TOP.height}"],
        capture_output=True, text=True, check=True).stdout.split()[:2])


class FrameTimes:
    """One frame's runs: this build's step (and stages), the baseline's, the
    kernel's on a random image of the frame's size."""

    def __init__(self, frame):
        self.frame = frame
        self.width, self.height = frame_size(frame)
        rng = np.random.default_rng(1)
        self.image = (rng.random((self.height, self.width, 3), dtype=np.float32)
                      * 100).astype(np.float32)
        opencv_seconds(self.image)  # warm-up
        self.step, self.kernel, self.whole, self.baseline, self.stages = [], [], [], [], {}
        self.load = []  # the 1-minute load average after each rep

    def ns_per_pixel(self):
        return 1e9 * statistics.median(self.step) / (self.width * self.height)


def time_once(args, times, rep):
    # The baseline runs before this build in even reps and after it in odd
    # ones, so that what one run leaves behind (page cache, a warm heap in
    # the kernel) does not always favour the same build.
    if args.baseline and rep % 2 == 0:
        times.baseline.append(denoise_step_seconds(args.baseline, times.frame, args.filter,
                                                   args.threads)[0])
    seconds, by_stage = denoise_step_seconds(args.gkdenoise, times.frame, args.filter,
                                             args.threads)
    if args.baseline and rep % 2 == 1:
        times.baseline.append(denoise_step_seconds(args.baseline, times.frame, args.filter,
                                                   args.threads)[0])
    times.step.append(seconds)
    for name, value in by_stage.items():
        times.stages.setdefault(name, []).append(value)
    times.kernel.append(opencv_seconds(times.image))
    if args.whole_frame:
        times.whole.append(denoise_step_seconds(args.gkdenoise, times.frame, args.filter,
                                                args.threads, whole_frame=True)[0])
    times.load.append(os.getloadavg()[0])


def runs(values):
    return ", ".join(f"{v:.3f}" for v in values)


def report(args, t):
    s, k = statistics.median(t.step), statistics.median(t.kernel)
    print(f"{t.frame}: {t.width}x{t.height}, {args.threads} threads, {args.reps} "
          f"alternating runs, load {min(t.load):.1f}-{max(t.load):.1f}")
    print(f"--denoise:filter={args.filter} step: median {s:.3f} s (runs {runs(t.step)})")
    print(f"cv2.bilateralFilter d=13: median {k:.3f} s (runs {runs(t.kernel)})")
    print(f"ratio step / kernel: {s / k:.2f}; {t.ns_per_pixel():.0f} ns a pixel")
    if t.baseline:
        b = statistics.median(t.baseline)
        print(f"baseline {args.baseline} step: median {b:.3f} s (runs {runs(t.baseline)}), "
              f"ratio to kernel {b / k:.2f}; this build {b / s:.2f}x as fast")
    if t.stages:
        print("stages (medians; the plugins' runs are within filters): " +
              ", ".join(f"{name} {statistics.median(values):.3f} s"
                        for name, values in t.stages.items()))
    if t.whole:
        w = statistics.median(t.whole)
        print(f"whole-frame step (GKDENOISE_WHOLE_FRAME=1): median {w:.3f} s "
              f"(runs {runs(t.whole)}), ratio to kernel {w / k:.2f}")


def report_flatness(frames):
    """Issue 12's per-pixel target, from the medians of the same runs, over
    every frame given (so give it frames of the same framing to compare)."""
    per_pixel = [t.ns_per_pixel() for t in frames]
    kernel = [1e9 * statistics.median(t.kernel) / (t.width * t.height) for t in frames]
    print("per pixel, step: " + ", ".join(
        f"{t.width}x{t.height} {v:.0f} ns" for t, v in zip(frames, per_pixel)) +
          f"; spread (max / min) {max(per_pixel) / min(per_pixel):.2f}x")
    print("per pixel, OpenCV kernel: " + ", ".join(f"{v:.0f} ns" for v in kernel) +
          f"; spread {max(kernel) / min(kernel):.2f}x")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("frames", nargs="+", metavar="frame",
                        help="one or more frames; several are timed in turn within each "
                             "rep, and their time per pixel compared")
    parser.add_argument("--gkdenoise", default="build/bin/gkdenoise")
    parser.add_argument("--filter", default="gradient")
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--baseline", metavar="GKDENOISE",
                        help="another build's gkdenoise, timed in the same alternating "
                             "runs (its step and its ratio to the kernel)")
    parser.add_argument("--whole-frame", action="store_true",
                        help="also time the step with GKDENOISE_WHOLE_FRAME=1 (the "
                             "paper's filters over the whole frame, as before issue 12)")
    args = parser.parse_args()

    cv2.setNumThreads(args.threads)
    frames = [FrameTimes(frame) for frame in args.frames]
    for rep in range(args.reps):
        # Each rep starts with another frame, so that none always runs right
        # after the largest one (whose heap and page cache it may find).
        first = rep % len(frames)
        for times in frames[first:] + frames[:first]:
            time_once(args, times, rep)
    for times in frames:
        report(args, times)
    if len(frames) > 1:
        report_flatness(frames)


if __name__ == "__main__":
    main()
