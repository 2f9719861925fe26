#include "nested_windows.h"

#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "volume/cross_regression.h"

namespace gk::test {

namespace {

/// `count` random values in [lo, hi).
std::vector<float> random_values(size_t count, std::mt19937& rng, float lo, float hi)
{
    std::uniform_real_distribution<float> value(lo, hi);
    std::vector<float> values(count);
    for (float& v : values)
        v = value(rng);
    return values;
}

} // namespace

size_t nested_window_mismatches()
{
    // Radii 2 (smaller than the patch), 4 and 9, with two guides as the
    // plugin has: windows whose edges fall inside the groups of four offsets
    // a pass takes together. The crop of every radius lies inside the image,
    // so its edges are not the image's.
    const int w = 160, h = 90;
    const size_t n = size_t(w) * h * 3;
    std::mt19937 rng(91);
    const std::vector<float> a        = random_values(n, rng, 0, 1),
                             b        = random_values(n, rng, 0, 1),
                             variance = random_values(n, rng, 0.01f, 0.1f),
                             guide1   = random_values(n, rng, 0, 1),
                             guide2   = random_values(n, rng, 0, 1);
    const gkf::RegressionSources in{{a.data()},
                                    {b.data()},
                                    {variance.data(), 2.0f},
                                    {{guide1.data()}, {guide2.data()}}};
    const gkf::Tile tile{16, 144, 40, 72};
    gkf::CrossRegressionSettings nested;
    nested.radii = {2, 4, 9};
    std::vector<gkf::Planes3> together;
    for (size_t i = 0; i < nested.radii.size(); ++i)
        together.emplace_back(w, h, 0);
    gkf::cross_regression_tile_compact(in, w, h, tile, nested,
                                       {&together[0], &together[1], &together[2]});
    size_t mismatches = 0;
    for (size_t i = 0; i < nested.radii.size(); ++i) {
        gkf::CrossRegressionSettings alone = nested;
        alone.radii                        = {nested.radii[i]};
        gkf::Planes3 apart(w, h, 0);
        gkf::cross_regression_tile_compact(in, w, h, tile, alone, {&apart});
        for (int c = 0; c < 3; ++c)
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    const float one = together[i].c[c].data()[apart.index(x, y)];
                    const float two = apart.c[c].data()[apart.index(x, y)];
                    if (std::memcmp(&one, &two, sizeof one) == 0) continue;
                    if (mismatches++ == 0)
                        std::fprintf(stderr,
                                     "radius %d, x=%d y=%d channel %d: nested %.9g, "
                                     "alone %.9g\n",
                                     alone.radii[0], x, y, c, one, two);
                }
    }
    return mismatches;
}

} // namespace gk::test
