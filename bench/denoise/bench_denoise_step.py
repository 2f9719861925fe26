#!/usr/bin/env python3
"""Times gkdenoise's whole --denoise step on a gkrender frame against OpenCV's
bilateral kernel on an image of the same size, alternating, in one run
(issue 12's first target: the step within 1.5x the kernel).

    gkrender --scene cloud --res 2000x2000 --spp 2 -o frame2k.exr
    python bench/denoise/bench_denoise_step.py frame2k.exr --reps 7
    python bench/denoise/bench_denoise_step.py frame2k.exr --baseline OLD/bin/gkdenoise

(--baseline times another build's step in the same alternating runs.)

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


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("frame")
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

    width, height = (int(v) for v in subprocess.run(
        ["oiiotool", args.frame, "--echo", "{TOP.width} {TOP.height}"],
        capture_output=True, text=True, check=True).stdout.split()[:2])
    cv2.setNumThreads(args.threads)
    rng = np.random.default_rng(1)
    image = (rng.random((height, width, 3), dtype=np.float32) * 100).astype(np.float32)
    opencv_seconds(image)  # warm-up

    step, kernel, whole, baseline, stages = [], [], [], [], {}
    for rep in range(args.reps):
        # The baseline runs before this build in even reps and after it in
        # odd ones, so that what one run leaves behind (page cache, a warm
        # heap in the kernel) does not always favour the same build.
        if args.baseline and rep % 2 == 0:
            baseline.append(denoise_step_seconds(args.baseline, args.frame, args.filter,
                                                 args.threads)[0])
        seconds, by_stage = denoise_step_seconds(args.gkdenoise, args.frame, args.filter,
                                                 args.threads)
        if args.baseline and rep % 2 == 1:
            baseline.append(denoise_step_seconds(args.baseline, args.frame, args.filter,
                                                 args.threads)[0])
        step.append(seconds)
        for name, value in by_stage.items():
            stages.setdefault(name, []).append(value)
        kernel.append(opencv_seconds(image))
        if args.whole_frame:
            whole.append(denoise_step_seconds(args.gkdenoise, args.frame, args.filter,
                                              args.threads, whole_frame=True)[0])
    s, k = statistics.median(step), statistics.median(kernel)
    print(f"{width}x{height}, {args.threads} threads, {args.reps} alternating runs, "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"--denoise:filter={args.filter} step: median {s:.3f} s "
          f"(runs {', '.join(f'{v:.3f}' for v in step)})")
    print(f"cv2.bilateralFilter d=13: median {k:.3f} s "
          f"(runs {', '.join(f'{v:.3f}' for v in kernel)})")
    print(f"ratio step / kernel: {s / k:.2f}; {1e9 * s / (width * height):.0f} ns a pixel")
    if baseline:
        b = statistics.median(baseline)
        print(f"baseline {args.baseline} step: median {b:.3f} s (runs "
              f"{', '.join(f'{v:.3f}' for v in baseline)}), ratio to kernel {b / k:.2f}; "
              f"this build {b / s:.2f}x as fast")
    if stages:
        print("stages (medians; the plugins' runs are within filters): " +
              ", ".join(f"{name} {statistics.median(values):.3f} s"
                        for name, values in stages.items()))
    if whole:
        w = statistics.median(whole)
        print(f"whole-frame step (GKDENOISE_WHOLE_FRAME=1): median {w:.3f} s "
              f"(runs {', '.join(f'{v:.3f}' for v in whole)}), ratio to kernel "
              f"{w / k:.2f}")


if __name__ == "__main__":
    main()
