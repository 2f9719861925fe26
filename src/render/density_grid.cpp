// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "density_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <mutex>

#include <nanovdb/util/OpenToNanoVDB.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/Count.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/strutil.h>

#include "common/echo.h"
#include "common/input_file.h"
#include "vdb_file_check.h"

namespace gk {

using OIIO::Strutil::fmt::format;

namespace {

int floor_div(int a, int b)
{
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}

using LeafManager = openvdb::tree::LeafManager<const openvdb::FloatTree>;

/// The tile values above the leaf level (constant regions of the tree); the
/// leaves' voxels are visited in parallel, leaf by leaf.
openvdb::FloatGrid::ValueAllCIter tiles_of(const openvdb::FloatGrid& grid)
{
    auto it = grid.cbeginValueAll();
    it.setMaxDepth(it.getLeafDepth() - 1);
    return it;
}

/// The first (by x, then y, then z) voxel or tile that is not finite, active or
/// not (trilinear lookups read inactive voxels too), and the background:
/// NaN compares false and would slip through min/max; Inf would make a
/// majorant no free-flight step can cross.
void check_finite(const openvdb::FloatGrid& grid)
{
    const float background = grid.background();
    if (!std::isfinite(background) || background < 0)
        throw std::runtime_error(format(
            "grid '{}' has the background value {}: it is the density everywhere "
            "outside the active voxels, and must be a finite number >= 0 (usually 0)",
            echoed(grid.getName()), background));
    std::mutex mutex;
    bool found = false;
    openvdb::Coord first;
    float bad   = 0;
    auto record = [&](const openvdb::Coord& c, float value) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!found || c < first) first = c, bad = value, found = true;
    };
    LeafManager leaves(grid.tree());
    tbb::parallel_for(leaves.leafRange(), [&](const LeafManager::LeafRange& range) {
        for (auto leaf = range.begin(); leaf; ++leaf)
            for (auto v = leaf->cbeginValueAll(); v; ++v)
                if (!std::isfinite(*v)) record(v.getCoord(), *v);
    });
    for (auto tile = tiles_of(grid); tile; ++tile)
        if (!std::isfinite(*tile)) record(tile.getCoord(), *tile);
    if (found)
        throw std::runtime_error(format(
            "grid '{}' has a non-finite density ({}) at voxel {}: densities must be "
            "finite numbers >= 0",
            echoed(grid.getName()), bad, first.asVec3i()));
}

/// Lookups place points in the index space by float, exact to 2^24, and the
/// cell table's bounds are ints: a voxel far out (a root tile near 2^31 is
/// legal) would overflow them, or pass the cell limit with a negative count.
void check_index_range(const openvdb::FloatGrid& grid, const openvdb::CoordBBox& active)
{
    constexpr int kFarthest = 1 << 24;
    for (int a = 0; a < 3; ++a)
        if (active.min()[a] < -kFarthest || active.max()[a] > kFarthest)
            throw std::runtime_error(format(
                "grid '{}' has active voxels or tiles out to index {} (its active box "
                "is {} to {}); gkrender addresses voxels within +-{}: move the voxels "
                "towards the origin (the grid's transform can keep them in place)",
                echoed(grid.getName()),
                active.min()[a] < -kFarthest ? active.min()[a] : active.max()[a],
                active.min().asVec3i(), active.max().asVec3i(), kFarthest));
}

static_assert(openvdb::FloatTree::LeafNodeType::DIM == DensityGrid::kCellSize,
              "majorant cells are OpenVDB and NanoVDB leaves");

} // namespace

