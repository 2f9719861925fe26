// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The lat-long environment map against quadrature and against the constant
// environment: orientation, pdf normalisation, importance sampling, the MIS
// pair of emitter and phase sampling, and a whole render.
#include <cstring>
#include <fstream>
#include <iterator>

#include <unistd.h>

#include <catch2/catch.hpp>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include "render/distribution.h"
#include "render/environment_map.h"
#include "render/phase.h"
#include "render/rng.h"
#include "render/volpath.h"
#include "test_scenes.h"

using namespace gk;
using namespace gk::test;

namespace {

/// A sky brighter towards the top, with a small hot spot: far from what
/// uniform sampling would handle well.
EnvironmentMap test_sky(int width = 32, int height = 16)
{
    std::vector<RGB> texels(size_t(width) * size_t(height));
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            RGB c = RGB(0.2f, 0.3f, 0.5f) * (1.5f - float(y) / float(height));
            if (x == width / 4 && y == height / 4) c = RGB(40, 35, 30);
            if (y == height - 1) c = RGB(0); // black ground row
            texels[size_t(y) * size_t(width) + size_t(x)] = c;
        }
    return EnvironmentMap(width, height, std::move(texels));
}

/// Midpoint quadrature of f over the sphere in (cos theta, phi).
template <typename F>
double integrate_sphere(F&& f, int n_theta = 800, int n_phi = 1600)
{
    double sum = 0;
    for (int i = 0; i < n_theta; ++i)
        for (int j = 0; j < n_phi; ++j) {
            double z = -1 + 2 * (i + 0.5) / n_theta, phi = 2 * kPi * (j + 0.5) / n_phi;
            double r = std::sqrt(1 - z * z);
            sum += f(Vec3(float(r * std::cos(phi)), float(z), float(r * std::sin(phi))));
        }
    return sum * 4 * kPi / (double(n_theta) * n_phi);
}

} // namespace

TEST_CASE("a discrete distribution samples each index with its probability")
{
    DiscreteDistribution d({0, 3, 1, 0, 4, 0});
    REQUIRE(d.total() == 8);
    std::vector<int> counts(6, 0);
    Rng rng(1, 1);
    const int n   = 80000;
    double within = 0;
    for (int i = 0; i < n; ++i) {
        double u_within;
        size_t k = d.sample(rng.uniform(), u_within);
        ++counts[k];
        within += u_within;
    }
    // Zero-probability indices are never drawn, even at u = 0 and u -> 1.
    double u_within;
    REQUIRE(d.sample(0.0, u_within) == 1);
    REQUIRE(d.sample(0.9999999, u_within) == 4);
    REQUIRE(counts[0] + counts[3] + counts[5] == 0);
    for (size_t k : {1, 2, 4}) {
        double p = d.pmf(k), se = std::sqrt(p * (1 - p) / n);
        REQUIRE(double(counts[k]) / n == Approx(p).margin(4 * se));
    }
    // The rescaled uniform is uniform within the interval.
    REQUIRE(within / n == Approx(0.5).margin(4 * std::sqrt(1.0 / 12 / n)));
}

TEST_CASE("the environment map follows the lat-long convention")
{
    // One bright texel at a time; the lookup along the documented directions
    // must find it.
    const int w = 8, h = 4;
    auto lookup = [&](int x, int y, const Vec3& dir) {
        std::vector<RGB> texels(size_t(w * h), RGB(0));
        texels[size_t(y * w + x)] = RGB(1);
        return EnvironmentMap(w, h, texels).eval(dir.normalized()).x;
    };
    REQUIRE(lookup(0, 0, Vec3(0.001f, 1, -0.1f)) == 1);  // top row: +Y
    REQUIRE(lookup(4, 2, Vec3(0, -0.1f, 1)) == 1);       // centre: +Z
    REQUIRE(lookup(2, 1, Vec3(1, 0.1f, 0)) == 1);        // u = 0.25: +X
    REQUIRE(lookup(6, 1, Vec3(-1, 0.1f, 0)) == 1);       // u = 0.75: -X
    REQUIRE(lookup(0, 2, Vec3(0.01f, -0.1f, -1)) == 1);  // u just above 0: -Z
    REQUIRE(lookup(7, 2, Vec3(-0.01f, -0.1f, -1)) == 1); // u just below 1: -Z
    REQUIRE(EnvironmentMap::direction(0.25f, 0.5f).x == Approx(1));
    REQUIRE(EnvironmentMap::direction(0.5f, 0.5f).z == Approx(1));
}

