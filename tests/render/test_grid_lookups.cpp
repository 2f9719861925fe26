// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The grid's lookup structures against naive references: the leaf-reading
// trilinear sampler against NanoVDB's own, the surface mask against the
// densities it summarises, and the surface probe against a fine march.
#include <catch2/catch.hpp>

#include "render/grid_medium.h"

#include "render/rng.h"
#include "test_scenes.h"
#include <nanovdb/util/SampleFromVoxels.h> // needs NanoVDB.h first

using namespace gk;

namespace {

std::shared_ptr<DensityGrid> cloud_grid(int resolution)
{
    return std::make_shared<DensityGrid>(*make_builtin_grid("cloud", resolution));
}

/// A uniform point in the grid's index bounds grown by `margin` voxels.
nanovdb::Vec3f random_index_point(const DensityGrid& grid, Rng& rng, float margin)
{
    const auto& b = grid.index_bounds();
    nanovdb::Vec3f p;
    for (int a = 0; a < 3; ++a)
        p[a] =
            b.min()[a] - margin + rng.uniform() * (b.max()[a] - b.min()[a] + 2 * margin);
    return p;
}

/// A cube stored as tiles of every size (the 128^3 tiles of internal nodes
/// too), with a few voxels of other values inside it, which make leaves.
openvdb::FloatGrid::Ptr cube_of_tiles_with_leaves()
{
    auto vdb      = test::constant_cube_grid(-130, 140, 0.01f, 0.7f);
    auto accessor = vdb->getAccessor();
    accessor.setValueOn(openvdb::Coord(5, 6, 7), 0.05f);
    accessor.setValueOn(openvdb::Coord(64, 0, -64), 2.0f);
    accessor.setValueOn(openvdb::Coord(-130, 140, 8), 0.0f);
    accessor.setValueOff(openvdb::Coord(100, 100, 100), 0.3f);
    return vdb;
}

} // namespace

TEST_CASE("the leaf-reading trilinear sampler equals NanoVDB's sampler bit for bit")
{
    // The cloud has leaves only; a filled cube is mostly tiles (no leaves),
    // with leaves where its faces cut 8^3 blocks.
    auto grid = GENERATE(
        as<std::shared_ptr<DensityGrid>>(), cloud_grid(64),
        std::make_shared<DensityGrid>(*test::constant_cube_grid(-37, 29, 0.05f, 0.7f)));
    TrilinearSampler ours(grid->nano());
    auto accessor = grid->nano().getAccessor();
    // The uncached variant: the same arithmetic as the cached one the
    // renderer used before, with a fresh stencil every time.
    nanovdb::SampleFromVoxels<nanovdb::FloatGrid::AccessorType, 1, false> reference(
        accessor);
    Rng rng(1, 2);
    int across_leaves = 0, nonzero = 0;
    for (int i = 0; i < 100000; ++i) {
        // Half of the points snap to a leaf's last voxel, where the stencil
        // spans two, four or eight leaves; the margin reaches the background.
        nanovdb::Vec3f p = random_index_point(*grid, rng, 12);
        if (i % 2)
            for (int a = 0; a < 3; ++a)
                if (rng.uniform() < 0.5f)
                    p[a] = std::floor(p[a] / 8) * 8 + 7 + rng.uniform();
        across_leaves += (int(std::floor(p[0])) & 7) == 7;
        const float expected = reference(p), got = ours(p);
        nonzero += expected > 0;
        if (got != expected)
            FAIL("at (" << p[0] << ", " << p[1] << ", " << p[2] << "): " << got << " vs "
                        << expected);
    }
    REQUIRE(across_leaves > 10000);
    REQUIRE(nonzero > 10000);
}

TEST_CASE("the surface mask flags every voxel where the density reaches the threshold")
{
    auto grid             = cloud_grid(64);
    const float threshold = 0.1f;
    SurfaceMask mask(grid, threshold);
    TrilinearSampler density(grid->nano());
    Rng rng(3, 4);
    int above = 0, skipped = 0;
    for (int i = 0; i < 200000; ++i) {
        nanovdb::Vec3f p = random_index_point(*grid, rng, 2);
        nanovdb::Coord voxel(int(std::floor(p[0])), int(std::floor(p[1])),
                             int(std::floor(p[2])));
        const SurfaceMask::Cell* cell = mask.cell(voxel & ~(DensityGrid::kCellSize - 1));
        const bool flagged            = cell && cell->test(voxel);
        if (density(p) >= threshold) {
            ++above;
            if (!flagged)
                FAIL("density " << density(p) << " >= threshold in an unflagged voxel");
        }
        skipped += !flagged;
    }
    REQUIRE(above > 1000);
    // The mask must also rule voxels out, or it saves nothing.
    REQUIRE(skipped > 50000);
}

