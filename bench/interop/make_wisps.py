# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Writes wisps.vdb: a thin, wispy medium unlike testdata's cloud and smoke.

Filaments of ridged, domain-warped noise inside a soft ellipsoid, most of it
at low density, so that much of the image sees thin medium (optical depths
of 0.02-0.5) and a long, ragged rim. It is the third scene of bench/interop
(docs/interop.md). Deterministic: the noise lattice has a fixed seed.

Needs OpenVDB's Python module, which Debian packages for its own Python:

    apt-get install python3-openvdb python3-numpy
    /usr/bin/python3 bench/interop/make_wisps.py out/interop/wisps.vdb
"""

import argparse

import numpy as np
import pyopenvdb as vdb

# Voxels along x, y, z and the voxel size in the grid's own units: the grid
# spans about 2.0 x 1.2 x 1.2, as the built-in cloud does.
SHAPE = (200, 120, 120)
VOXEL = 0.01


def lattice_noise(points, frequency, rng):
    """Value noise in [-1, 1]: random values on an integer lattice,
    interpolated with a quintic fade. `points` is (..., 3)."""
    size = 64
    table = rng.uniform(-1.0, 1.0, size=(size, size, size)).astype(np.float32)
    p = points * frequency
    cell = np.floor(p).astype(np.int64)
    f = p - cell
    fade = f * f * f * (f * (f * 6 - 15) + 10)
    out = np.zeros(points.shape[:-1], dtype=np.float32)
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                corner = table[(cell[..., 0] + dx) % size, (cell[..., 1] + dy) % size,
                               (cell[..., 2] + dz) % size]
                wx = fade[..., 0] if dx else 1 - fade[..., 0]
                wy = fade[..., 1] if dy else 1 - fade[..., 1]
                wz = fade[..., 2] if dz else 1 - fade[..., 2]
                out += corner * wx * wy * wz
    return out


def fbm(points, frequency, octaves, seed):
    rng = np.random.default_rng(seed)
    total = np.zeros(points.shape[:-1], dtype=np.float32)
    amplitude = 0.5
    for _ in range(octaves):
        total += amplitude * lattice_noise(points, frequency, rng)
        frequency *= 2.03
        amplitude *= 0.5
    return total


def wisps_density():
    axes = [(np.arange(n, dtype=np.float32) - n / 2 + 0.5) * VOXEL for n in SHAPE]
    p = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    # Stretched along x and warped, so the filaments stream like cirrus.
    warp = np.stack([fbm(p, 1.7, 3, seed) for seed in (11, 12, 13)], axis=-1)
    q = p + 0.35 * warp
    q = q * np.array([0.55, 1.6, 1.2], dtype=np.float32)
    ridged = 1.0 - np.abs(fbm(q, 2.2, 5, 21) * 2.0)
    filaments = np.clip((ridged - 0.62) / 0.38, 0.0, 1.0) ** 1.6
    # A ragged ellipsoid envelope whose density fades over 0.6 of its radius.
    r = np.sqrt((p[..., 0] / 0.9) ** 2 + (p[..., 1] / 0.45) ** 2 + (p[..., 2] / 0.5) ** 2)
    r = r + 0.45 * fbm(p, 1.4, 3, 41)  # a ragged outline
    envelope = np.clip((1.0 - r) / 0.6, 0.0, 1.0) ** 1.5
    haze = 0.03 * np.clip(fbm(p, 3.0, 3, 31) + 0.5, 0.0, 1.0)
    density = envelope * (filaments + haze)
    return np.clip(density, 0.0, 1.0).astype(np.float32)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", help="the .vdb to write")
    args = parser.parse_args()
    density = wisps_density()
    grid = vdb.FloatGrid(0.0)
    grid.copyFromArray(density, ijk=(-SHAPE[0] // 2, -SHAPE[1] // 2, -SHAPE[2] // 2),
                       tolerance=1e-4)
    grid.name = "density"
    grid.gridClass = vdb.GridClass.FOG_VOLUME
    grid.transform = vdb.createLinearTransform(voxelSize=VOXEL)
    vdb.write(args.output, grids=[grid])
    print(f"make_wisps: wrote {args.output} ({int((density > 1e-4).sum())} active voxels, "
          f"{float((density > 0.1).mean()):.3f} of the box at density >= 0.1)")


if __name__ == "__main__":
    main()
