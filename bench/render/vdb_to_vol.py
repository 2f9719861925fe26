#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Convert an OpenVDB float grid to a Mitsuba 3 `.vol` grid file, placed so
that Mitsuba's `gridvolume` reproduces gkrender's density everywhere.

Run with Debian's /usr/bin/python3 (python3-openvdb provides pyopenvdb).

    vdb_to_vol.py IN.vdb OUT.vol [--grid density] [--json OUT.json]

Placement (see docs/mitsuba-mapping.md):
  * gkrender samples the OpenVDB grid trilinearly with voxel centres at
    integer index coordinates, and treats the medium as empty outside the
    active voxel bounding box grown by one voxel ([lo-1, hi+1] in index space:
    beyond that the trilinear density is exactly zero).
  * Mitsuba 3's gridvolume (checked at 3.9.1) is voxel-centred: voxel j of N
    along an axis sits at local coordinate (j + 0.5) / N of [0, 1], with
    clamp-to-edge outside the outer voxel centres.
  * So we export voxels lo-1 .. hi+1 (one zero shell each side, N = hi-lo+3)
    and map local [0, 1] to index [lo-1.5, hi+1.5]. The trilinear weights then
    coincide voxel for voxel, and the clamped zero shell gives zero density in
    the outer half-voxel, as in gkrender.
  * The `.vol` header bounding box is written for information only: Mitsuba
    ignores it unless `use_grid_bbox` is set; we pass the full affine
    `to_world` instead (written to the JSON side-car).
"""
import argparse
import json
import struct
import sys

import numpy as np
import pyopenvdb as vdb


def affine_index_to_world(transform):
    """4x4 matrix of the grid's index-to-world map (must be affine)."""
    origin = np.array(transform.indexToWorld((0.0, 0.0, 0.0)), dtype=np.float64)
    m = np.eye(4)
    for axis in range(3):
        unit = [0.0, 0.0, 0.0]
        unit[axis] = 1.0
        m[:3, axis] = np.array(transform.indexToWorld(tuple(unit))) - origin
    m[:3, 3] = origin
    # Check affinity on a far point: a frustum map would fail this.
    probe = (37.0, -11.0, 23.0)
    expect = m @ np.array(probe + (1.0,))
    got = np.array(transform.indexToWorld(probe))
    if np.max(np.abs(expect[:3] - got)) > 1e-4 * (1 + np.max(np.abs(got))):
        sys.exit("vdb_to_vol: the grid transform is not affine; cannot map to Mitsuba")
    return m


def write_vol(path, data_zyx, bbox_min, bbox_max):
    """Mitsuba binary volume: 'VOL', version 3, encoding 1 (float32),
    xres, yres, zres, channels, bbox (6 float32), then data x fastest."""
    zres, yres, xres = data_zyx.shape
    with open(path, "wb") as f:
        f.write(b"VOL")
        f.write(struct.pack("<B", 3))
        f.write(struct.pack("<i", 1))
        f.write(struct.pack("<iiii", xres, yres, zres, 1))
        f.write(struct.pack("<6f", *bbox_min, *bbox_max))
        f.write(np.ascontiguousarray(data_zyx, dtype="<f4").tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("vdb")
    ap.add_argument("vol")
    ap.add_argument("--grid", default="density")
    ap.add_argument("--json", help="write placement (to_world matrices) here")
    args = ap.parse_args()

    grid = vdb.read(args.vdb, args.grid)
    if grid.valueTypeName != "float":
        sys.exit(f"vdb_to_vol: grid '{args.grid}' is {grid.valueTypeName}, not float")
    if grid.background != 0:
        sys.exit("vdb_to_vol: non-zero background is not supported")
    lo, hi = grid.evalActiveVoxelBoundingBox()
    lo = np.array(lo) - 1  # one zero shell each side
    hi = np.array(hi) + 1
    dims = hi - lo + 1  # N per axis (x, y, z)
    data_xyz = np.zeros(tuple(int(d) for d in dims), dtype=np.float32)
    grid.copyToArray(data_xyz, ijk=tuple(int(v) for v in lo))
    data_zyx = np.transpose(data_xyz, (2, 1, 0))
    vmin, vmax = float(data_zyx.min()), float(data_zyx.max())
    if vmin < 0:
        sys.exit("vdb_to_vol: negative densities")

    index_to_world = affine_index_to_world(grid.transform)
    # local [0,1]^3 -> index [lo-0.5, hi+0.5] (lo, hi already include the shell)
    local_to_index = np.eye(4)
    local_to_index[:3, :3] = np.diag(dims.astype(np.float64))
    local_to_index[:3, 3] = lo - 0.5
    grid_to_world = index_to_world @ local_to_index
    # Mitsuba's `cube` shape spans [-1, 1]^3: map it onto the same box.
    cube_to_local = np.eye(4)
    cube_to_local[:3, :3] = np.eye(3) * 0.5
    cube_to_local[:3, 3] = 0.5
    cube_to_world = grid_to_world @ cube_to_local

    corners = np.array([[x, y, z, 1.0] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
    world = (grid_to_world @ corners.T).T[:, :3]
    write_vol(args.vol, data_zyx, world.min(axis=0), world.max(axis=0))
    info = {
        "vdb": args.vdb,
        "grid": args.grid,
        "index_min": [int(v) for v in lo],
        "index_max": [int(v) for v in hi],
        "resolution_xyz": [int(d) for d in dims],
        "density_min": vmin,
        "density_max": vmax,
        "gridvolume_to_world": grid_to_world.tolist(),
        "cube_to_world": cube_to_world.tolist(),
        "world_bbox_min": world.min(axis=0).tolist(),
        "world_bbox_max": world.max(axis=0).tolist(),
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(info, f, indent=2)
    print(json.dumps({k: info[k] for k in ("resolution_xyz", "density_max",
                                            "world_bbox_min", "world_bbox_max")}))


if __name__ == "__main__":
    main()