TEST_CASE("the environment map's pdf integrates to one and matches its samples")
{
    EnvironmentMap sky = test_sky();
    REQUIRE(integrate_sphere([&](const Vec3& w) { return sky.pdf(w); }) ==
            Approx(1).epsilon(2e-3));
    // Importance sampling estimates the integral of the radiance.
    const double exact = integrate_sphere([&](const Vec3& w) { return sky.eval(w).x; });
    Rng rng(2, 3);
    double sum = 0, sum2 = 0;
    const int n = 50000;
    for (int i = 0; i < n; ++i) {
        EnvironmentMap::Sample s = sky.sample(rng.uniform(), rng.uniform());
        REQUIRE(s.pdf > 0);
        REQUIRE(s.direction.length() == Approx(1).epsilon(1e-5));
        REQUIRE(s.pdf == sky.pdf(s.direction));
        double f = sky.eval(s.direction).x / s.pdf;
        sum += f;
        sum2 += f * f;
    }
    double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / n);
    REQUIRE(mean == Approx(exact).margin(4 * se + 1e-3 * exact));
    // The pdf is proportional to the mean RGB, so mean RGB / pdf is the same
    // for every sample: the integral of the mean RGB.
    auto mean_rgb = [](const RGB& c) { return (c.x + c.y + c.z) / 3.0; };
    const double exact_mean_rgb =
        integrate_sphere([&](const Vec3& w) { return mean_rgb(sky.eval(w)); });
    for (int i = 0; i < 1000; ++i) {
        EnvironmentMap::Sample s = sky.sample(rng.uniform(), rng.uniform());
        REQUIRE(mean_rgb(sky.eval(s.direction)) / s.pdf ==
                Approx(exact_mean_rgb).epsilon(2e-3));
    }
}

TEST_CASE("environment map samples fall in texels by mean RGB times solid angle, "
          "uniformly within each")
{
    const int w = 32, h = 16;
    EnvironmentMap sky = test_sky(w, h);
    // Expected texel probabilities from the texels themselves, and the texel
    // of a direction, both computed here independently of the class.
    auto texel_of = [&](const Vec3& d, double& u, double& cos_theta) {
        u = std::atan2(double(d.x), -double(d.z)) / (2 * kPi);
        if (u < 0) u += 1;
        cos_theta      = d.y;
        const double v = std::acos(std::clamp(cos_theta, -1.0, 1.0)) / kPi;
        return std::min(int(v * h), h - 1) * w + std::min(int(u * w), w - 1);
    };
    std::vector<double> expected(size_t(w * h));
    double total = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double solid_angle =
                2 * kPi / w * (std::cos(kPi * y / h) - std::cos(kPi * (y + 1) / h));
            const RGB c =
                sky.eval(EnvironmentMap::direction((x + 0.5f) / w, (y + 0.5f) / h));
            total += expected[size_t(y * w + x)] = (c.x + c.y + c.z) / 3 * solid_angle;
        }
    const int n = 300000;
    std::vector<int> counts(size_t(w * h), 0);
    // Where the samples fall inside the hot texel (x = w/4, y = h/4).
    const int hot   = h / 4 * w + w / 4;
    const double c0 = std::cos(kPi * (h / 4) / h), c1 = std::cos(kPi * (h / 4 + 1) / h);
    int in_hot = 0, hot_upper_half = 0, hot_left_half = 0;
    Rng rng(8, 9);
    for (int i = 0; i < n; ++i) {
        double u, cos_theta;
        const int t =
            texel_of(sky.sample(rng.uniform(), rng.uniform()).direction, u, cos_theta);
        ++counts[size_t(t)];
        if (t == hot) {
            ++in_hot;
            hot_upper_half += cos_theta > 0.5 * (c0 + c1);
            hot_left_half += u * w - (w / 4) < 0.5;
        }
    }
    double chi2 = 0;
    int dof     = -1;
    for (size_t t = 0; t < counts.size(); ++t) {
        const double e = n * expected[t] / total;
        if (e == 0) {
            REQUIRE(counts[t] == 0); // the black ground row is never sampled
            continue;
        }
        chi2 += (counts[t] - e) * (counts[t] - e) / e;
        ++dof;
    }
    INFO("chi2 " << chi2 << " for " << dof << " degrees of freedom");
    REQUIRE(chi2 < dof + 5 * std::sqrt(2.0 * dof));
    // Uniform in cos(theta) and in phi within the texel.
    REQUIRE(in_hot > 10000);
    const double half_se = std::sqrt(0.25 / in_hot);
    REQUIRE(double(hot_upper_half) / in_hot == Approx(0.5).margin(5 * half_se));
    REQUIRE(double(hot_left_half) / in_hot == Approx(0.5).margin(5 * half_se));
}

