// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The pixel filter: samples land in proportion to the filter, which is
// checked against each filter's own formula integrated naively, and a
// rendered mask across a straight edge is the filter's CDF there.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <fstream>

#include "render/pixel_filter.h"
#include "render/scene.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

/// Each filter's definition, written out again (Cycles' widths).
double reference_weight(PixelFilterType type, double width, double x)
{
    switch (type) {
    case PixelFilterType::box:
        return std::abs(x) <= width / 2 ? 1 : 0;
    case PixelFilterType::gaussian: {
        const double sigma = width / 4;
        return std::abs(x) <= 1.5 * width ? std::exp(-x * x / (2 * sigma * sigma)) : 0;
    }
    case PixelFilterType::blackman_harris: {
        if (std::abs(x) > width) return 0;
        const double t = 2 * M_PI * (x + width) / (2 * width);
        return 0.35875 - 0.48829 * std::cos(t) + 0.14128 * std::cos(2 * t) -
               0.01168 * std::cos(3 * t);
    }
    }
    return 0;
}

/// The filter's probability of [a, b) (offsets from the pixel centre), by a
/// fine midpoint sum over the whole support.
double reference_probability(PixelFilterType type, double width, double a, double b)
{
    const double r = 2 * width;
    const int n    = 200000;
    double inside = 0, total = 0;
    for (int i = 0; i < n; ++i) {
        const double x = -r + 2 * r * (i + 0.5) / n, w = reference_weight(type, width, x);
        total += w;
        if (x >= a && x < b) inside += w;
    }
    return inside / total;
}

const PixelFilterType kTypes[] = {PixelFilterType::box, PixelFilterType::gaussian,
                                  PixelFilterType::blackman_harris};

} // namespace

TEST_CASE("a 1-pixel box pixel filter places samples exactly where the jitter says")
{
    const PixelFilter box(PixelFilterDesc{});
    for (float u : {0.0f, 0.125f, 0.3f, 0.5f, 0.7071f, 0.99999994f}) {
        const float o = box.offset(u);
        CHECK(std::memcmp(&o, &u, sizeof o) == 0);
    }
}

TEST_CASE("pixel filter samples land in proportion to the filter")
{
    for (PixelFilterType type : kTypes)
        for (float width : {1.0f, 1.5f, 3.0f}) {
            INFO(pixel_filter_name(type) << " " << width);
            const PixelFilter filter({type, width});
            const double r       = filter.radius();
            const double support = type == PixelFilterType::box        ? width / 2
                                   : type == PixelFilterType::gaussian ? 1.5 * width
                                                                       : width;
            CHECK(r == Approx(support));
            // Stratified u: the histogram of offsets in 40 bins across the support.
            const int bins = 40, n = 400000;
            std::vector<double> histogram(bins, 0.0);
            for (int i = 0; i < n; ++i) {
                const double x = filter.offset((i + 0.5f) / n) - 0.5;
                REQUIRE(std::abs(x) <= r + 1e-5);
                histogram[std::clamp(int((x + r) / (2 * r) * bins), 0, bins - 1)] +=
                    1.0 / n;
            }
            for (int b = 0; b < bins; ++b) {
                const double lo = -r + 2 * r * b / bins, hi = lo + 2 * r / bins;
                INFO("bin " << b << " [" << lo << ", " << hi << ")");
                CHECK(histogram[b] ==
                      Approx(reference_probability(type, width, lo, hi)).margin(1e-3));
            }
        }
}

TEST_CASE("a pixel filter is read from the scene file, and bad ones are refused")
{
    auto load = [](const std::string& text) {
        const std::string path = "pixel_filter_test.json";
        std::ofstream(path)
            << R"({"medium": {"type": "homogeneous", "bounds": [[-1, -1, -1], [1, 1, 1]]}, )"
            << text.substr(1);
        return load_scene_file(path);
    };
    const SceneDesc d = load(
        R"({"render": {"pixel_filter": {"type": "blackman-harris", "width": 1.5}}})");
    CHECK(d.render.pixel_filter.type == PixelFilterType::blackman_harris);
    CHECK(d.render.pixel_filter.width == 1.5f);
    auto refusal = [&](const std::string& text) {
        try {
            load(text);
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    CHECK_THAT(
        refusal(R"({"render": {"pixel_filter": {"type": "gausian"}}})"),
        Catch::Contains("'render.pixel_filter.type': 'gausian' is not a pixel filter") &&
            Catch::Contains("did you mean 'gaussian'"));
    CHECK_THAT(refusal(R"({"render": {"pixel_filter": {"width": 0}}})"),
               Catch::Contains("'render.pixel_filter.width': 0 must be in (0, 16]"));
    CHECK_THAT(refusal(R"({"render": {"pixel_filter": {"radius": 1}}})"),
               Catch::Contains("unknown key"));
}

TEST_CASE("the mask across a straight edge is the pixel filter's CDF there")
{
    // A box face seen head-on through a telephoto lens whose axis grazes the
    // face's edge x = 1: the edge is the image's vertical centre line, and a
    // pixel's mask is the share of its samples that land left of it.
    const int w = 16, h = 8;
    for (PixelFilterType type : kTypes) {
        INFO(pixel_filter_name(type));
        SceneDesc d           = homogeneous_box_scene(4.0f, RGB(0.5f), 0.0f);
        d.camera              = telephoto_camera(w);
        d.camera.height       = h;
        d.camera.position     = Vec3(1, 0, 100);
        d.camera.target       = Vec3(1, 0, 0);
        d.render.spp          = 1024;
        d.render.pixel_filter = {type, 1.5f};
        RenderOptions o{0, false};
        o.guides          = false;
        o.noise_free_only = true;
        const Film film   = render(make_scene(d), o);
        for (int x = 0; x < w; ++x) {
            double mask = 0;
            for (int y = 0; y < h; ++y)
                mask += film.value(Aov::mask, film.index(x, y), 0) / h;
            // Left of the edge: offsets below w/2 - (x + 1/2) from the centre.
            const double expected =
                reference_probability(type, 1.5, -1e9, 0.5 * w - (x + 0.5));
            const double se = std::sqrt(expected * (1 - expected) / (h * d.render.spp));
            INFO("column " << x);
            CHECK(mask == Approx(expected).margin(5 * se + 1e-3));
        }
    }
}
