// A density grid for rendering: the OpenVDB grid converted to NanoVDB for fast
// read-only lookups, plus a coarse grid of density bounds per cell: majorants
// for free-flight sampling, minorants for residual ratio tracking.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nanovdb/NanoVDB.h>
#include <nanovdb/util/GridHandle.h>
#include <openvdb/openvdb.h>

#include "geometry.h"

namespace gk {

class DensityGrid {
public:
    /// Majorant cells are aligned with NanoVDB leaf nodes (8^3 voxels), which
    /// NanoVDB's HDDA walks natively.
    static constexpr int kCellLog2 = 3;
    static constexpr int kCellSize = 1 << kCellLog2;

    /// Converts `grid`; throws std::runtime_error on a grid that cannot be
    /// rendered (empty, negative densities).
    explicit DensityGrid(const openvdb::FloatGrid& grid);

    const nanovdb::FloatGrid& nano() const { return *nano_; }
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
        size_t index = 0;
        for (int a = 2; a >= 0; --a) {
            // Arithmetic shift = floor division, also for negative coordinates.
            int i = (cell_origin[a] >> kCellLog2) - cell_min_[a];
            if (i < 0 || i >= cell_count_[a])
                return {0.0f, max_density_}; // outside the table: global bounds
            index = index * size_t(cell_count_[a]) + size_t(i);
        }
        return cells_[index];
    }
    float majorant(const nanovdb::Coord& cell_origin) const
    {
        return cell_bounds(cell_origin).majorant;
    }

private:
    void build_majorants(const openvdb::FloatGrid& grid);
    void build_minorants(const openvdb::FloatGrid& grid);

    nanovdb::GridHandle<nanovdb::HostBuffer> handle_;
    const nanovdb::FloatGrid* nano_ = nullptr;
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