TEST_CASE(
    "emitter and phase sampling of the map, MIS-weighted, sum to the lit phase integral")
{
    // The estimator of VolPath's sample_emitters + add_escaped for one vertex
    // in vacuum: both strategies with power-heuristic weights.
    EnvironmentMap sky = test_sky();
    HGPhaseFunction phase(0.6f);
    const Vec3 wo      = Vec3(0.3f, -0.5f, 0.8f).normalized();
    const double exact = integrate_sphere(
        [&](const Vec3& w) { return sky.eval(w).x * phase.eval(wo, w); });
    Rng rng(4, 5);
    double sum = 0, sum2 = 0;
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        double f                 = 0;
        EnvironmentMap::Sample e = sky.sample(rng.uniform(), rng.uniform());
        if (e.pdf > 0)
            f += sky.eval(e.direction).x * phase.eval(wo, e.direction) *
                 power_heuristic(e.pdf, phase.pdf(wo, e.direction)) / e.pdf;
        PhaseSample p = phase.sample(wo, rng.uniform(), rng.uniform());
        f += sky.eval(p.wi).x * power_heuristic(p.pdf, sky.pdf(p.wi));
        sum += f;
        sum2 += f * f;
    }
    double mean = sum / n, se = std::sqrt((sum2 / n - mean * mean) / n);
    REQUIRE(mean == Approx(exact).margin(4 * se + 2e-3 * exact));
}

TEST_CASE("the path tracer's MIS of the map agrees with phase sampling alone")
{
    // Two unbiased estimators of the same pixel: emitter + phase sampling with
    // power-heuristic weights, and phase sampling alone.
    // A dim sky with a hot spot 30 degrees off the view axis behind the
    // medium, where forward scattering (g = 0.6) makes phase sampling find it
    // often and the MIS weights matter most.
    const int w = 32, h = 16;
    std::vector<RGB> texels(size_t(w * h), RGB(0.3f, 0.35f, 0.4f));
    for (int y : {7, 8})
        for (int x : {2, 3})
            texels[size_t(y * w + x)] = RGB(20);
    const Lights lights = {std::make_shared<EnvironmentLight>(
        RGB(1), std::make_shared<EnvironmentMap>(w, h, texels))};
    HomogeneousMedium medium(Box3(Vec3(-1), Vec3(1)), 2.0f, RGB(0.8f), 0.6f);
    // At max_depth 2 both take the light at the last event without the
    // phase sample that would follow: an emitter sample, or phase alone's.
    PathSettings settings;
    settings.max_depth = GENERATE(1000, 2);
    INFO("max_depth " << settings.max_depth);
    PathSettings phase_only    = settings;
    phase_only.environment_nee = false;
    const Ray ray{Vec3(0.3f, 0.2f, 5), Vec3(0, 0, -1)};
    // Different seeds: the two estimates must be independent for the test's
    // standard error to hold.
    auto estimate = [&](const PathSettings& s, uint64_t seed, double& std_error) {
        VolPath<HomogeneousMedium> path(medium, lights, s);
        auto sampler = medium.sampler();
        double sum = 0, sum2 = 0;
        const int n = 400000;
        for (int i = 0; i < n; ++i) {
            Rng rng(seed, uint64_t(i));
            CameraSampleResult r = path.trace(ray, sampler, rng);
            double value         = luminance(r.direct + r.indirect);
            sum += value;
            sum2 += value * value;
        }
        double mean = sum / n;
        std_error   = std::sqrt((sum2 / n - mean * mean) / n);
        return mean;
    };
    double se_mis, se_phase;
    double mis   = estimate(settings, 17, se_mis),
           phase = estimate(phase_only, 18, se_phase);
    INFO("MIS " << mis << " +- " << se_mis << ", phase only " << phase << " +- "
                << se_phase);
    REQUIRE(std::abs(mis - phase) <= 5 * std::hypot(se_mis, se_phase));
    // Emitter sampling is what makes the hot spot affordable.
    REQUIRE(se_mis < se_phase);
}

TEST_CASE("a constant map renders like the constant environment")
{
    // Two estimators of one image: after the first scattering event, phase
    // samples alone find the constant, emitter samples MIS-weighted against
    // them find the map. At max_depth 2 no phase sample follows the second
    // event: there the map's emitter sample carries its whole estimate, and
    // the constant gets a phase sample.
    const int max_depth = GENERATE(1000, 2);
    INFO("max_depth " << max_depth);
    SceneDesc constant        = homogeneous_box_scene(1.5f, RGB(0.9f), 0.5f);
    constant.render.max_depth = max_depth;
    const auto sun      = std::make_shared<DirectionalLight>(Vec3(0, -1, 0), RGB(2));
    const RGB sky       = RGB(0.3f, 0.4f, 0.5f);
    constant.lights     = {sun, std::make_shared<EnvironmentLight>(sky)};
    constant.render.spp = 2048;
    SceneDesc mapped    = constant;
    mapped.render.seed  = constant.render.seed + 1; // independent, for the test's error
    // A map of ones, scaled by the same radiance.
    mapped.lights = {sun, std::make_shared<EnvironmentLight>(
                              sky, std::make_shared<EnvironmentMap>(
                                       16, 8, std::vector<RGB>(16 * 8, RGB(1))))};
    Film a        = render(make_scene(constant), RenderOptions{0, false});
    Film b        = render(make_scene(mapped), RenderOptions{0, false});
    require_films_agree(a, b);
}

