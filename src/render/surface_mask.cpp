#include "surface_mask.h"

#include <algorithm>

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
    : grid_(std::move(grid)), slot_of_cell_(grid_->cell_count(), -1)
{
    all_set_.words.fill(~uint64_t(0));
    const auto accessor = grid_->nano().getAccessor();
    for (size_t index = 0; index < grid_->cell_count(); ++index) {
        // The majorant bounds every corner value of the cell's voxels.
        if (grid_->cell_bounds_at(index).majorant < threshold) continue;
        Cell cell = build_cell(accessor, grid_->cell_origin(index), threshold);
        if (!any_set(cell)) continue;
        slot_of_cell_[index] = int32_t(cells_.size());
        cells_.push_back(cell);
    }
}

} // namespace gk
