// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The `volume` filter (plugins/volume) run through the built plugin as
// gkdenoise loads it: against a naive double-precision reference written
// straight from the algorithm documented in plugins/volume/cross_regression.h,
// and against what it must do to constant images, pure noise and edges.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "filter_test_support.h"
#include "nested_windows.h"
#include "volume/noise_estimate.h"

using namespace gk;
using namespace gk::test;

namespace {

// Fixed inside the plugin (CrossRegressionSettings); radius is its only
// parameter.
constexpr int kPatchRadius   = 3;
constexpr double kK          = 1.0;  // the NL-means bandwidth of half buffers
constexpr double kOneRenderK = 1.25; // and of one render
constexpr double kRidge      = 1e-3;

/// Every layer the plugin reads, interleaved RGB, and the two it writes.
struct VolumeImages {
    int width, height;
    std::vector<float> direct_a, direct_b, direct_variance;
    std::vector<float> indirect_a, indirect_b, indirect_variance;
    std::vector<float> guide_direct, guide_indirect;

    VolumeImages(int w, int h)
        : width(w), height(h), direct_a(size()), direct_b(size()),
          direct_variance(size()), indirect_a(size()), indirect_b(size()),
          indirect_variance(size()), guide_direct(size()), guide_indirect(size())
    {
    }
    size_t size() const { return size_t(width) * height * 3; }
    size_t at(int x, int y, int c) const { return 3 * (size_t(y) * width + x) + c; }
};

struct Light {
    std::vector<float> direct, indirect;
};

/// The layers of `img` under their filter_plugin.h names.
LayerImages layers_of(const VolumeImages& img, Light& out)
{
    LayerImages layers;
    layers.inputs = {{"direct_a", img.direct_a.data()},
                     {"direct_b", img.direct_b.data()},
                     {"direct_variance", img.direct_variance.data()},
                     {"indirect_a", img.indirect_a.data()},
                     {"indirect_b", img.indirect_b.data()},
                     {"indirect_variance", img.indirect_variance.data()},
                     {"guide_direct", img.guide_direct.data()},
                     {"guide_indirect", img.guide_indirect.data()}};
    out.direct.assign(img.size(), -1.0f);
    out.indirect.assign(img.size(), -1.0f);
    layers.outputs = {{"direct", out.direct.data()}, {"indirect", out.indirect.data()}};
    return layers;
}

/// The layers of `img` as one render: its A halves are the whole lights, and
/// its variance layers their variance (the whole's, not a half's). Without
/// `variances`, none: the plugin estimates them.
LayerImages one_render_layers_of(const VolumeImages& img, Light& out,
                                 bool variances = true)
{
    LayerImages layers;
    layers.inputs = {{"direct", img.direct_a.data()},
                     {"indirect", img.indirect_a.data()},
                     {"guide_direct", img.guide_direct.data()},
                     {"guide_indirect", img.guide_indirect.data()}};
    if (variances) {
        layers.inputs["direct_variance"]   = img.direct_variance.data();
        layers.inputs["indirect_variance"] = img.indirect_variance.data();
    }
    out.direct.assign(img.size(), -1.0f);
    out.indirect.assign(img.size(), -1.0f);
    layers.outputs = {{"direct", out.direct.data()}, {"indirect", out.indirect.data()}};
    return layers;
}

/// `img` with the variance of its A halves' means in its variance layers
/// (twice the whole's): what one_render_layers_of passes with the A halves
/// as the whole lights, for tests whose outcome depends on the variance
/// being the true one.
VolumeImages as_one_render(VolumeImages img)
{
    for (std::vector<float>* variance : {&img.direct_variance, &img.indirect_variance})
        for (float& v : *variance)
            v *= 2;
    return img;
}

const FilterPlugin& volume_plugin(Variant variant = Variant::Default)
{
    std::string error;
    const FilterPlugin* plugin = built_plugins(variant).find("volume", error);
    INFO(error);
    REQUIRE(plugin);
    return *plugin;
}

/// Runs the volume filter with one window of `radius` (select=0), or with
/// the per-pixel choice between two (select=1), at full resolution (scale=1)
/// unless asked for the fit on the 2x2 reduction (2) or the default's choice
/// (0); fails the test on error.
Light run_volume(const VolumeImages& img, int radius, int nthreads = 2,
                 Variant variant = Variant::Default, int select = 0, int scale = 1,
                 bool one_render = false)
{
    const FilterPlugin& plugin = volume_plugin(variant);
    std::string error;
    std::vector<double> params;
    REQUIRE(plugin.resolve_params({{"radius", std::to_string(radius)},
                                   {"select", std::to_string(select)},
                                   {"scale", std::to_string(scale)}},
                                  params, error));
    Light out;
    const LayerImages layers =
        one_render ? one_render_layers_of(img, out) : layers_of(img, out);
    const bool ok = plugin.run(img.width, img.height, layers, params, nthreads, error);
    INFO(error);
    REQUIRE(ok);
    return out;
}

// --- The naive reference --------------------------------------------------------

/// A fit's coefficients: the intercept, then the slopes on the two guides.
using Coefficients = std::array<double, 3>;

/// A fit at one pixel-channel: its coefficients, and the weighted mean and
/// mean square of each guide's regressor g(q) - g(p) over its window.
struct NaiveFit {
    Coefficients beta;
    std::array<double, 2> mean, square;
};

/// The solution of the 3x3 system a beta = rhs after the ridge
/// solve_row adds to the slopes' diagonal, by Cramer's rule.
Coefficients ridge_solution(const double given[3][3], const double rhs[3])
{
    double a[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            a[i][j] = given[i][j];
    for (int i = 1; i < 3; ++i)
        a[i][i] += kRidge * (1e-8 * a[0][0] + a[i][i]) + 1e-12;
    auto det = [](const double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    Coefficients beta;
    for (int k = 0; k < 3; ++k) {
        double replaced[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                replaced[i][j] = j == k ? rhs[i] : a[i][j];
        beta[size_t(k)] = det(replaced) / det(a);
    }
    return beta;
}

/// One buffer's fit at every pixel (interleaved RGB): weights from NL-means
/// on `source` (for a half the other half, of variance 2 * full_variance; for
/// one render the render itself, of variance_scale 1), a weighted
/// least-squares fit of `target` on the two guides centred at p; with its
/// leverage, (A^-1)_00 after the ridge, in `leverage` if not null.
std::vector<NaiveFit> naive_half(const VolumeImages& img,
                                 const std::vector<float>& target,
                                 const std::vector<float>& source,
                                 const std::vector<float>& full_variance, int radius,
                                 double variance_scale         = 2.0,
                                 std::vector<double>* leverage = nullptr, double k = kK)
{
    const int w = img.width, h = img.height, f = kPatchRadius;
    auto u = [&](int x, int y, int c) { return double(source[img.at(x, y, c)]); };
    auto v = [&](int x, int y, int c) {
        return variance_scale * full_variance[img.at(x, y, c)];
    };
    // Distance between pixels p' and q', the mean of the three channels' terms.
    auto pixel_distance = [&](int px, int py, int qx, int qy) {
        double d = 0;
        for (int c = 0; c < 3; ++c) {
            const double vp = v(px, py, c), vq = v(qx, qy, c);
            const double du = u(px, py, c) - u(qx, qy, c);
            d += (du * du - (vp + std::min(vp, vq))) / (1e-10 + k * k * (vp + vq));
        }
        return d / 3;
    };
    // The patch distance: patch positions p' inside the image, q' = p' + d
    // clamped to it.
    auto patch_distance = [&](int px, int py, int dx, int dy) {
        double sum = 0;
        int count  = 0;
        for (int oy = -f; oy <= f; ++oy)
            for (int ox = -f; ox <= f; ++ox) {
                const int x = px + ox, y = py + oy;
                if (x < 0 || y < 0 || x >= w || y >= h) continue;
                sum += pixel_distance(x, y, std::clamp(x + dx, 0, w - 1),
                                      std::clamp(y + dy, 0, h - 1));
                ++count;
            }
        return sum / count;
    };
    std::vector<NaiveFit> out(img.size());
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
            for (int c = 0; c < 3; ++c) {
                double a[3][3] = {}, rhs[3] = {};
                for (int dy = -radius; dy <= radius; ++dy)
                    for (int dx = -radius; dx <= radius; ++dx) {
                        const int qx = px + dx, qy = py + dy;
                        if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
                        const double weight =
                            std::exp(-std::max(0.0, patch_distance(px, py, dx, dy)));
                        const size_t p = img.at(px, py, c), q = img.at(qx, qy, c);
                        const double x[3] = {
                            1.0, double(img.guide_direct[q]) - img.guide_direct[p],
                            double(img.guide_indirect[q]) - img.guide_indirect[p]};
                        for (int i = 0; i < 3; ++i) {
                            for (int j = 0; j < 3; ++j)
                                a[i][j] += weight * x[i] * x[j];
                            rhs[i] += weight * x[i] * target[q];
                        }
                    }
                NaiveFit& fit = out[img.at(px, py, c)];
                for (int j = 0; j < 2; ++j) {
                    fit.mean[size_t(j)]   = a[0][j + 1] / a[0][0];
                    fit.square[size_t(j)] = a[j + 1][j + 1] / a[0][0];
                }
                fit.beta = ridge_solution(a, rhs);
                if (leverage) { // the intercept for a unit y at p alone
                    const double unit[3] = {1, 0, 0};
                    leverage->resize(img.size());
                    (*leverage)[img.at(px, py, c)] = ridge_solution(a, unit)[0];
                }
            }
    return out;
}

/// The mean of both halves' estimates, each weighted by the other half.
std::vector<double> naive_light(const VolumeImages& img, const std::vector<float>& a,
                                const std::vector<float>& b,
                                const std::vector<float>& variance, int radius)
{
    const std::vector<NaiveFit> from_a = naive_half(img, a, b, variance, radius);
    const std::vector<NaiveFit> from_b = naive_half(img, b, a, variance, radius);
    std::vector<double> out(img.size());
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = 0.5 * (from_a[i].beta[0] + from_b[i].beta[0]);
    return out;
}

/// The 2x2 means of an interleaved RGB image, those of an odd last column or
/// row over the pixels there are; of variances of means, the variance of
/// their mean (the sum over n^2).
std::vector<float> naive_reduce(const std::vector<float>& in, int w, int h,
                                bool of_variance)
{
    const int rw = (w + 1) / 2, rh = (h + 1) / 2;
    std::vector<float> out(size_t(rw) * rh * 3);
    for (int y = 0; y < rh; ++y)
        for (int x = 0; x < rw; ++x)
            for (int c = 0; c < 3; ++c) {
                double sum = 0;
                int n      = 0;
                for (int yy = 2 * y; yy < std::min(h, 2 * y + 2); ++yy)
                    for (int xx = 2 * x; xx < std::min(w, 2 * x + 2); ++xx, ++n)
                        sum += in[3 * (size_t(yy) * w + xx) + c];
                out[3 * (size_t(y) * rw + x) + c] =
                    float(sum / (of_variance ? double(n) * n : double(n)));
            }
    return out;
}

/// The light at scale=2, select=0: naive_half's fits of both halves on the
/// layers reduced 2x2, with the window radius / 2. Each half's estimate at a
/// pixel is the mean of the predictions of its fits at the four reduced
/// pixels P nearest the pixel's centre, b0 + sum_j b_j (g_j - g_j(P)) with
/// the pixel's own guides g, weighted by the bilinear weights over 1 + M^2,
/// M^2 = sum_j (d_j - mean_j)^2 / spread_j, d_j = g_j - g_j(P),
/// spread_j = variance_j + 1e-4 (g_j(P)^2 + square_j) + 1e-12; the light is
/// the mean of the halves'. A pixel centre lies at (x + 1/2) / 2 - 1/2
/// reduced pixels, clamped to the reduced image.
std::vector<double> naive_reduced_light(const VolumeImages& img,
                                        const std::vector<float>& a,
                                        const std::vector<float>& b,
                                        const std::vector<float>& variance, int radius)
{
    const int w = img.width, h = img.height;
    VolumeImages reduced((w + 1) / 2, (h + 1) / 2);
    reduced.guide_direct                  = naive_reduce(img.guide_direct, w, h, false);
    reduced.guide_indirect                = naive_reduce(img.guide_indirect, w, h, false);
    const std::vector<float> ra           = naive_reduce(a, w, h, false),
                             rb           = naive_reduce(b, w, h, false),
                             rv           = naive_reduce(variance, w, h, true);
    const int r                           = std::max(1, radius / 2);
    const std::vector<NaiveFit> halves[2] = {naive_half(reduced, ra, rb, rv, r),
                                             naive_half(reduced, rb, ra, rv, r)};
    auto taps                             = [](int x, int size) {
        const double position = std::clamp((x + 0.5) / 2 - 0.5, 0.0, double(size - 1));
        const int i0          = int(std::floor(position));
        const double t        = position - i0;
        return std::array<std::pair<int, double>, 2>{
            {{i0, 1 - t}, {std::min(i0 + 1, size - 1), t}}};
    };
    // One half's estimate of channel c at pixel (x, y), its index i.
    auto estimate = [&](const std::vector<NaiveFit>& fits, int x, int y, int c,
                        size_t i) {
        const double here[2] = {img.guide_direct[i], img.guide_indirect[i]};
        double sum = 0, total = 0;
        for (const auto& [ry, wy] : taps(y, reduced.height))
            for (const auto& [rx, wx] : taps(x, reduced.width)) {
                const size_t p     = reduced.at(rx, ry, c);
                const NaiveFit& f  = fits[p];
                const double gp[2] = {reduced.guide_direct[p], reduced.guide_indirect[p]};
                double prediction = f.beta[0], m2 = 0;
                for (size_t j = 0; j < 2; ++j) {
                    const double d = here[j] - gp[j];
                    const double spread =
                        std::max(0.0, f.square[j] - f.mean[j] * f.mean[j]) +
                        1e-4 * (gp[j] * gp[j] + f.square[j]) + 1e-12;
                    prediction += f.beta[j + 1] * d;
                    m2 += (d - f.mean[j]) * (d - f.mean[j]) / spread;
                }
                const double weight = wy * wx / (1 + m2);
                sum += weight * prediction;
                total += weight;
            }
        return sum / total;
    };
    std::vector<double> out(img.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i = img.at(x, y, c);
                out[i]         = 0.5 * (estimate(halves[0], x, y, c, i) +
                                estimate(halves[1], x, y, c, i));
            }
    return out;
}

// --- Test images ------------------------------------------------------------------

/// A smooth positive light with a step, half buffers of it plus Gaussian noise
/// of a random per-pixel variance, and guides close to (not equal to) it, so
/// that the weights spread over (0, 1] and the slopes are neither 0 nor exact.
void random_light(VolumeImages& img, std::mt19937& rng, double level,
                  std::vector<float>& a, std::vector<float>& b,
                  std::vector<float>& variance, std::vector<float>& guide)
{
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const double truth =
                    level * (1.5 + 0.5 * std::sin(0.4 * x + c) * std::cos(0.3 * y - c)) +
                    (x > img.width / 2 ? 0.4 * level : 0.0);
                const size_t i = img.at(x, y, c);
                variance[i]    = float(level * level * (0.005 + 0.05 * uniform(rng)));
                const double half_sigma = std::sqrt(2.0 * variance[i]);
                a[i]     = float(std::max(0.01, truth + half_sigma * normal(rng)));
                b[i]     = float(std::max(0.01, truth + half_sigma * normal(rng)));
                guide[i] = float(truth + 0.2 * level * uniform(rng));
            }
}

VolumeImages random_images(int w, int h, unsigned seed)
{
    std::mt19937 rng(seed);
    VolumeImages img(w, h);
    random_light(img, rng, 1.0, img.direct_a, img.direct_b, img.direct_variance,
                 img.guide_direct);
    random_light(img, rng, 0.3, img.indirect_a, img.indirect_b, img.indirect_variance,
                 img.guide_indirect);
    return img;
}

struct Case {
    int width, height, radius;
    int zero_variance_columns; // of the direct light, from the left
};

// 23x17: clipped windows and patches on every side. Radius 1: the smallest
// window. Radius 8 (the default): a 17x17 window, as tall as the image.
// 6x17 with radius 5: an image narrower than the 11x11 window and the 7x7
// patch. 23x4 with radius 2: fewer rows than a band of the plugin. 9x41:
// taller than a tile (32 rows), so that tile edges fall inside it. 140x9:
// wider than a tile (128 columns).
// Zero variance, as where every sample of a pixel agreed (the environment
// seen straight through thin medium): two such pixels that differ are
// infinitely far apart, per-pixel distances of ~1e9 next to ones of ~1,
// which a running sum of the distances along a row would not survive.
const Case kCases[] = {{23, 17, 1, 0}, {23, 17, 3, 0}, {23, 17, 8, 0}, {6, 17, 5, 0},
                       {23, 4, 2, 0},  {9, 41, 4, 0},  {23, 17, 3, 4}, {140, 9, 3, 0}};

/// random_images of the case's size, with its columns of zero variance.
VolumeImages case_images(const Case& c, unsigned seed)
{
    VolumeImages img = random_images(c.width, c.height, seed);
    for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.zero_variance_columns; ++x)
            for (int ch = 0; ch < 3; ++ch)
                img.direct_variance[img.at(x, y, ch)] = 0.0f;
    return img;
}

// The plugin sums the normal equations in float over at most 391 window
// terms (the whole 23x17 image), computes the patch distances in float and
// the weights with an exp2 polynomial of relative error 2.7e-6
// (plugins/common/window_filter.h); the solve itself is in double. The sums
// that make the intercept (sum w, sum w y, sum w x_j^2) are of positive
// terms, so their relative error is below n 2^-24 = 2.3e-5 for n = 391, and
// a typical one about sqrt(n) 2^-24 = 1.2e-6. The intercept is a weighted
// mean corrected by the slopes, of a condition of a few on these images, so
// 1e-4 of the value is four times the worst case of the sums and about 15
// times the largest difference measured (6e-6, every build). It is tight
// enough to see the ridge: the reference without it is 2.4e-3 to 8.9e-3
// off. 1e-6 absolute covers values near 0.
constexpr double kRelTolerance = 1e-4;
constexpr double kAbsTolerance = 1e-6;

/// Checks every value of `got` against `want` and returns the largest
/// difference relative to the tolerance (1 = at the tolerance).
double check_close(const std::vector<float>& got, const std::vector<double>& want)
{
    REQUIRE(got.size() == want.size());
    double worst = 0, worst_abs = 0;
    size_t worst_i = 0;
    for (size_t i = 0; i < got.size(); ++i) {
        const double diff  = std::abs(got[i] - want[i]);
        const double ratio = diff / (kAbsTolerance + kRelTolerance * std::abs(want[i]));
        if (ratio > worst) worst = ratio, worst_abs = diff, worst_i = i;
    }
    INFO("worst value " << worst_i << ": got " << got[worst_i] << ", want "
                        << want[worst_i] << ", difference " << worst_abs << " = " << worst
                        << " tolerances");
    CHECK(worst <= 1.0);
    return worst;
}

} // namespace

TEST_CASE("the volume filter matches a naive implementation on small random images",
          "[volume]")
{
    unsigned seed = 10;
    for (const Case& c : kCases) {
        const VolumeImages img = case_images(c, seed++);
        const std::vector<double> direct =
            naive_light(img, img.direct_a, img.direct_b, img.direct_variance, c.radius);
        const std::vector<double> indirect = naive_light(
            img, img.indirect_a, img.indirect_b, img.indirect_variance, c.radius);
        for (Variant variant :
             {Variant::Default, Variant::CappedV3, Variant::ForcedBaseline}) {
            INFO(c.width << "x" << c.height << ", radius " << c.radius << ", "
                         << c.zero_variance_columns << " columns of zero variance, "
                         << variant_name(variant));
            const Light got = run_volume(img, c.radius, 2, variant);
            {
                INFO("direct");
                check_close(got.direct, direct);
            }
            {
                INFO("indirect");
                check_close(got.indirect, indirect);
            }
        }
    }
}

TEST_CASE("the volume filter's fit at half resolution matches a naive implementation",
          "[volume]")
{
    // 23x17 and 9x41: odd sizes, whose last reduced column and row average
    // fewer pixels, and a reduced image narrower than the patch (9x41 is 5
    // wide). 24x16 with radius 8: a reduced window (9x9) taller than the
    // reduced image (12x8). 300x6: a reduced image (150 wide) wider than a
    // tile, and long enough for whole vectors of pixel pairs. 1x9 and 2x9: one
    // reduced pixel wide, with one full-resolution pixel and with two.
    const Case cases[] = {{23, 17, 2, 0}, {23, 17, 6, 0}, {24, 16, 8, 0}, {9, 41, 4, 0},
                          {300, 6, 4, 0}, {23, 17, 6, 3}, {1, 9, 2, 0},   {2, 9, 2, 0}};
    unsigned seed      = 110;
    for (const Case& c : cases) {
        const VolumeImages img           = case_images(c, seed++);
        const std::vector<double> direct = naive_reduced_light(
            img, img.direct_a, img.direct_b, img.direct_variance, c.radius);
        const std::vector<double> indirect = naive_reduced_light(
            img, img.indirect_a, img.indirect_b, img.indirect_variance, c.radius);
        for (Variant variant : {Variant::Default, Variant::ForcedBaseline}) {
            INFO(c.width << "x" << c.height << ", radius " << c.radius << ", "
                         << c.zero_variance_columns << " columns of zero variance, "
                         << variant_name(variant));
            const Light got = run_volume(img, c.radius, 2, variant, 0, 2);
            {
                INFO("direct");
                check_close(got.direct, direct);
            }
            {
                INFO("indirect");
                check_close(got.indirect, indirect);
            }
        }
    }
}

TEST_CASE("the default scale fits on the reduction from 256 pixels each way", "[volume]")
{
    const VolumeImages square = random_images(256, 256, 120);
    const Light automatic     = run_volume(square, 10, 2, Variant::Default, 1, 0);
    const Light reduced       = run_volume(square, 10, 2, Variant::Default, 1, 2);
    CHECK(automatic.direct == reduced.direct);
    CHECK(automatic.indirect == reduced.indirect);
    const VolumeImages short_one = random_images(300, 255, 121);
    const Light small_automatic  = run_volume(short_one, 10, 2, Variant::Default, 1, 0);
    const Light full             = run_volume(short_one, 10, 2, Variant::Default, 1, 1);
    CHECK(small_automatic.direct == full.direct);
    CHECK(small_automatic.indirect == full.indirect);
    CHECK(full.direct != run_volume(short_one, 10, 2, Variant::Default, 1, 2).direct);
}

TEST_CASE("the volume filter returns a constant image unchanged", "[volume]")
{
    // Both halves equal and constant: every colour difference is 0, so every
    // distance is <= 0 and every weight 1, and a constant y fits with zero
    // slopes whatever the guides and the ridge. Variances are random, a
    // quarter of them 0; guides are random.
    std::mt19937 rng(20);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    VolumeImages img(29, 21);
    const float direct[3] = {2.5f, 0.75f, 1.125f}, indirect[3] = {0.3f, 0.05f, 4.0f};
    for (size_t i = 0; i < img.size(); ++i) {
        img.direct_a[i] = img.direct_b[i] = direct[i % 3];
        img.indirect_a[i] = img.indirect_b[i] = indirect[i % 3];
        img.direct_variance[i]   = uniform(rng) < 0.25f ? 0.0f : uniform(rng);
        img.indirect_variance[i] = uniform(rng) < 0.25f ? 0.0f : 0.1f * uniform(rng);
        img.guide_direct[i]      = 3.0f * uniform(rng);
        img.guide_indirect[i]    = uniform(rng);
    }
    const int radius = GENERATE(1, 4, 8);
    const int scale  = GENERATE(1, 2);
    const int select = GENERATE(0, 1);
    INFO("radius " << radius << ", scale " << scale << ", select " << select);
    const Light out = run_volume(img, radius, 2, Variant::Default, select, scale);
    // In exact arithmetic the output is the constant. In float, sum w y over
    // n = (2r+1)^2 equal terms is off by up to (n - 1) 2^-24 of itself, 1.7e-5
    // for r = 8, and the slopes' sums (sum w x_j y against y sum w x_j), which
    // cancel only up to rounding, add about as much again: 4e-5 of the value.
    // Measured: 1.6e-6, 6.7e-6 and 1.6e-5 for r = 1, 4, 8, growing with n.
    double worst = 0;
    for (size_t i = 0; i < img.size(); ++i) {
        const double want_direct = direct[i % 3], want_indirect = indirect[i % 3];
        worst = std::max({worst, std::abs(out.direct[i] - want_direct) / want_direct,
                          std::abs(out.indirect[i] - want_indirect) / want_indirect});
    }
    INFO("largest relative difference " << worst);
    CHECK(worst <= 4e-5);
}

namespace {

/// Mean squared difference from `truth` over the pixels at least `margin`
/// from every border.
double interior_mse(const std::vector<float>& values, int w, int h, int margin,
                    double truth)
{
    double sum = 0;
    size_t n   = 0;
    for (int y = margin; y < h - margin; ++y)
        for (int x = margin; x < w - margin; ++x)
            for (int c = 0; c < 3; ++c, ++n) {
                const double d = values[3 * (size_t(y) * w + x) + c] - truth;
                sum += d * d;
            }
    return sum / double(n);
}

} // namespace

TEST_CASE("pure noise of known variance on a flat image falls in variance by at least "
          "the factor the window predicts",
          "[volume]")
{
    // A flat truth; each half is it plus independent Gaussian noise of
    // sigma_half. The *_variance layers hold the variance of the FULL mean,
    // sigma_half^2 / 2, which the plugin doubles for a half. Constant guides
    // make every regressor g(q) - g(p) zero, so the fit is a weighted mean.
    //
    // The bound. For q != p, du = u(p') - u(q') ~ N(0, 2 v_half), so each
    // distance term du^2 / (2 v_half) - 1 has mean 0 and variance 2, and the
    // patch distance, a mean of 3 x 49 such terms, has a standard deviation
    // of about 0.12 (more for small offsets, whose patches overlap, still
    // < 0.3). A half's estimate is a mean of the N = (2r+1)^2 values of its
    // window, weighted independently of them (the weights come from the
    // other half), so its variance is v_half sum w^2 / (sum w)^2 =
    // v_half (1 + cv^2) / N, cv the weights' coefficient of variation, < 0.3
    // here. The two halves' errors are uncorrelated: flipping the sign of
    // A's noise flips A's estimate but leaves the weights A gives B, which
    // see only squared differences, unchanged. So the output's variance is
    // (1 + cv^2) v_half / (2N) = (1 + cv^2) / N times the full mean's:
    //   a reduction by N / (1 + cv^2), between 265 and 289 for r = 8.
    // Measured over the 112^2 interior of eight noise images: 233 to 314,
    // mean 282 (the output is correlated over ~17 pixels, so one image's
    // measured variance is ~9% uncertain). We assert >= N / 2, more than 5
    // of those uncertainties below the prediction and still far above the
    // factor 39 of the worst case of weights anywhere in [e^-1, 1]; and
    // <= 1.5 N, since no weighting of N values beats their plain mean: more
    // would mean the filter averages beyond its window, or not the noise.
    //
    // At scale=2 a reduced pixel is the mean of 4 and its variance a quarter,
    // so the window of radius r/2 = 4 averages N = 4 x 9^2 = 324 pixels'
    // worth, by the same argument; the output then interpolates between
    // neighbouring reduced pixels' estimates, whose windows share most of
    // their pixels, which lowers the variance only a little further.
    const int scale = GENERATE(1, 2);
    const int w = 128, h = 128, radius = 8;
    const int N = scale * scale * (2 * (radius / scale) + 1) * (2 * (radius / scale) + 1);
    INFO("scale " << scale);
    const double direct_truth = 2.0, direct_sigma = 0.4; // of a half
    const double indirect_truth = 0.5, indirect_sigma = 0.2;
    std::mt19937 rng(30);
    std::normal_distribution<double> normal(0.0, 1.0);
    VolumeImages img(w, h);
    for (size_t i = 0; i < img.size(); ++i) {
        img.direct_a[i]          = float(direct_truth + direct_sigma * normal(rng));
        img.direct_b[i]          = float(direct_truth + direct_sigma * normal(rng));
        img.direct_variance[i]   = float(direct_sigma * direct_sigma / 2);
        img.indirect_a[i]        = float(indirect_truth + indirect_sigma * normal(rng));
        img.indirect_b[i]        = float(indirect_truth + indirect_sigma * normal(rng));
        img.indirect_variance[i] = float(indirect_sigma * indirect_sigma / 2);
        img.guide_direct[i]      = 1.0f;
        img.guide_indirect[i]    = 0.25f;
    }
    const Light out = run_volume(img, radius, 2, Variant::Default, 0, scale);

    struct Layer {
        const char* name;
        const std::vector<float>&a, &b, &filtered;
        double truth, sigma;
    };
    for (const Layer& l : {Layer{"direct", img.direct_a, img.direct_b, out.direct,
                                 direct_truth, direct_sigma},
                           Layer{"indirect", img.indirect_a, img.indirect_b, out.indirect,
                                 indirect_truth, indirect_sigma}}) {
        std::vector<float> full(img.size());
        for (size_t i = 0; i < full.size(); ++i)
            full[i] = 0.5f * (l.a[i] + l.b[i]);
        const double input  = interior_mse(full, w, h, radius, l.truth);
        const double output = interior_mse(l.filtered, w, h, radius, l.truth);
        const double factor = input / output;
        INFO(l.name << ": full-mean variance " << input << " (expected "
                    << l.sigma * l.sigma / 2 << "), filtered " << output << ", reduction "
                    << factor << " (window N = " << N << ")");
        // The test's own noise first: 3 x 112^2 samples, error < 2%.
        CHECK(input == Approx(l.sigma * l.sigma / 2).epsilon(0.05));
        CHECK(factor >= N / 2.0);
        CHECK(factor <= 1.5 * N);
    }
}

namespace {

/// Value `left` in the columns x < edge, `right` from it on.
float step(int x, int edge, float left, float right)
{
    return x < edge ? left : right;
}

/// Mean of `values` (channel c) over the (2r+1)^2 window around (x, y),
/// which must lie inside the image.
double box_mean(const std::vector<float>& values, int w, int x, int y, int c, int r)
{
    double sum = 0;
    for (int qy = y - r; qy <= y + r; ++qy)
        for (int qx = x - r; qx <= x + r; ++qx)
            sum += values[3 * (size_t(qy) * w + qx) + c];
    return sum / ((2 * r + 1) * (2 * r + 1));
}

} // namespace

TEST_CASE("an edge in the guides survives", "[volume]")
{
    // The direct light steps from 1 to 5 at column 16, the indirect from 0.5
    // to 3 at column 32; each guide is its light's truth. The edges are more
    // than a window apart, so near either edge the other guide is flat and
    // the two guides are never collinear in one window.
    //
    // The bound. Near an edge the fit is of two groups of pixels, x = 0 on
    // p's side and x = the step on the other, and the line through two
    // groups passes through each group's weighted mean: the intercept is the
    // weighted mean of p's side, unbiased (but for the ridge's 1e-3 shrinkage
    // of the slope, < 0.005 here). That side includes at least the
    // 2r+1 pixels of p's own column, whose patches straddle the edge just as
    // p's does, so their weights stay in [e^-1, 1] as for pure noise (see the
    // noise test); with any other weights in [0, 1] a half's estimate then
    // has a standard deviation of at most 1.2 sigma_half / sqrt(2r+1), and
    // so does the mean of both halves. Every checked pixel must be within 5
    // of those. A box blur of the same window would be off by step * r /
    // (2r+1), about half the step, far beyond that.
    //
    // At scale=2 the edges (at even columns) fall between reduced pixels, and
    // p's side of a reduced window has 2 (r/2) + 1 = 7 reduced pixels of 4
    // each in p's column pair, more than the 13 above. A pixel next to the
    // edge takes its model from reduced pixels on both sides; each one's line
    // passes through both groups' means, so at p's own guide value it gives
    // p's side's mean as well.
    const int scale = GENERATE(1, 2);
    INFO("scale " << scale);
    const int w = 48, h = 26, radius = 6, direct_edge = 16, indirect_edge = 32;
    const double direct_sigma = 0.5, indirect_sigma = 0.3; // of a half
    std::mt19937 rng(40);
    std::normal_distribution<double> normal(0.0, 1.0);
    VolumeImages img(w, h);
    std::vector<float> direct_truth(img.size()), indirect_truth(img.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i        = img.at(x, y, c);
                direct_truth[i]       = step(x, direct_edge, 1.0f, 5.0f);
                indirect_truth[i]     = step(x, indirect_edge, 0.5f, 3.0f);
                img.guide_direct[i]   = direct_truth[i];
                img.guide_indirect[i] = indirect_truth[i];
                img.direct_a[i] = float(direct_truth[i] + direct_sigma * normal(rng));
                img.direct_b[i] = float(direct_truth[i] + direct_sigma * normal(rng));
                img.direct_variance[i] = float(direct_sigma * direct_sigma / 2);
                img.indirect_a[i] =
                    float(indirect_truth[i] + indirect_sigma * normal(rng));
                img.indirect_b[i] =
                    float(indirect_truth[i] + indirect_sigma * normal(rng));
                img.indirect_variance[i] = float(indirect_sigma * indirect_sigma / 2);
            }
    const Light out = run_volume(img, radius, 2, Variant::Default, 0, scale);

    struct Layer {
        const char* name;
        const std::vector<float>&a, &b, &filtered, &truth;
        int edge;
        double sigma;
    };
    for (const Layer& l : {Layer{"direct", img.direct_a, img.direct_b, out.direct,
                                 direct_truth, direct_edge, direct_sigma},
                           Layer{"indirect", img.indirect_a, img.indirect_b, out.indirect,
                                 indirect_truth, indirect_edge, indirect_sigma}}) {
        std::vector<float> full(img.size());
        for (size_t i = 0; i < full.size(); ++i)
            full[i] = 0.5f * (l.a[i] + l.b[i]);
        const double tolerance = 5 * 1.2 * l.sigma / std::sqrt(2.0 * radius + 1);
        double worst = 0, best_blur = 1e30;
        for (int y = radius; y < h - radius; ++y)
            for (int x : {l.edge - 1, l.edge})
                for (int c = 0; c < 3; ++c) {
                    const size_t i = img.at(x, y, c);
                    worst = std::max(worst, std::abs(double(l.filtered[i]) - l.truth[i]));
                    best_blur =
                        std::min(best_blur, std::abs(box_mean(full, w, x, y, c, radius) -
                                                     l.truth[i]));
                }
        INFO(l.name << ": largest error next to the edge " << worst << ", tolerance "
                    << tolerance << ", smallest box-blur error there " << best_blur);
        CHECK(worst <= tolerance);
        CHECK(best_blur > tolerance); // so the check above can fail
    }
}

TEST_CASE("the volume filter refuses a light with neither its layer nor its halves, "
          "naming both",
          "[volume]")
{
    const VolumeImages img     = random_images(12, 10, 50);
    const FilterPlugin& plugin = volume_plugin();
    std::string error;
    std::vector<double> params;
    REQUIRE(plugin.resolve_params({}, params, error));
    Light out;
    LayerImages layers = layers_of(img, out);
    layers.inputs.erase("direct_a");
    CHECK_FALSE(plugin.run(img.width, img.height, layers, params, 1, error));
    INFO(error);
    CHECK_THAT(error, Catch::Matchers::Contains("no direct light") &&
                          Catch::Matchers::Contains("direct_a"));
}

TEST_CASE("the volume filter gives the same result on one thread and on several",
          "[volume]")
{
    // 75 rows are several bands per half and light (3 of 32 rows, or 10 of
    // 8), the last one partial, so several run at once; radius 8 is the
    // default.
    const VolumeImages img = random_images(43, 75, 60);
    const int scale        = GENERATE(1, 2);
    const Light one_thread = run_volume(img, 8, 1, Variant::Default, 1, scale);
    for (int nthreads : {2, 3, 0}) {
        INFO(nthreads << " threads, scale " << scale);
        const Light several = run_volume(img, 8, nthreads, Variant::Default, 1, scale);
        CHECK(several.direct == one_thread.direct);
        CHECK(several.indirect == one_thread.indirect);
    }
}

TEST_CASE("the per-pixel window choice blends the two windows' results", "[volume]")
{
    // select=1 keeps, per pixel, a convex blend of the windows n = 10 and
    // 3n/5 = 6, each exactly what select=0 gives for that radius.
    const VolumeImages img = random_images(40, 36, 70);
    const Light small      = run_volume(img, 6);
    const Light large      = run_volume(img, 10);
    const Light chosen     = run_volume(img, 10, 2, Variant::Default, 1);
    int from_small = 0, from_large = 0;
    for (size_t i = 0; i < chosen.direct.size(); ++i)
        for (const auto& [c, s, l] :
             {std::tuple{chosen.direct[i], small.direct[i], large.direct[i]},
              std::tuple{chosen.indirect[i], small.indirect[i], large.indirect[i]}}) {
            const float slack = 1e-5f * std::max(std::abs(s), std::abs(l));
            REQUIRE(c >= std::min(s, l) - slack);
            REQUIRE(c <= std::max(s, l) + slack);
            from_small += std::abs(c - s) <= slack && std::abs(c - l) > slack;
            from_large += std::abs(c - l) <= slack && std::abs(c - s) > slack;
        }
    // The images are independent noise around a smooth truth (with one step)
    // that the guides follow, where the larger window has the lower error:
    // the error estimate must see that almost everywhere.
    const int values = int(2 * chosen.direct.size());
    CHECK(from_large > values * 9 / 10);
    CHECK(from_small < values / 20);
}

TEST_CASE("nested windows in one pass give each window's own estimate, bit for bit",
          "[volume]")
{
    // At this file's ISA; test_nested_windows_v3 and _v4 run the same check
    // where the vector and scalar updates are fused multiply-adds.
    CHECK(nested_window_mismatches() == 0);
}

TEST_CASE("the volume filter reports progress and stops when the host asks", "[volume]")
{
    const VolumeImages img     = random_images(40, 70, 80);
    const FilterPlugin& plugin = volume_plugin();
    const std::string scale    = GENERATE("1", "2");
    const std::string select   = GENERATE("0", "1");
    INFO("scale " << scale << ", select " << select);
    std::string error;
    std::vector<double> params;
    REQUIRE(plugin.resolve_params({{"scale", scale}, {"select", select}}, params, error));
    Light out;
    const LayerImages layers = layers_of(img, out);
    std::vector<double> seen;
    REQUIRE(plugin.run(img.width, img.height, layers, params, 2, error, [&](double f) {
        seen.push_back(f);
        return false;
    }));
    REQUIRE(!seen.empty());
    CHECK(std::is_sorted(seen.begin(), seen.end()));
    CHECK(seen.back() == Approx(1.0));
    int calls = 0;
    CHECK_FALSE(plugin.run(img.width, img.height, layers, params, 2, error, [&](double) {
        ++calls;
        return true;
    }));
    CHECK_THAT(error, Catch::Matchers::Contains("'volume' was cancelled"));
    CHECK(calls < int(seen.size())); // it stopped early
}

// --- One render, without half buffers --------------------------------------------

TEST_CASE("on one render the volume filter matches a naive implementation weighted by "
          "the render itself",
          "[volume]")
{
    unsigned seed = 210;
    for (const Case& c : kCases) {
        const VolumeImages img = case_images(c, seed++);
        for (Variant variant : {Variant::Default, Variant::ForcedBaseline}) {
            INFO(c.width << "x" << c.height << ", radius " << c.radius << ", "
                         << c.zero_variance_columns << " columns of zero variance, "
                         << variant_name(variant));
            const Light got = run_volume(img, c.radius, 2, variant, 0, 1, true);
            const std::tuple<const char*, const std::vector<float>*,
                             const std::vector<float>*, const std::vector<float>*>
                lights[] = {
                    {"direct", &got.direct, &img.direct_a, &img.direct_variance},
                    {"indirect", &got.indirect, &img.indirect_a, &img.indirect_variance}};
            for (const auto& [name, values, whole, variance] : lights) {
                INFO(name);
                const std::vector<NaiveFit> fits = naive_half(
                    img, *whole, *whole, *variance, c.radius, 1.0, nullptr, kOneRenderK);
                std::vector<double> want(img.size());
                for (size_t i = 0; i < want.size(); ++i)
                    want[i] = fits[i].beta[0];
                check_close(*values, want);
            }
        }
    }
}

TEST_CASE("the normal equations' solver gives the leverage (A^-1)_00 of the ridged "
          "system",
          "[volume]")
{
    // Random positive definite systems of 1 to 4 unknowns against the
    // inverse by Gauss-Jordan elimination in double.
    std::mt19937 rng(220);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    constexpr int kPixels = 37;
    const float ridge     = 1e-3f;
    for (int guides = 0; guides <= 3; ++guides) {
        const int m = guides + 1, nsums = gkf::detail::num_sums(guides);
        std::vector<float> sums(size_t(nsums) * kPixels);
        std::vector<std::array<std::array<double, 4>, 4>> systems(kPixels);
        for (int x = 0; x < kPixels; ++x) {
            // A = the sum of the outer products of 6 random rows with x_0 = 1.
            auto& a = systems[size_t(x)];
            a       = {};
            for (int k = 0; k < 6; ++k) {
                const double row[4] = {1, uniform(rng), uniform(rng), uniform(rng)};
                for (int i = 0; i < m; ++i)
                    for (int j = 0; j < m; ++j)
                        a[size_t(i)][size_t(j)] += row[i] * row[j];
            }
            int e = 0;
            for (int i = 0; i < m; ++i)
                for (int j = i; j < m; ++j)
                    sums[size_t(e++) * kPixels + size_t(x)] =
                        float(a[size_t(i)][size_t(j)]);
            for (int i = 0; i < m; ++i) // any right-hand side
                sums[size_t(e++) * kPixels + size_t(x)] = float(uniform(rng));
            // What solve_row solves: the float sums, with the ridge on the slopes.
            e = 0;
            for (int i = 0; i < m; ++i)
                for (int j = i; j < m; ++j)
                    a[size_t(i)][size_t(j)] = a[size_t(j)][size_t(i)] =
                        sums[size_t(e++) * kPixels + size_t(x)];
            for (int i = 1; i < m; ++i)
                a[size_t(i)][size_t(i)] +=
                    ridge * (1e-8 * a[0][0] + a[size_t(i)][size_t(i)]) + 1e-12;
        }
        std::vector<float> beta_storage(size_t(4) * kPixels), leverage(kPixels);
        float* beta[4];
        for (int i = 0; i < 4; ++i)
            beta[i] = &beta_storage[size_t(i) * kPixels];
        gkf::detail::solve_row(sums.data(), kPixels, kPixels, guides, ridge, beta,
                               leverage.data());
        for (int x = 0; x < kPixels; ++x) {
            // Gauss-Jordan with partial pivoting on [A | e_0]: the first
            // column of A^-1.
            double aug[4][5] = {};
            for (int i = 0; i < m; ++i) {
                for (int j = 0; j < m; ++j)
                    aug[i][j] = systems[size_t(x)][size_t(i)][size_t(j)];
                aug[i][m] = i == 0 ? 1 : 0;
            }
            for (int col = 0; col < m; ++col) {
                int pivot = col;
                for (int r = col + 1; r < m; ++r)
                    if (std::abs(aug[r][col]) > std::abs(aug[pivot][col])) pivot = r;
                std::swap(aug[col], aug[pivot]);
                for (int r = 0; r < m; ++r)
                    if (r != col) {
                        const double f = aug[r][col] / aug[col][col];
                        for (int k = 0; k <= m; ++k)
                            aug[r][k] -= f * aug[col][k];
                    }
            }
            INFO(guides << " guides, pixel " << x);
            CHECK(leverage[size_t(x)] == Approx(aug[0][m] / aug[0][0]).epsilon(1e-5));
        }
    }
}

TEST_CASE("on one render the window choice blends the two windows by the risk estimate",
          "[volume]")
{
    // As with halves: a convex blend of the windows n = 10 and 6, each what
    // select=0 gives, mostly the larger one where the guides follow a
    // smooth truth under independent noise (the squared error against the
    // truth, summed over the direct light: 10.3 against 13.9).
    const VolumeImages img = as_one_render(random_images(40, 36, 230));
    const Light small      = run_volume(img, 6, 2, Variant::Default, 0, 1, true);
    const Light large      = run_volume(img, 10, 2, Variant::Default, 0, 1, true);
    const Light chosen     = run_volume(img, 10, 2, Variant::Default, 1, 1, true);
    int from_large         = 0;
    for (size_t i = 0; i < chosen.direct.size(); ++i)
        for (const auto& [c, s, l] :
             {std::tuple{chosen.direct[i], small.direct[i], large.direct[i]},
              std::tuple{chosen.indirect[i], small.indirect[i], large.indirect[i]}}) {
            const float slack = 1e-5f * std::max(std::abs(s), std::abs(l));
            REQUIRE(c >= std::min(s, l) - slack);
            REQUIRE(c <= std::max(s, l) + slack);
            from_large += std::abs(c - l) <= slack && std::abs(c - s) > slack;
        }
    CHECK(from_large > int(2 * chosen.direct.size()) * 8 / 10);
}

namespace {

/// The noise estimate of noise_estimate.h done naively: per pixel, the
/// unweighted least-squares fit of y on the guides in the clipped 7x7
/// window centred at it (with the filter's ridge), its residual r and its
/// leverage h; the variance, the sum of r^2 over the clipped 3x3 window
/// over the sum of 1 - h there (at least 0.05 a pixel).
std::vector<double> naive_noise_variance(const VolumeImages& img,
                                         const std::vector<float>& y)
{
    const int w = img.width, h = img.height, f = 3, m = 1;
    std::vector<double> r2(img.size()), kept(img.size()), out(img.size());
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
            for (int c = 0; c < 3; ++c) {
                double a[3][3] = {}, rhs[3] = {};
                const size_t p = img.at(px, py, c);
                for (int qy = std::max(0, py - f); qy <= std::min(h - 1, py + f); ++qy)
                    for (int qx = std::max(0, px - f); qx <= std::min(w - 1, px + f);
                         ++qx) {
                        const size_t q    = img.at(qx, qy, c);
                        const double x[3] = {
                            1.0, double(img.guide_direct[q]) - img.guide_direct[p],
                            double(img.guide_indirect[q]) - img.guide_indirect[p]};
                        for (int i = 0; i < 3; ++i) {
                            for (int j = 0; j < 3; ++j)
                                a[i][j] += x[i] * x[j];
                            rhs[i] += x[i] * y[q];
                        }
                    }
                const double unit[3] = {1, 0, 0};
                const double r       = y[p] - ridge_solution(a, rhs)[0];
                r2[p]                = r * r;
                kept[p]              = 1 - ridge_solution(a, unit)[0];
            }
    for (int py = 0; py < h; ++py)
        for (int px = 0; px < w; ++px)
            for (int c = 0; c < 3; ++c) {
                double sum = 0, sum_kept = 0;
                int n = 0;
                for (int qy = std::max(0, py - m); qy <= std::min(h - 1, py + m); ++qy)
                    for (int qx = std::max(0, px - m); qx <= std::min(w - 1, px + m);
                         ++qx, ++n) {
                        sum += r2[img.at(qx, qy, c)];
                        sum_kept += kept[img.at(qx, qy, c)];
                    }
                out[img.at(px, py, c)] = sum / std::max(0.05 * n, sum_kept);
            }
    return out;
}

} // namespace

TEST_CASE("the noise estimate of one render matches a naive implementation", "[volume]")
{
    // 70x50 and 130x9: tiles of 64 meet inside the image; 5x3: windows
    // clipped on every side, and fewer pixels than a window holds.
    for (const auto& [w, h] : {std::pair{70, 50}, std::pair{130, 9}, std::pair{5, 3}}) {
        const VolumeImages img  = random_images(w, h, 240 + unsigned(w));
        const gkf::RGBImage got = gkf::estimate_variance(
            {img.direct_a.data()},
            {{img.guide_direct.data()}, {img.guide_indirect.data()}}, w, h, 2);
        const std::vector<double> want = naive_noise_variance(img, img.direct_a);
        INFO(w << "x" << h);
        // The window sums are in double, the normal equations in float (as
        // the filter's): the residuals of values near 1 keep ~1e-6 of them.
        double worst = 0;
        for (size_t i = 0; i < want.size(); ++i)
            worst = std::max(worst, std::abs(got.pixels[i] - want[i]) /
                                        (1e-6 + 1e-3 * std::abs(want[i])));
        CHECK(worst <= 1.0);
    }
}

TEST_CASE("the noise estimate finds the variance of noise on a light the guides explain",
          "[volume]")
{
    // y = 0.2 + 0.6 g1 + 0.3 g2 plus Gaussian noise whose standard deviation
    // grows from left to right: away from the borders, the mean estimate over
    // each band of 10 columns is the band's true variance to within 5 % (a
    // mean of 9 squares has a relative spread of 0.47; a band's mean, over
    // the squares of about 800 pixels in 3 channels, about 0.03).
    const int w = 120, h = 90;
    VolumeImages img(w, h);
    std::mt19937 rng(250);
    std::normal_distribution<double> normal(0.0, 1.0);
    auto sigma = [&](int x) { return 0.01 + 0.04 * x / double(w); };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i        = img.at(x, y, c);
                const double g1       = 0.5 + 0.4 * std::sin(0.11 * x + 0.07 * y + c);
                const double g2       = 0.3 + 0.2 * std::cos(0.05 * x - 0.13 * y);
                img.guide_direct[i]   = float(g1);
                img.guide_indirect[i] = float(g2);
                img.direct_a[i] =
                    float(0.2 + 0.6 * g1 + 0.3 * g2 + sigma(x) * normal(rng));
            }
    const gkf::RGBImage got = gkf::estimate_variance(
        {img.direct_a.data()}, {{img.guide_direct.data()}, {img.guide_indirect.data()}},
        w, h, 2);
    for (int band = 1; band + 1 < w / 10; ++band) {
        double estimate = 0, truth = 0;
        for (int y = 5; y < h - 5; ++y)
            for (int x = 10 * band; x < 10 * band + 10; ++x)
                for (int c = 0; c < 3; ++c) {
                    estimate += got.pixels[img.at(x, y, c)];
                    truth += sigma(x) * sigma(x);
                }
        INFO("columns " << 10 * band << " to " << 10 * band + 9);
        CHECK(estimate / truth == Approx(1.0).epsilon(0.05));
    }
}

