// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The noise-free guides against analytic single scattering and optical
// depth, and against the Monte Carlo layers they stand for.
#include <catch2/catch.hpp>

#include "render/guides.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

/// Pearson correlation of one channel of two layers over all pixels.
double correlation(const Film& f, Aov a, Aov b, int channel)
{
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    const double n = double(f.pixels());
    for (size_t p = 0; p < f.pixels(); ++p) {
        double x = f.value(a, p, channel), y = f.value(b, p, channel);
        sa += x, sb += y, saa += x * x, sbb += y * y, sab += x * y;
    }
    double cov = sab / n - sa * sb / (n * n);
    return cov / std::sqrt((saa / n - sa * sa / (n * n)) * (sbb / n - sb * sb / (n * n)));
}

/// A box lit by a sun shining the way the camera looks, with no sky.
SceneDesc sunlit_box(float sigma_t, float albedo, float g)
{
    SceneDesc d  = homogeneous_box_scene(sigma_t, RGB(albedo), g);
    d.lights     = {std::make_shared<DirectionalLight>(Vec3(0, 0, -1), RGB(2.0f))};
    d.render.spp = 2;
    return d;
}

} // namespace

TEST_CASE("the direct guide of a homogeneous box is its analytic single scattering")
{
    // Light enters through the face the camera looks into, so a point at depth
    // t is lit through t of medium: L = E p(pi) albedo (1 - exp(-2 sigma_t d)) / 2.
    const float sigma_t = 1.0f, albedo = 0.8f, g = 0.3f, depth = 2.0f;
    Film film =
        render(make_scene(sunlit_box(sigma_t, albedo, g)), RenderOptions{0, false});
    const double backscatter = (1 - g * g) / (4 * kPi * std::pow(1 + g, 3.0));
    const double expected =
        2.0 * backscatter * albedo * (1 - std::exp(-2 * sigma_t * depth)) / 2;
    for (size_t p = 0; p < film.pixels(); ++p)
        REQUIRE(film.value(Aov::guide_direct, p) == Approx(expected).epsilon(0.02));
}

TEST_CASE("the optical-depth guide is sigma_t times the path length")
{
    Film film = render(make_scene(sunlit_box(1.5f, 0.5f, 0)), RenderOptions{0, false});
    for (size_t p = 0; p < film.pixels(); ++p)
        REQUIRE(film.value(Aov::optical_depth, p) == Approx(1.5 * 2.0).epsilon(1e-3));
}

TEST_CASE("without scattering there is no indirect guide, with it there is")
{
    Film black = render(make_scene(sunlit_box(1.0f, 0.0f, 0)), RenderOptions{0, false});
    Film grey  = render(make_scene(sunlit_box(1.0f, 0.9f, 0)), RenderOptions{0, false});
    for (size_t p = 0; p < black.pixels(); ++p) {
        REQUIRE(black.value(Aov::guide_indirect, p) == 0);
        REQUIRE(grey.value(Aov::guide_indirect, p) > 0);
    }
}

TEST_CASE("the guides follow the rendered direct and indirect light of the cloud")
{
    SceneDesc d        = builtin_scene("cloud");
    d.medium.grid_data = make_builtin_grid("cloud", 40);
    d.camera.width = d.camera.height = 32;
    d.render.spp                     = 256;
    Film film                        = render(make_scene(d), RenderOptions{0, false});
    for (int c = 0; c < 3; ++c) {
        INFO("channel " << c);
        CHECK(correlation(film, Aov::guide_direct, Aov::direct, c) > 0.99);
        CHECK(correlation(film, Aov::guide_indirect, Aov::indirect, c) > 0.9);
    }
}

TEST_CASE("the direct guide follows an oblique sun's analytic single scattering")
{
    // The sun travels along w = (0.6, 0, -0.8): from the point at height z on
    // the camera ray (x = y = 0) the way to the sun leaves the box [-1, 1]^3
    // through the top (length (1 - z) / 0.8) or through x = -1 (1 / 0.6),
    // whichever comes first. The sweep's upstream point then falls between
    // cells, which the axis-aligned case never tests.
    const float sigma_t = 0.8f, albedo = 0.9f, g = 0.2f;
    SceneDesc d = sunlit_box(sigma_t, albedo, g);
    const Vec3 w(0.6f, 0.0f, -0.8f);
    d.lights  = {std::make_shared<DirectionalLight>(w, RGB(2.0f))};
    d.camera  = telephoto_camera(1); // one pixel, its ray on the z axis
    Film film = render(make_scene(d), RenderOptions{0, false});
    // wo = +z (back to the camera), wi = -w (to the sun): cos theta = -(wo . wi).
    const double cos_theta = -(0.8);
    const double phase =
        (1 - g * g) / (4 * kPi * std::pow(1 + g * g - 2 * g * cos_theta, 1.5));
    double expected = 0;
    const int n     = 20000;
    for (int i = 0; i < n; ++i) { // midpoint rule over the depth t in [0, 2]
        const double t = (i + 0.5) * 2.0 / n, z = 1 - t;
        const double to_sun = std::min((1 - z) / 0.8, 1 / 0.6);
        expected += std::exp(-sigma_t * (t + to_sun)) * sigma_t * (2.0 / n);
    }
    expected *= 2.0 * albedo * phase;
    for (size_t p = 0; p < film.pixels(); ++p)
        CHECK(film.value(Aov::guide_direct, p) == Approx(expected).epsilon(0.03));
}

