// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "surface_mask.h"

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace gk {

namespace {

constexpr int kCell = DensityGrid::kCellSize;

/// The bits of the cell at `origin`: each voxel's eight corners are read from
/// a (kCell + 1)^3 block of values fetched once.
SurfaceMask::Cell build_cell(const nanovdb::FloatGrid::AccessorType& accessor,
                             const nanovdb::Coord& origin, float threshold)
{
    constexpr int n = kCell + 1;
    float block[n][n][n];
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k)
                block[i][j][k] = accessor.getValue(origin.offsetBy(i, j, k));
    SurfaceMask::Cell cell;
    for (int i = 0; i < kCell; ++i)
        for (int j = 0; j < kCell; ++j)
            for (int k = 0; k < kCell; ++k) {
                float corner_max = 0;
                for (int c = 0; c < 8; ++c)
                    corner_max = std::max(
                        corner_max, block[i + (c >> 2)][j + ((c >> 1) & 1)][k + (c & 1)]);
                if (corner_max >= threshold) cell.set(i, j, k);
            }
    return cell;
}

bool any_set(const SurfaceMask::Cell& cell)
{
    return std::any_of(cell.words.begin(), cell.words.end(),
                       [](uint64_t word) { return word != 0; });
}

} // namespace

SurfaceMask::SurfaceMask(std::shared_ptr<const DensityGrid> grid, float threshold)
    : grid_(std::move(grid)), slot_of_cell_(grid_->cell_count(), kNone)
{
    all_set_.words.fill(~uint64_t(0));
    // The majorant bounds every corner value of the cell's voxels: only cells
    // it lets through are built, in parallel, a block at a time (so that the
    // candidates' bits never take much more memory than the mask's own).
    // A cell whose minorant reaches the threshold has every bit set (the
    // minorant bounds every corner value): it shares all_set_, so a dense
    // region or a large active tile costs a slot per cell, not 64 bytes.
    std::vector<size_t> candidates;
    for (size_t index = 0; index < grid_->cell_count(); ++index) {
        const DensityGrid::CellBounds& bounds = grid_->cell_bounds_at(index);
        if (bounds.minorant >= threshold)
            slot_of_cell_[index] = kAllSet;
        else if (bounds.majorant >= threshold)
            candidates.push_back(index);
    }
    constexpr size_t kBlock = 1 << 16;
    std::vector<Cell> built;
    for (size_t first = 0; first < candidates.size(); first += kBlock) {
        const size_t count = std::min(kBlock, candidates.size() - first);
        built.resize(count);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, count), [&](const auto& range) {
            const auto accessor = grid_->nano().getAccessor(); // one per task
            for (size_t i = range.begin(); i < range.end(); ++i)
                built[i] = build_cell(accessor, grid_->cell_origin(candidates[first + i]),
                                      threshold);
        });
        for (size_t i = 0; i < count; ++i) {
            if (!any_set(built[i])) continue;
            slot_of_cell_[candidates[first + i]] = int32_t(cells_.size());
            cells_.push_back(built[i]);
        }
    }
}

} // namespace gk
