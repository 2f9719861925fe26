// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Physics against physics: analytic transmittance, white furnace, the
// homogeneous equivalent of a constant grid, and brute-force marching.
#include <catch2/catch.hpp>

#include "render/volpath.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

template <typename Sampler>
double mean_ratio_tracking(Sampler& sampler, const Ray& ray, float t0, float t1, int n,
                           double& std_error)
{
    double sum = 0, sum2 = 0;
    auto walk = sampler.along(ray);
    for (int i = 0; i < n; ++i) {
        Rng rng(7, uint64_t(i));
        double t = ratio_tracking_transmittance(walk, t0, t1, rng);
        sum += t;
        sum2 += t * t;
    }
    double mean = sum / n;
    std_error   = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
    return mean;
}

} // namespace

TEST_CASE("ratio tracking in a homogeneous medium averages to exp(-sigma_t d)")
{
    HomogeneousMedium medium(Box3(Vec3(-1), Vec3(1)), 1.5f, RGB(1), 0);
    auto sampler = medium.sampler();
    Ray ray{Vec3(0, 0, -5), Vec3(0, 0, 1)};
    double se;
    double t = mean_ratio_tracking(sampler, ray, 4.0f, 6.0f, 20000, se);
    REQUIRE(t == Approx(std::exp(-1.5 * 2)).margin(4 * se + 1e-4));
}

TEST_CASE("delta tracking lets a ray escape with probability exp(-sigma_t d)")
{
    HomogeneousMedium medium(Box3(Vec3(-1), Vec3(1)), 0.8f, RGB(1), 0);
    auto sampler = medium.sampler();
    Ray ray{Vec3(0, 0, -5), Vec3(0, 0, 1)};
    const int n = 40000;
    int escaped = 0;
    for (int i = 0; i < n; ++i) {
        Rng rng(3, uint64_t(i));
        float t;
        auto walk = sampler.along(ray);
        escaped += !sample_free_flight(walk, 4.0f, 6.0f, rng, t);
    }
    double p = std::exp(-0.8 * 2), se = std::sqrt(p * (1 - p) / n);
    REQUIRE(double(escaped) / n == Approx(p).margin(4 * se));
}

TEST_CASE("an absorbing slab in front of a uniform sky renders as exp(-sigma_t d)")
{
    const float sigma_t = 1.2f;
    SceneDesc d         = homogeneous_box_scene(sigma_t, RGB(0), 0);
    d.render.spp        = 4096;
    Film film           = render(make_scene(d), RenderOptions{0, false});
    // Each sample is a Bernoulli trial with p = exp(-sigma_t * 2).
    double p = std::exp(-sigma_t * 2.0),
           n = double(film.width) * film.height * d.render.spp;
    for (int c = 0; c < 3; ++c)
        REQUIRE(film_mean(film.plane(Aov::beauty), c) ==
                Approx(p).margin(4 * std::sqrt(p * (1 - p) / n)));
}

TEST_CASE("the half buffers of a Bernoulli slab differ by their analytic variance")
{
    // Every sample is 1 (it crossed the slab) or 0, with p = exp(-2 sigma_t):
    // a - b of the two halves of n samples has variance 4 p (1 - p) / n, so
    // the sum over pixels of (a - b)^2 over that is chi-square with one
    // degree of freedom per pixel.
    const float sigma_t = 1.2f;
    SceneDesc d         = homogeneous_box_scene(sigma_t, RGB(0), 0);
    d.camera            = telephoto_camera(24);
    d.render.spp        = 64;
    Film film           = render(make_scene(d), RenderOptions{0, false});
    const double p      = std::exp(-sigma_t * 2.0);
    const double var    = 4 * p * (1 - p) / d.render.spp;
    double chi2         = 0;
    for (size_t px = 0; px < film.pixels(); ++px) {
        double diff = film.value(Aov::beauty_a, px) - film.value(Aov::beauty_b, px);
        chi2 += diff * diff / var;
    }
    const double dof = double(film.pixels());
    REQUIRE(std::abs(chi2 - dof) <= 4 * std::sqrt(2 * dof));
}

