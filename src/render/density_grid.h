// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A density grid for rendering: the OpenVDB grid converted to NanoVDB for fast
// read-only lookups, plus a coarse grid of density bounds per cell: majorants
// for free-flight sampling, minorants for residual ratio tracking.
#pragma once

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridHandle.h>
#include <openvdb/openvdb.h>

#include "geometry.h"

namespace gk {

/// A grid's world-to-index map, applied with plain multiply-adds: NanoVDB's
/// Map::applyInverseMapF uses fmaf, which at the baseline ISA (no FMA) is a
/// libm call, and every ray maps its origin and direction (3% of a render).
class WorldToIndex {
public:
    WorldToIndex() = default;
    explicit WorldToIndex(const nanovdb::Map& map)
    {
        std::copy(map.mInvMatF, map.mInvMatF + 9, inverse_);
        translation_ = Vec3(map.mVecF[0], map.mVecF[1], map.mVecF[2]);
    }
    nanovdb::Vec3f direction(const Vec3& d) const
    {
        const float* m = inverse_;
        return nanovdb::Vec3f(m[0] * d.x + m[1] * d.y + m[2] * d.z,
                              m[3] * d.x + m[4] * d.y + m[5] * d.z,
                              m[6] * d.x + m[7] * d.y + m[8] * d.z);
    }
    nanovdb::Vec3f point(const Vec3& p) const { return direction(p - translation_); }

private:
    float inverse_[9] = {};
    Vec3 translation_{0};
};

class DensityGrid {
public:
    /// Majorant cells are aligned with NanoVDB leaf nodes (8^3 voxels), which
    /// NanoVDB's HDDA walks natively.
    static constexpr int kCellLog2 = 3;
    static constexpr int kCellSize = 1 << kCellLog2;
    /// The cell table spans the active bounding box, however sparse: a tiny
    /// file with one huge active tile, or two far-apart voxels, would take
    /// unbounded memory and time. 2^27 cells (1.6 GB with the surface mask's
    /// slots) is ten times what Disney's cloud at full resolution (1987 x
    /// 1351 x 2449 voxels) needs.
    static constexpr size_t kMostCells = size_t(1) << 27;
    /// The bytes a cell costs: its bounds here, its slot in the SurfaceMask.
    static constexpr double kBytesPerCell = 12;

    /// Converts `grid`; throws std::runtime_error on a grid that cannot be
    /// rendered (empty, negative densities).
    explicit DensityGrid(const openvdb::FloatGrid& grid);

    const nanovdb::FloatGrid& nano() const { return *nano_; }
    const WorldToIndex& world_to_index() const { return world_to_index_; }
    /// World-space box that contains every point of non-zero density.
    const Box3& world_bounds() const { return world_bounds_; }
    /// Index-space box (voxel centres are at integers) of the same support.
    const nanovdb::BBox<nanovdb::Vec3f>& index_bounds() const { return index_bounds_; }
    float max_density() const { return max_density_; }

    /// Bounds of the trilinearly interpolated density anywhere in one cell.
    struct CellBounds {
        float minorant, majorant;
    };

    /// The bounds of the cell whose origin (a multiple of kCellSize) is
    /// `cell_origin`. Inline: it runs once per segment of every ray.
    CellBounds cell_bounds(const nanovdb::Coord& cell_origin) const
    {
        const int64_t index = cell_index(cell_origin);
        // Outside the table: the global bounds.
        return index < 0 ? CellBounds{0.0f, max_density_} : cells_[size_t(index)];
    }

    /// Cells are numbered x-fastest over a box that covers the support with
    /// a voxel of slack. The index of the cell at `cell_origin`, or -1 when
    /// it lies outside that box.
    int64_t cell_index(const nanovdb::Coord& cell_origin) const
    {
        int64_t index = 0;
        for (int a = 2; a >= 0; --a) {
            // Arithmetic shift = floor division, also for negative coordinates.
            // One unsigned compare tests both ends.
            const int i = (cell_origin[a] >> kCellLog2) - cell_min_[a];
            if (unsigned(i) >= unsigned(cell_count_[a])) return -1;
            index = index * cell_count_[a] + i;
        }
        return index;
    }
    size_t cell_count() const { return cells_.size(); }
    /// The first voxel of cell number `index`.
    nanovdb::Coord cell_origin(size_t index) const
    {
        const size_t nx = size_t(cell_count_[0]), ny = size_t(cell_count_[1]);
        return nanovdb::Coord((int(index % nx) + cell_min_[0]) * kCellSize,
                              (int(index / nx % ny) + cell_min_[1]) * kCellSize,
                              (int(index / (nx * ny)) + cell_min_[2]) * kCellSize);
    }
    const CellBounds& cell_bounds_at(size_t index) const { return cells_[index]; }

private:
    /// Throws where the table would pass kMostCells.
    void check_cell_count(const openvdb::FloatGrid& grid) const;
    void build_majorants(const openvdb::FloatGrid& grid);
    void build_minorants(const openvdb::FloatGrid& grid);

    nanovdb::GridHandle<nanovdb::HostBuffer> handle_;
    const nanovdb::FloatGrid* nano_ = nullptr;
    WorldToIndex world_to_index_;
    Box3 world_bounds_;
    nanovdb::BBox<nanovdb::Vec3f> index_bounds_;
    float max_density_ = 0;
    nanovdb::Coord cell_min_;   // first cell index
    nanovdb::Coord cell_count_; // cells per axis
    std::vector<CellBounds> cells_;
};

/// Reads grid `grid_name` from an OpenVDB file. Throws std::runtime_error with a
/// message naming the file, and listing the grids it has when `grid_name` is
/// missing or not a float grid.
openvdb::FloatGrid::Ptr read_density_grid(const std::string& path,
                                          const std::string& grid_name);

} // namespace gk