DensityGrid::DensityGrid(const openvdb::FloatGrid& grid)
{
    openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    if (active.empty())
        throw std::runtime_error(
            format("grid '{}' has no active voxels", echoed(grid.getName())));
    check_index_range(grid, active);
    check_finite(grid);
    const openvdb::math::MinMax<float> range = openvdb::tools::minMax(grid.tree());
    const float min_value = range.min(), max_value = range.max();
    if (min_value < 0)
        throw std::runtime_error(
            format("grid '{}' has negative density {} (densities must be >= 0)",
                   echoed(grid.getName()), min_value));
    max_density_ = std::max(max_value, grid.background());

    handle_ = nanovdb::openToNanoVDB(grid);
    nano_   = handle_.grid<float>();
    if (!nano_)
        throw std::runtime_error(
            format("grid '{}' did not convert to NanoVDB", echoed(grid.getName())));
    world_to_index_ = WorldToIndex(nano_->map());

    // Trilinear lookups reach one voxel beyond the last active voxel.
    auto lo       = active.min().asVec3s() - openvdb::Vec3s(1);
    auto hi       = active.max().asVec3s() + openvdb::Vec3s(1);
    index_bounds_ = nanovdb::BBox<nanovdb::Vec3f>(nanovdb::Vec3f(lo.x(), lo.y(), lo.z()),
                                                  nanovdb::Vec3f(hi.x(), hi.y(), hi.z()));
    world_bounds_.makeEmpty();
    for (int corner = 0; corner < 8; ++corner) {
        nanovdb::Vec3f c((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                         (corner & 4) ? hi.z() : lo.z());
        nanovdb::Vec3f w = nano_->indexToWorldF(c);
        world_bounds_.extendBy(Vec3(w[0], w[1], w[2]));
    }
    build_majorants(grid);
    build_minorants(grid);
}

void DensityGrid::check_cell_count(const openvdb::FloatGrid& grid) const
{
    const double cells = double(cell_count_[0]) * cell_count_[1] * cell_count_[2];
    if (cells <= double(kMostCells)) return;
    const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    const openvdb::Coord extent     = active.dim();
    throw std::runtime_error(format(
        "grid '{}' has active voxels or tiles across {} x {} x {} voxels (from {} to "
        "{}), "
        "which needs {:.3g} majorant cells of {}^3 voxels ({:.1f} GB); gkrender renders "
        "at most {:.0f} million cells (about 4096 x 4096 x 2048 voxels): deactivate the "
        "far voxels or tiles (a large active tile counts in full), or resample the grid "
        "coarser",
        echoed(grid.getName()), extent.x(), extent.y(), extent.z(),
        active.min().asVec3i(), active.max().asVec3i(), cells, kCellSize,
        cells * kBytesPerCell / 1e9, double(kMostCells) / 1e6));
}

void DensityGrid::build_majorants(const openvdb::FloatGrid& grid)
{
    // Cells cover the index bounds plus one voxel of slack on each side, so a
    // lookup that rounding places just outside still finds a conservative cell.
    nanovdb::Coord lo(int(std::floor(index_bounds_.min()[0])) - 1,
                      int(std::floor(index_bounds_.min()[1])) - 1,
                      int(std::floor(index_bounds_.min()[2])) - 1);
    nanovdb::Coord hi(int(std::ceil(index_bounds_.max()[0])) + 1,
                      int(std::ceil(index_bounds_.max()[1])) + 1,
                      int(std::ceil(index_bounds_.max()[2])) + 1);
    for (int a = 0; a < 3; ++a) {
        cell_min_[a]   = floor_div(lo[a], kCellSize);
        cell_count_[a] = floor_div(hi[a], kCellSize) - cell_min_[a] + 1;
    }
    check_cell_count(grid);
    cells_.assign(size_t(cell_count_[0]) * cell_count_[1] * cell_count_[2],
                  CellBounds{0.0f, std::max(0.0f, grid.background())});

    // A trilinear sample inside cell [8c, 8c+8) reads voxels 8c .. 8c+8; with
    // one voxel more on the low side for rounding of the sample position, a
    // voxel v bounds cells ceil((v-8)/8) = floor((v-1)/8) .. floor((v+1)/8).
    // All values, active or not: trilinear lookups read inactive voxels too,
    // and a file may store non-background values in them.
    auto raise = [this](const openvdb::CoordBBox& box, float value) {
        int c0[3], c1[3];
        for (int a = 0; a < 3; ++a) {
            c0[a] = std::max(floor_div(box.min()[a] - 1, kCellSize), cell_min_[a]) -
                    cell_min_[a];
            c1[a] = std::min(floor_div(box.max()[a] + 1, kCellSize),
                             cell_min_[a] + cell_count_[a] - 1) -
                    cell_min_[a];
        }
        for (int z = c0[2]; z <= c1[2]; ++z)
            for (int y = c0[1]; y <= c1[1]; ++y)
                for (int x = c0[0]; x <= c1[0]; ++x) {
                    float& m =
                        cells_[(size_t(z) * cell_count_[1] + y) * cell_count_[0] + x]
                            .majorant;
                    m = std::max(m, value);
                }
    };
    // A leaf (one cell) raises its own cell and its neighbours' at most: the
    // leaves of one of 27 classes (cell coordinates mod 3) are 3 cells apart,
    // so each class runs in parallel without two leaves writing one cell.
    LeafManager leaves(grid.tree());
    std::vector<const openvdb::FloatTree::LeafNodeType*> by_class[27];
    for (size_t i = 0; i < leaves.leafCount(); ++i) {
        const openvdb::Coord c = leaves.leaf(i).origin();
        auto mod3              = [](int v) { return ((v / kCellSize) % 3 + 3) % 3; };
        by_class[mod3(c.x()) + 3 * mod3(c.y()) + 9 * mod3(c.z())].push_back(
            &leaves.leaf(i));
    }
    for (const auto& members : by_class)
        tbb::parallel_for(
            tbb::blocked_range<size_t>(0, members.size()),
            [&](const tbb::blocked_range<size_t>& range) {
                for (size_t i = range.begin(); i < range.end(); ++i)
                    for (auto v = members[i]->cbeginValueAll(); v; ++v)
                        if (*v > 0)
                            raise(openvdb::CoordBBox(v.getCoord(), v.getCoord()), *v);
            });
    for (auto tile = tiles_of(grid); tile; ++tile)
        if (*tile > 0) raise(tile.getBoundingBox(), *tile);
}

namespace {

/// The least value of `grid` over the voxel box `box`. A part of the box in a
/// tile or in the background (no leaf there) holds one value, read once: a
/// cell inside an active tile costs 27 probes, not a thousand lookups.
template <typename Accessor>
float least_value(const Accessor& accessor, const openvdb::CoordBBox& box, float bound)
{
    constexpr int kLeaf = DensityGrid::kCellSize;
    float lowest        = bound;
    const openvdb::Coord first(floor_div(box.min().x(), kLeaf),
                               floor_div(box.min().y(), kLeaf),
                               floor_div(box.min().z(), kLeaf));
    const openvdb::Coord last(floor_div(box.max().x(), kLeaf),
                              floor_div(box.max().y(), kLeaf),
                              floor_div(box.max().z(), kLeaf));
    for (int bz = first.z(); bz <= last.z(); ++bz)
        for (int by = first.y(); by <= last.y(); ++by)
            for (int bx = first.x(); bx <= last.x(); ++bx) {
                if (lowest <= 0) return lowest;
                const openvdb::Coord origin(bx * kLeaf, by * kLeaf, bz * kLeaf);
                const auto* leaf = accessor.probeConstLeaf(origin);
                if (!leaf) {
                    lowest = std::min(lowest, accessor.getValue(origin));
                    continue;
                }
                openvdb::CoordBBox part(origin, origin.offsetBy(kLeaf - 1));
                part.intersect(box);
                for (int z = part.min().z(); z <= part.max().z(); ++z)
                    for (int y = part.min().y(); y <= part.max().y(); ++y)
                        for (int x = part.min().x(); x <= part.max().x(); ++x)
                            lowest =
                                std::min(lowest, leaf->getValue(openvdb::Coord(x, y, z)));
            }
    return lowest;
}

} // namespace

void DensityGrid::build_minorants(const openvdb::FloatGrid& grid)
{
    // The same support as the majorants, voxels 8c-1 .. 8c+8: trilinear
    // interpolation is a convex combination of them, so their minimum bounds
    // every lookup in the cell from below. Inactive voxels read as the
    // background and so count too.
    const size_t row = size_t(cell_count_[0]), slab = row * size_t(cell_count_[1]);
    tbb::parallel_for(tbb::blocked_range<int>(0, cell_count_[2]), [&](const auto& slabs) {
        auto accessor = grid.getConstAccessor(); // one per task: not thread-safe
        for (int cz = slabs.begin(); cz < slabs.end(); ++cz)
            for (int cy = 0; cy < cell_count_[1]; ++cy)
                for (int cx = 0; cx < cell_count_[0]; ++cx) {
                    CellBounds& cell =
                        cells_[size_t(cz) * slab + size_t(cy) * row + size_t(cx)];
                    if (cell.majorant <= 0) continue;
                    const openvdb::Coord origin((cx + cell_min_[0]) * kCellSize,
                                                (cy + cell_min_[1]) * kCellSize,
                                                (cz + cell_min_[2]) * kCellSize);
                    const openvdb::CoordBBox support(origin.offsetBy(-1),
                                                     origin.offsetBy(kCellSize));
                    cell.minorant =
                        std::max(0.0f, least_value(accessor, support, cell.majorant));
                }
    });
}

openvdb::FloatGrid::Ptr read_density_grid(const std::string& path,
                                          const std::string& grid_name)
{
    // OpenVDB's messages can hold what it read from a corrupt file (4 GB of
    // it, once); a scene's names can be as long: every one is echoed cut.
    openvdb::initialize();
    if (!OIIO::Filesystem::exists(path))
        throw std::runtime_error(
            format("cannot open OpenVDB file '{}': no such file", echoed(path)));
    if (const std::string why = not_a_regular_file(path); !why.empty())
        throw std::runtime_error(
            format("cannot open OpenVDB file '{}': it {}", echoed(path), why));
    check_vdb_file(path);
    openvdb::io::File file(path);
    try {
        file.open();
    } catch (const openvdb::Exception& e) {
        throw std::runtime_error(
            format("cannot open OpenVDB file '{}': {}", echoed(path), echoed(e.what())));
    }
    std::vector<std::string> names;
    for (auto it = file.beginName(); it != file.endName(); ++it)
        names.push_back(it.gridName());
    if (std::find(names.begin(), names.end(), grid_name) == names.end()) {
        file.close();
        throw std::runtime_error(format(
            "'{}' has no grid '{}' (grids: {}); set \"grid\" in the "
            "scene's medium",
            echoed(path), echoed(grid_name), echoed(OIIO::Strutil::join(names, ", "))));
    }
    openvdb::GridBase::Ptr base;
    try {
        base = file.readGrid(grid_name);
    } catch (const std::exception& e) {
        throw std::runtime_error(format("cannot read grid '{}' of OpenVDB file '{}': {}",
                                        echoed(grid_name), echoed(path),
                                        echoed(e.what())));
    }
    file.close();
    auto grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
    if (!grid)
        throw std::runtime_error(
            format("grid '{}' in '{}' is of type {}, not a float density grid",
                   echoed(grid_name), echoed(path), echoed(base->valueType())));
    return grid;
}

} // namespace gk