TEST_CASE("the surface probe finds the crossing that a fine march finds")
{
    auto grid             = cloud_grid(64);
    const float threshold = 0.1f;
    GridMedium medium(grid, 1.0f, RGB(1), 0, threshold);
    auto sampler = medium.sampler();
    // World length of one voxel (the grid is uniformly scaled).
    const nanovdb::Vec3f v = grid->nano().indexToWorldDirF(nanovdb::Vec3f(1, 0, 0));
    const float voxel      = v.length();
    Rng pick(5, 6);
    const Box3& box = medium.bounds();
    auto to_world   = [&](const nanovdb::Vec3f& p) {
        const nanovdb::Vec3f w = grid->nano().indexToWorldF(p);
        return Vec3(w[0], w[1], w[2]);
    };
    int both_hit = 0, agree = 0, rays = 600;
    for (int r = 0; r < rays; ++r) {
        Ray ray;
        if (r % 3 == 0) {
            // Along +x in a plane of cell faces (y a multiple of 8 in index
            // space), exactly parallel or nearly: the cell and voxel walks
            // must agree on which side of the face the ray is.
            nanovdb::Vec3f p = random_index_point(*grid, pick, 0);
            p[1]             = 8 * std::round(p[1] / 8);
            const float tilt = (r % 2) ? 1e-5f : 0.0f;
            ray = Ray{to_world(p) - Vec3(4, 0, 0), Vec3(1, tilt, 0).normalized()};
        } else {
            // Targets over the whole box, so that rays graze and miss the cloud too.
            Vec3 target =
                box.min + (box.max - box.min) *
                              Vec3(pick.uniform(), pick.uniform(), pick.uniform());
            Vec3 origin(-3 + 6 * pick.uniform(), 2 * pick.uniform() - 1, 3);
            ray = Ray{origin, (target - origin).normalized()};
        }
        float t0, t1;
        if (!intersect_box(medium.bounds(), ray, kInfty, t0, t1)) continue;
        // Reference: the first of steps of 1/40 voxel above the threshold.
        float t_ref = -1;
        for (float t = t0; t <= t1; t += voxel / 40)
            if (sampler.density(ray.at(t)) >= threshold) {
                t_ref = t;
                break;
            }
        float t_hit = -1;
        Vec3 gradient;
        const bool hit = sampler.along(ray).find_surface(t0, t1, t_hit, gradient);
        if (hit) REQUIRE(sampler.density(ray.at(t_hit)) >= threshold * 0.999f);
        if (hit && t_ref >= 0) {
            ++both_hit;
            agree += std::abs(t_hit - t_ref) < voxel / 40 + 1e-4f;
        } else {
            // A miss on one side only is a feature thinner than half a voxel.
            INFO("ray " << r << " probe " << hit << " reference " << (t_ref >= 0));
            CHECK(hit == (t_ref >= 0));
        }
    }
    REQUIRE(both_hit > 100);
    // Where both find a crossing, they find the same one (to the reference's
    // step) except where the probe steps over a sub-voxel feature.
    REQUIRE(agree >= 0.95 * both_hit);
}

TEST_CASE("majorants bound the values of inactive voxels too")
{
    // Trilinear lookups read inactive voxels; a file may store a value there.
    auto vdb = test::constant_cube_grid(-8, 7, 0.1f, 0.5f);
    vdb->tree().setValueOff(openvdb::Coord(2, 3, 4), 4.0f);
    auto grid = std::make_shared<DensityGrid>(*vdb);
    TrilinearSampler density(grid->nano());
    const nanovdb::Vec3f p(2.25f, 3.5f, 4.0f);
    const float value = density(p);
    REQUIRE(value > 1.0f);
    REQUIRE(grid->cell_bounds(nanovdb::Coord(0, 0, 0)).majorant >= value);
}