TEST_CASE("a camera ray that misses the medium sees the map behind it")
{
    SceneDesc d = homogeneous_box_scene(1.0f, RGB(0), 0);
    // Move the box out of view: the telephoto camera looks along -Z.
    d.medium.bounds = Box3(Vec3(10), Vec3(11));
    std::vector<RGB> texels(8 * 4, RGB(0));
    texels[2 * 8 + 0] =
        RGB(0.5f, 1, 2); // u in [0, 1/8), v in [0.5, 0.75): -Z, just below
    texels[2 * 8 + 7] = RGB(0.5f, 1, 2); // the other side of the seam
    texels[1 * 8 + 0] = RGB(0.5f, 1, 2); // and just above the horizon
    texels[1 * 8 + 7] = RGB(0.5f, 1, 2);
    d.lights          = {std::make_shared<EnvironmentLight>(
        RGB(2), std::make_shared<EnvironmentMap>(8, 4, texels))};
    d.render.spp      = 4;
    Film film         = render(make_scene(d), RenderOptions{0, false});
    REQUIRE(film_mean(film.plane(Aov::beauty), 0) == Approx(1));
    REQUIRE(film_mean(film.plane(Aov::beauty), 2) == Approx(4));
}

TEST_CASE("an environment map is read from an image file")
{
    const int w = 8, h = 4;
    OIIO::ImageBuf buf(OIIO::ImageSpec(w, h, 3, OIIO::TypeDesc::FLOAT));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float value[3] = {float(x), float(y), 1};
            buf.setpixel(x, y, value);
        }
    REQUIRE(buf.write("test_env_map.exr"));
    EnvironmentMap map = EnvironmentMap::read("test_env_map.exr");
    REQUIRE(map.width() == w);
    REQUIRE(map.height() == h);
    // Texel (x = 2, y = 1) is at u = 0.25 (+X), v just above the horizon.
    REQUIRE(map.eval(Vec3(1, 0.1f, 0).normalized()) == RGB(2, 1, 1));

    // Negative radiance is an error naming the file and the pixel.
    const float negative[3] = {0, -1, 0};
    buf.setpixel(3, 2, negative);
    REQUIRE(buf.write("test_env_map.exr"));
    REQUIRE_THROWS_WITH(EnvironmentMap::read("test_env_map.exr"),
                        Catch::Contains("test_env_map.exr") &&
                            Catch::Contains("pixel (3, 2)"));
    REQUIRE_THROWS_WITH(EnvironmentMap::read("no_such_map.exr"),
                        Catch::Contains("no_such_map.exr"));
    std::remove("test_env_map.exr");
}

TEST_CASE("an environment map too large to sample is refused from its header")
{
    // A 16x16 file whose header claims 2^26 x 16 texels (34 GB to sample;
    // OpenEXR takes no wider scanline, and a taller image's offset table
    // would run past the file): refused from the header, before any pixel is
    // decoded, where the machine has less memory.
    const double physical = double(::sysconf(_SC_PHYS_PAGES)) * ::sysconf(_SC_PAGE_SIZE);
    if (physical > 34e9) {
        WARN("skipped: this machine has " << physical / 1e9 << " GB, enough for the map");
        return;
    }
    const std::string path = "test_env_map_huge.exr";
    OIIO::ImageSpec spec(16, 16, 3, OIIO::TypeDesc::HALF);
    spec.attribute("compression", "none");
    OIIO::ImageBuf small(spec);
    REQUIRE(small.write(path));
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)),
                      std::istreambuf_iterator<char>());
    const std::string key("dataWindow\0box2i\0", 17);
    const size_t at = bytes.find(key);
    REQUIRE(at != std::string::npos);
    const int32_t xmax = (1 << 26) - 1; // after the size, xmin and ymin
    std::memcpy(&bytes[at + key.size() + 4 + 8], &xmax, sizeof xmax);
    std::ofstream(path, std::ios::binary) << bytes;
    REQUIRE_THROWS_WITH(EnvironmentMap::read(path), Catch::Contains(path) &&
                                                        Catch::Contains("67108864x16") &&
                                                        Catch::Contains("GB to sample"));
}
