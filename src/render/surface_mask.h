// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Which voxels the AOV surface can lie in: one bit per voxel [v, v+1)^3 of
// the index space, set when the trilinear density inside it can reach the
// surface threshold, i.e. when the largest of its eight corner values does.
//
// The surface probe runs for every camera sample. Marching it through a
// majorant cell that merely touches the threshold somewhere cost a trilinear
// lookup per half voxel, 19% of a render (callgrind); with these bits it
// only looks up densities in voxels that can hold the crossing.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "density_grid.h"

namespace gk {

class SurfaceMask {
public:
    /// The bits of one majorant cell, z-fastest like a NanoVDB leaf.
    struct Cell {
        static constexpr int kLog2 = DensityGrid::kCellLog2;
        std::array<uint64_t, (size_t(1) << 3 * kLog2) / 64> words{};

        static uint32_t bit_index(int i, int j, int k)
        {
            constexpr int mask = DensityGrid::kCellSize - 1;
            return uint32_t((i & mask) << 2 * kLog2 | (j & mask) << kLog2 | (k & mask));
        }
        bool test(const nanovdb::Coord& voxel) const
        {
            const uint32_t bit = bit_index(voxel[0], voxel[1], voxel[2]);
            return (words[bit >> 6] >> (bit & 63)) & 1u;
        }
        void set(int i, int j, int k)
        {
            const uint32_t bit = bit_index(i, j, k);
            words[bit >> 6] |= uint64_t(1) << (bit & 63);
        }
    };

    SurfaceMask(std::shared_ptr<const DensityGrid> grid, float threshold);

    /// The bits of the cell at `cell_origin`, or nullptr when no voxel of it
    /// reaches the threshold. Cells outside the grid's table read as all set.
    const Cell* cell(const nanovdb::Coord& cell_origin) const
    {
        const int64_t index = grid_->cell_index(cell_origin);
        if (index < 0) return &all_set_;
        const int32_t slot = slot_of_cell_[size_t(index)];
        if (slot == kAllSet) return &all_set_;
        return slot < 0 ? nullptr : &cells_[size_t(slot)];
    }

private:
    static constexpr int32_t kNone = -1, kAllSet = -2;

    std::shared_ptr<const DensityGrid> grid_; // for its cell numbering
    std::vector<int32_t> slot_of_cell_; // per cell: index into cells_, kNone or kAllSet
    std::vector<Cell> cells_;
    Cell all_set_;
};

} // namespace gk