TEST_CASE("without a variance layer the volume filter estimates the noise and filters "
          "it",
          "[volume]")
{
    // One render, no variance: the result is the filter run on the estimated
    // variance, bit for bit, and it is not the render.
    const VolumeImages img     = random_images(48, 40, 260);
    const FilterPlugin& plugin = volume_plugin();
    std::string error;
    std::vector<double> params;
    REQUIRE(plugin.resolve_params({{"select", "0"}, {"scale", "1"}}, params, error));
    Light estimated, given;
    REQUIRE(plugin.run(img.width, img.height, one_render_layers_of(img, estimated, false),
                       params, 2, error));
    VolumeImages with_estimate                                               = img;
    const std::pair<const std::vector<float>*, std::vector<float>*> lights[] = {
        {&img.direct_a, &with_estimate.direct_variance},
        {&img.indirect_a, &with_estimate.indirect_variance}};
    for (const auto& [whole, variance] : lights)
        *variance =
            gkf::estimate_variance(
                {whole->data()}, {{img.guide_direct.data()}, {img.guide_indirect.data()}},
                img.width, img.height, 2)
                .pixels;
    REQUIRE(plugin.run(img.width, img.height, one_render_layers_of(with_estimate, given),
                       params, 2, error));
    CHECK(estimated.direct == given.direct);
    CHECK(estimated.indirect == given.indirect);
    CHECK(estimated.direct != img.direct_a);
}