TEST_CASE("the parallel cell bounds equal a naive per-cell scan of their voxels")
{
    // Cell c's trilinear lookups read voxels 8c-1 .. 8c+8 on each axis: its
    // majorant is the largest of their values (and 0), its minorant the
    // smallest, found here cell by cell on the OpenVDB grid. The cube's fill
    // is stored as tiles above the leaf level, the cloud's as leaves.
    for (const openvdb::FloatGrid::Ptr& vdb :
         {make_builtin_grid("cloud", 40), test::constant_cube_grid(-20, 43, 0.05f, 0.7f),
          cube_of_tiles_with_leaves()}) {
        const DensityGrid grid(*vdb);
        const auto accessor = vdb->getConstAccessor();
        constexpr int n     = DensityGrid::kCellSize;
        for (size_t index = 0; index < grid.cell_count(); ++index) {
            const nanovdb::Coord o = grid.cell_origin(index);
            float highest = 0, lowest = std::numeric_limits<float>::infinity();
            for (int k = -1; k <= n; ++k)
                for (int j = -1; j <= n; ++j)
                    for (int i = -1; i <= n; ++i) {
                        const float v = accessor.getValue(
                            openvdb::Coord(o[0] + i, o[1] + j, o[2] + k));
                        highest = std::max(highest, v);
                        lowest  = std::min(lowest, v);
                    }
            const auto& bounds = grid.cell_bounds_at(index);
            INFO("cell " << index << " at " << o[0] << "," << o[1] << "," << o[2]);
            REQUIRE(bounds.majorant == highest);
            REQUIRE(bounds.minorant == (highest > 0 ? std::max(0.0f, lowest) : 0.0f));
        }
    }
}

TEST_CASE("the surface mask's bits equal a naive scan of each voxel's corners")
{
    // A voxel's bit is set when the largest of its eight corner values
    // reaches the threshold; cells that are wholly above it share one cell of
    // set bits, cells wholly below it have none.
    const float threshold = 0.1f;
    for (const openvdb::FloatGrid::Ptr& vdb :
         {make_builtin_grid("cloud", 40), cube_of_tiles_with_leaves()}) {
        auto grid = std::make_shared<DensityGrid>(*vdb);
        SurfaceMask mask(grid, threshold);
        const auto accessor = vdb->getConstAccessor();
        constexpr int n     = DensityGrid::kCellSize;
        size_t set = 0, clear = 0;
        for (size_t index = 0; index < grid->cell_count(); ++index) {
            const nanovdb::Coord o        = grid->cell_origin(index);
            const SurfaceMask::Cell* cell = mask.cell(o);
            for (int k = 0; k < n; ++k)
                for (int j = 0; j < n; ++j)
                    for (int i = 0; i < n; ++i) {
                        float corner_max = 0;
                        for (int c = 0; c < 8; ++c)
                            corner_max =
                                std::max(corner_max, accessor.getValue(openvdb::Coord(
                                                         o[0] + i + (c & 1),
                                                         o[1] + j + ((c >> 1) & 1),
                                                         o[2] + k + (c >> 2))));
                        const nanovdb::Coord voxel(o[0] + i, o[1] + j, o[2] + k);
                        const bool expected = corner_max >= threshold;
                        const bool flagged  = cell && cell->test(voxel);
                        if (flagged != expected)
                            FAIL("voxel " << voxel[0] << "," << voxel[1] << ","
                                          << voxel[2] << ": corner max " << corner_max
                                          << ", flagged " << flagged);
                        (expected ? set : clear)++;
                    }
        }
        REQUIRE(set > 1000);
        REQUIRE(clear > 1000);
    }
}

TEST_CASE("a grid whose active box needs too many majorant cells is refused at once")
{
    // An active 8192^3 tile is a file of a few hundred bytes; its cell table
    // would take 13 GB. The refusal names the extent and the limit.
    auto tile = test::constant_cube_grid(0, 8191, 0.001f, 1.0f);
    CHECK_THROWS_WITH(DensityGrid(*tile),
                      Catch::Contains("8192 x 8192 x 8192 voxels") &&
                          Catch::Contains("at most 134 million cells"));
    // Two far-apart voxels: the same limit, not std::bad_alloc.
    auto far      = openvdb::FloatGrid::create(0.0f);
    auto accessor = far->getAccessor();
    accessor.setValueOn(openvdb::Coord(0, 0, 0), 1.0f);
    accessor.setValueOn(openvdb::Coord(100000, 100000, 100000), 1.0f);
    CHECK_THROWS_WITH(DensityGrid(*far), Catch::Contains("majorant cells"));
}

TEST_CASE("a grid with voxels far from the origin is refused, not overflowed")
{
    // Float lookups are exact to 2^24, and a root tile may sit near 2^31,
    // where the cell table's int bounds would overflow.
    auto far      = openvdb::FloatGrid::create(0.0f);
    auto accessor = far->getAccessor();
    accessor.setValueOn(openvdb::Coord((1 << 25) + 3, 0, 0), 1.0f);
    CHECK_THROWS_WITH(DensityGrid(*far), Catch::Contains("out to index 33554435") &&
                                             Catch::Contains("towards the origin"));
    auto tile = openvdb::FloatGrid::create(0.0f);
    tile->tree().addTile(3, openvdb::Coord(2147483647 - 4095, 0, 0), 1.0f, true);
    CHECK_THROWS_WITH(DensityGrid(*tile), Catch::Contains("towards the origin"));
}