TEST_CASE("white furnace: an albedo-1 cloud under a uniform sky is the sky everywhere")
{
    SceneDesc d            = builtin_scene("cloud");
    d.medium.grid_data     = make_builtin_grid("cloud", 32);
    d.medium.density_scale = 8;
    d.medium.albedo        = RGB(1);
    d.lights               = {std::make_shared<EnvironmentLight>(RGB(0.7f))};
    d.camera.width = d.camera.height = 12;
    d.render.spp                     = 256;
    Film film                        = render(make_scene(d), RenderOptions{0, false});
    double mean_variance             = 0;
    for (size_t p = 0; p < film.pixels(); ++p)
        mean_variance += film.value(Aov::variance, p);
    mean_variance /= double(film.pixels());
    double image_se = std::sqrt(mean_variance / double(film.pixels()));
    REQUIRE(film_mean(film.plane(Aov::beauty), 0) ==
            Approx(0.7).margin(5 * image_se + 1e-4));
    for (size_t p = 0; p < film.pixels(); ++p) {
        double sigma = std::sqrt(film.value(Aov::variance, p));
        REQUIRE(std::abs(film.value(Aov::beauty, p) - 0.7) <= 6 * sigma + 1e-4);
    }
}

TEST_CASE("a constant-density VDB renders like the equivalent homogeneous box")
{
    // Voxels -32..31 at 1/32: the trilinear ramp past the last voxel adds half
    // a voxel, so the equivalent box is [-32.5, 31.5] voxels.
    const float voxel    = 1.0f / 32;
    SceneDesc grid_scene = homogeneous_box_scene(1.0f, RGB(0.9f), 0.3f);
    grid_scene.lights.push_back(
        std::make_shared<DirectionalLight>(Vec3(0, -1, 0), RGB(2)));
    grid_scene.render.spp       = 2048;
    SceneDesc box_scene         = grid_scene;
    grid_scene.medium.type      = "vdb";
    grid_scene.medium.grid_data = constant_cube_grid(-32, 31, voxel, 1.0f);
    box_scene.medium.bounds     = Box3(Vec3(-32.5f * voxel), Vec3(31.5f * voxel));
    Film a                      = render(make_scene(grid_scene), RenderOptions{0, false});
    Film b                      = render(make_scene(box_scene), RenderOptions{0, false});
    require_films_agree(a, b);
}

TEST_CASE("ratio tracking agrees with brute-force dense marching on a real grid")
{
    GridMedium medium(std::make_shared<DensityGrid>(*make_builtin_grid("cloud", 48)),
                      20.0f, RGB(1), 0, 0.1f);
    auto sampler = medium.sampler();
    Rng pick(11, 0);
    for (int trial = 0; trial < 6; ++trial) {
        Vec3 target(0.6f * (pick.uniform() - 0.5f), 0.4f * (pick.uniform() - 0.5f), 0);
        Vec3 origin = Vec3(-3 + 6 * pick.uniform(), 2 * pick.uniform() - 1, 3);
        Ray ray{origin, (target - origin).normalized()};
        float t0, t1;
        REQUIRE(intersect_box(medium.bounds(), ray, kInfty, t0, t1));
        // Midpoint rule with steps of ~1/20 voxel: quadrature error << noise.
        const int steps = 4000;
        double optical = 0, dt = double(t1 - t0) / steps;
        for (int i = 0; i < steps; ++i)
            optical += sampler.sigma_t(ray.at(float(t0 + (i + 0.5) * dt))) * dt;
        double se;
        double estimate = mean_ratio_tracking(sampler, ray, t0, t1, 20000, se);
        INFO("trial " << trial << " optical depth " << optical);
        REQUIRE(estimate == Approx(std::exp(-optical)).margin(4 * se + 2e-3));
    }
}

TEST_CASE("grid cell bounds hold the interpolated density everywhere in their cell")
{
    auto grid = std::make_shared<DensityGrid>(*make_builtin_grid("cloud", 128));
    GridMedium medium(grid, 1.0f, RGB(1), 0, 0.1f);
    auto sampler = medium.sampler();
    Rng rng(5, 5);
    const auto& ib                   = grid->index_bounds();
    int cells_with_positive_minorant = 0;
    for (int i = 0; i < 200000; ++i) {
        nanovdb::Vec3f p(ib.min()[0] + rng.uniform() * (ib.max()[0] - ib.min()[0]),
                         ib.min()[1] + rng.uniform() * (ib.max()[1] - ib.min()[1]),
                         ib.min()[2] + rng.uniform() * (ib.max()[2] - ib.min()[2]));
        nanovdb::Vec3f w    = grid->nano().indexToWorldF(p);
        nanovdb::Coord cell = nanovdb::Coord::Floor(p) & ~(DensityGrid::kCellSize - 1);
        float density       = sampler.density(Vec3(w[0], w[1], w[2]));
        DensityGrid::CellBounds bounds = grid->cell_bounds(cell);
        if (density > bounds.majorant || density < bounds.minorant)
            FAIL("density " << density << " outside [" << bounds.minorant << ", "
                            << bounds.majorant << "]");
        cells_with_positive_minorant += bounds.minorant > 0;
    }
    // The minorants are not all trivially zero, or residual tracking is moot.
    REQUIRE(cells_with_positive_minorant > 0);
}
