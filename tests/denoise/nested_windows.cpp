// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "nested_windows.h"

#include <cstdio>
#include <cstring>
#include <random>
#include <utility>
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
    // Per window its intercept, then per guide its slope, the regressor's
    // mean and its mean square: kPlanes planes.
    constexpr size_t kGuides = 2, kPlanes = 1 + 3 * kGuides;
    auto fits_of = [&](std::vector<gkf::Planes3>& planes, size_t windows) {
        for (size_t i = 0; i < windows * kPlanes; ++i)
            planes.emplace_back(w, h, 0);
        std::vector<gkf::WindowFit> fits;
        for (size_t i = 0; i < windows; ++i) {
            gkf::Planes3* first = &planes[i * kPlanes];
            gkf::WindowFit fit{first, {}, {}, {}};
            for (size_t j = 0; j < kGuides; ++j) {
                fit.slopes.push_back(first + 1 + j);
                fit.offset_mean.push_back(first + 1 + kGuides + j);
                fit.offset_square.push_back(first + 1 + 2 * kGuides + j);
            }
            fits.push_back(std::move(fit));
        }
        return fits;
    };
    std::vector<gkf::Planes3> together;
    gkf::cross_regression_tile_compact(in, w, h, tile, nested,
                                       fits_of(together, nested.radii.size()));
    size_t mismatches = 0;
    for (size_t i = 0; i < nested.radii.size(); ++i) {
        gkf::CrossRegressionSettings alone = nested;
        alone.radii                        = {nested.radii[i]};
        std::vector<gkf::Planes3> apart;
        gkf::cross_regression_tile_compact(in, w, h, tile, alone, fits_of(apart, 1));
        for (size_t plane = 0; plane < kPlanes; ++plane)
            for (int c = 0; c < 3; ++c)
                for (int y = tile.y0; y < tile.y1; ++y)
                    for (int x = tile.x0; x < tile.x1; ++x) {
                        const size_t at = apart[plane].index(x, y);
                        const float one = together[i * kPlanes + plane].c[c].data()[at];
                        const float two = apart[plane].c[c].data()[at];
                        if (std::memcmp(&one, &two, sizeof one) == 0) continue;
                        if (mismatches++ == 0)
                            std::fprintf(stderr,
                                         "radius %d, plane %zu (0: intercept), x=%d y=%d "
                                         "channel %d: nested %.9g, alone %.9g\n",
                                         alone.radii[0], plane, x, y, c, one, two);
                    }
    }
    return mismatches;
}

} // namespace gk::test