TEST_CASE("a remainder is filtered on the transmitted guide, and the direct light then "
          "on guide_direct less it",
          "[volume]")
{
    const VolumeImages img = random_images(44, 38, 270);
    // A remainder and its guide: the indirect test light's B half and its
    // guide stand in for them.
    const std::vector<float>&remainder = img.indirect_b,
          &transmitted                 = img.guide_indirect;
    const FilterPlugin& plugin         = volume_plugin();
    std::string error;
    std::vector<double> params;
    REQUIRE(plugin.resolve_params({{"scale", "1"}}, params, error));
    Light with_remainder, without;
    LayerImages layers = one_render_layers_of(img, with_remainder);
    std::vector<float> remainder_out(img.size(), -1.0f);
    layers.inputs["remainder"]         = remainder.data();
    layers.inputs["guide_transmitted"] = transmitted.data();
    layers.outputs["remainder"]        = remainder_out.data();
    REQUIRE(plugin.run(img.width, img.height, layers, params, 2, error));
    // The same direct and indirect light as with guide_direct less the
    // transmitted guide and no remainder, bit for bit.
    VolumeImages scattered = img;
    for (size_t i = 0; i < img.size(); ++i)
        scattered.guide_direct[i] = img.guide_direct[i] - transmitted[i];
    REQUIRE(plugin.run(img.width, img.height, one_render_layers_of(scattered, without),
                       params, 2, error));
    CHECK(with_remainder.direct == without.direct);
    CHECK(with_remainder.indirect == without.indirect);
    // The remainder is filtered: far smoother than it was.
    double rough_in = 0, rough_out = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x + 1 < img.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const size_t i = img.at(x, y, c), j = img.at(x + 1, y, c);
                rough_in += std::pow(remainder[j] - remainder[i], 2);
                rough_out += std::pow(remainder_out[j] - remainder_out[i], 2);
            }
    CHECK(rough_out < 0.5 * rough_in);
    // Not asked for (no output), it is not filtered, and nothing else changes.
    Light no_output, plain;
    LayerImages unasked                 = one_render_layers_of(img, no_output);
    unasked.inputs["remainder"]         = remainder.data();
    unasked.inputs["guide_transmitted"] = transmitted.data();
    REQUIRE(plugin.run(img.width, img.height, unasked, params, 2, error));
    REQUIRE(plugin.run(img.width, img.height, one_render_layers_of(img, plain), params, 2,
                       error));
    CHECK(no_output.direct == plain.direct);
}