TEST_CASE("a sun from the side reaches the camera ray through the medium it crosses")
{
    // The box spans x in [-0.2, 2] and the camera ray runs at x = 0: light
    // from -x crosses 0.2 of medium to reach it, light from +x 2.0, so with
    // sigma_t = 1 the first is brighter by about exp(1.8) = 6 (the sweep
    // along x must run with the light, not against it).
    SceneDesc base     = sunlit_box(1.0f, 0.9f, 0.0f);
    base.medium.bounds = Box3(Vec3(-0.2f, -1, -1), Vec3(2, 1, 1));
    base.camera        = telephoto_camera(1); // one pixel, its ray on the z axis
    auto lit_towards   = [&](float x) {
        SceneDesc d = base;
        d.lights    = {std::make_shared<DirectionalLight>(Vec3(x, 0, 0), RGB(1.0f))};
        Film f      = render(make_scene(d), RenderOptions{0, false});
        return double(f.value(Aov::guide_direct, 0));
    };
    const double from_minus_x = lit_towards(+1), from_plus_x = lit_towards(-1);
    CHECK(from_minus_x / from_plus_x == Approx(std::exp(1.8)).epsilon(0.02));
}

TEST_CASE("the transmitted guide is the sky seen through exp(-optical depth) of medium")
{
    // A sky of (1, 2, 3) behind a box of optical depth 1.2 along every ray:
    // what the camera sees of it is exp(-1.2) of it, the rest of guide_direct
    // is single scattering, and with a transparent film there is none.
    SceneDesc visible         = homogeneous_box_scene(0.6f, RGB(0.7f), 0.1f);
    visible.lights            = {std::make_shared<EnvironmentLight>(RGB(1, 2, 3))};
    SceneDesc hidden          = visible;
    hidden.render.transparent = true;
    RenderOptions guides_only;
    guides_only.progress        = false;
    guides_only.noise_free_only = true;
    Film seen                   = render(make_scene(visible), guides_only);
    Film none                   = render(make_scene(hidden), guides_only);
    for (size_t p = 0; p < seen.pixels(); ++p)
        for (int c = 0; c < 3; ++c) {
            const double tau = seen.value(Aov::optical_depth, p);
            REQUIRE(tau == Approx(1.2).epsilon(1e-3));
            REQUIRE(seen.value(Aov::guide_transmitted, p, c) ==
                    Approx((c + 1) * std::exp(-tau)).epsilon(1e-5));
            REQUIRE(none.value(Aov::guide_transmitted, p, c) == 0);
            REQUIRE(seen.value(Aov::guide_direct, p, c) ==
                    Approx(none.value(Aov::guide_direct, p, c) +
                           seen.value(Aov::guide_transmitted, p, c))
                        .epsilon(1e-6));
        }
}

TEST_CASE("lights of one direction share one guide beam, and their guides add")
{
    // Every environment is six beams along the axes: a hundred of them are
    // the six beams of their summed radiance, not six hundred fields.
    Lights many;
    for (int i = 0; i < 100; ++i)
        many.push_back(std::make_shared<EnvironmentLight>(RGB(0.01f)));
    many.push_back(std::make_shared<DirectionalLight>(Vec3(0, 0, -1), RGB(1.0f)));
    many.push_back(std::make_shared<DirectionalLight>(Vec3(0, 0, -1), RGB(1.0f)));
    const std::vector<LightDirection> beams = guide_light_directions(many);
    REQUIRE(beams.size() == 6);
    const Lights one = {std::make_shared<EnvironmentLight>(RGB(1.0f)),
                        std::make_shared<DirectionalLight>(Vec3(0, 0, -1), RGB(2.0f))};
    const std::vector<LightDirection> expected = guide_light_directions(one);
    REQUIRE(expected.size() == 6);
    for (size_t b = 0; b < beams.size(); ++b)
        for (int c = 0; c < 3; ++c)
            REQUIRE(beams[b].irradiance[c] == Approx(expected[b].irradiance[c]));

    SceneDesc d      = sunlit_box(1.0f, 0.8f, 0.3f);
    d.lights         = many;
    const Film split = render(make_scene(d), RenderOptions{0, false});
    d.lights         = one;
    const Film whole = render(make_scene(d), RenderOptions{0, false});
    for (size_t p = 0; p < whole.pixels(); ++p)
        for (Aov layer : {Aov::guide_direct, Aov::guide_indirect})
            for (int c = 0; c < 3; ++c)
                REQUIRE(split.value(layer, p, c) ==
                        Approx(whole.value(layer, p, c)).epsilon(1e-4));
}
