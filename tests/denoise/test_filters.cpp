// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The four filters against naive references written straight from their
// formulas (double precision, scalar loops, no tables), and against the
// closed-form cases the paper's equations give.
#include <algorithm>
#include <cstring>
#include <functional>

#include "common/pixel_region.h"
#include "filter_test_support.h"

using namespace gk;
using namespace gk::test;

namespace {

// --- Naive references -------------------------------------------------------

double lab_distance2(const float* p, const float* q)
{
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c)
        d2 += (double(p[c]) - q[c]) * (double(p[c]) - q[c]);
    return d2;
}

double gaussian(double d2, double sigma)
{
    return std::exp(-d2 / (2.0 * sigma * sigma));
}

/// Weight of neighbour (qx, qy) for the pixel (px, py).
using PairWeight = std::function<double(int px, int py, int qx, int qy)>;

/// out(p) = sum w(p,q) Lab(q) / sum w(p,q), q over the window clipped to the image.
std::vector<float> naive_window_filter(const LabImage& img, int radius,
                                       const PairWeight& w)
{
    std::vector<float> out(img.lab.size());
    for (int py = 0; py < img.height; ++py)
        for (int px = 0; px < img.width; ++px) {
            double sum[3] = {0, 0, 0}, norm = 0;
            for (int qy = std::max(0, py - radius);
                 qy <= std::min(img.height - 1, py + radius); ++qy)
                for (int qx = std::max(0, px - radius);
                     qx <= std::min(img.width - 1, px + radius); ++qx) {
                    const double weight = w(px, py, qx, qy);
                    norm += weight;
                    for (int c = 0; c < 3; ++c)
                        sum[c] += weight * img.at(qx, qy)[c];
                }
            for (int c = 0; c < 3; ++c)
                out[3 * (size_t(py) * img.width + px) + c] = float(sum[c] / norm);
        }
    return out;
}

double spatial2(int px, int py, int qx, int qy)
{
    return double((px - qx) * (px - qx) + (py - qy) * (py - qy));
}

std::vector<float> naive_bilateral(const LabImage& img, int radius, double sigma_d,
                                   double sigma_l)
{
    return naive_window_filter(img, radius, [&](int px, int py, int qx, int qy) {
        return gaussian(spatial2(px, py, qx, qy), sigma_d) *
               gaussian(lab_distance2(img.at(px, py), img.at(qx, qy)), sigma_l);
    });
}

std::vector<float> naive_gaussian_blur(const LabImage& img, int radius, double sigma)
{
    return naive_window_filter(img, radius, [&](int px, int py, int qx, int qy) {
        return gaussian(spatial2(px, py, qx, qy), sigma);
    });
}

bool has_gradient(const float* g)
{
    return g[0] != 0 || g[1] != 0 || g[2] != 0;
}

/// Eq. 1.
double gradient_kernel(const float* gx, const float* gy, double sigma_g)
{
    if (!has_gradient(gx) || !has_gradient(gy)) return 0.0;
    const double cos_theta =
        double(gx[0]) * gy[0] + double(gx[1]) * gy[1] + double(gx[2]) * gy[2];
    return gaussian((1.0 - cos_theta) * (1.0 - cos_theta), sigma_g);
}

/// Eq. 2.
std::vector<float> naive_gradient(const LabImage& img, int radius, double sigma_d,
                                  double sigma_l, double sigma_g)
{
    return naive_window_filter(img, radius, [&](int px, int py, int qx, int qy) {
        const double wD = gaussian(spatial2(px, py, qx, qy), sigma_d);
        const double wL =
            gaussian(lab_distance2(img.at(px, py), img.at(qx, qy)), sigma_l);
        const double wG =
            gradient_kernel(img.gradient_at(px, py), img.gradient_at(qx, qy), sigma_g);
        return wD * (wL + wG);
    });
}

/// The pre-filter as one clipped, renormalised 2D Gaussian reaching ceil(3 sigma).
LabImage naive_prefilter(const LabImage& img, double sigma)
{
    LabImage blurred = img;
    const int reach  = int(std::ceil(3.0 * sigma));
    blurred.lab      = naive_gaussian_blur(img, reach, sigma);
    return blurred;
}

std::vector<float> naive_extbilateral(const LabImage& img, int radius, double sigma_d,
                                      double sigma_l, double sigma_pre)
{
    const LabImage estimate = naive_prefilter(img, sigma_pre);
    return naive_window_filter(img, radius, [&](int px, int py, int qx, int qy) {
        return gaussian(spatial2(px, py, qx, qy), sigma_d) *
               gaussian(lab_distance2(estimate.at(px, py), img.at(qx, qy)), sigma_l);
    });
}

/// ROAD_4: the four smallest distances to the 3x3 neighbours inside the image.
std::vector<double> naive_road(const LabImage& img)
{
    std::vector<double> road(size_t(img.width) * img.height);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            std::vector<double> d;
            for (int ny = y - 1; ny <= y + 1; ++ny)
                for (int nx = x - 1; nx <= x + 1; ++nx)
                    if ((nx != x || ny != y) && nx >= 0 && ny >= 0 && nx < img.width &&
                        ny < img.height)
                        d.push_back(
                            std::sqrt(lab_distance2(img.at(x, y), img.at(nx, ny))));
            std::sort(d.begin(), d.end());
            double sum = 0;
            for (size_t k = 0; k < std::min<size_t>(4, d.size()); ++k)
                sum += d[k];
            road[size_t(y) * img.width + x] = sum;
        }
    return road;
}

struct TrilateralSigmas {
    double s, s2, r, i, j;
};

std::vector<float> naive_trilateral_pass(const LabImage& img, int radius, double sigma_s,
                                         const TrilateralSigmas& sigma)
{
    const std::vector<double> road = naive_road(img);
    auto road_at = [&](int x, int y) { return road[size_t(y) * img.width + x]; };
    return naive_window_filter(img, radius, [&](int px, int py, int qx, int qy) {
        const double wS = gaussian(spatial2(px, py, qx, qy), sigma_s);
        const double wR =
            gaussian(lab_distance2(img.at(px, py), img.at(qx, qy)), sigma.r);
        const double wI   = gaussian(road_at(qx, qy) * road_at(qx, qy), sigma.i);
        const double mean = (road_at(px, py) + road_at(qx, qy)) / 2.0;
        const double J    = 1.0 - gaussian(mean * mean, sigma.j);
        return wS * std::pow(wR, 1.0 - J) * std::pow(wI, J);
    });
}

std::vector<float> naive_trilateral(const LabImage& img, int radius,
                                    const TrilateralSigmas& sigma)
{
    LabImage first = img;
    first.lab      = naive_trilateral_pass(img, radius, sigma.s, sigma);
    return naive_trilateral_pass(first, radius, sigma.s2, sigma);
}

// --- Tolerances ---------------------------------------------------------------

// The plugins' weight_exp2 (plugins/common/window_filter.h) is within a
// relative error of 2.7e-6 of 2^x (its degree-4 polynomial, float rounding
// included), so every weight is off by a factor (1 +- 2.7e-6) at most. A
// weighted mean whose weights are each off by a factor (1 +- e) moves by at
// most 2e times the spread of the values averaged, so with the exponent's
// float rounding and 169-term float sums adding about 1e-5 more, the plugins
// may differ from the double-precision references by
// 2 * (2.7e-6 + 1e-5) * (value spread). The test images span < 130 L*.
constexpr double kWeightRelError = 2.7e-6 + 1e-5;
constexpr double kValueSpread    = 130.0;
constexpr double kMeanTolerance  = 2.0 * kWeightRelError * kValueSpread; // 0.0033

// The trilateral's J (itself from weight_exp2, absolute error <= 2.7e-6)
// scales D = ln wI - ln wR inside the exponent, so a weight is off by up to
// 2.7e-6 * |D| more. |D| is large only for pairs that involve an outlier
// (large ROAD), and there up to ~20 on these images; two passes double it.
// So the worst pixel may be 2 * 20 times further off, while on average over
// the image, where such pairs are rare, the weighted-mean bound holds.
constexpr double kTrilateralTolerance = 2.0 * 20.0 * kMeanTolerance;

void require_close(const std::vector<float>& got, const std::vector<float>& want,
                   double tolerance)
{
    const double worst = max_abs_difference(got, want);
    INFO("largest difference " << worst << ", tolerance " << tolerance);
    CHECK(worst <= tolerance);
}

void require_close_on_average(const std::vector<float>& got,
                              const std::vector<float>& want, double tolerance)
{
    REQUIRE(got.size() == want.size());
    double sum = 0.0;
    for (size_t i = 0; i < got.size(); ++i)
        sum += std::abs(double(got[i]) - double(want[i]));
    const double mean = sum / double(got.size());
    INFO("mean difference " << mean << ", tolerance " << tolerance);
    CHECK(mean <= tolerance);
}

struct Case {
    int width, height, radius;
};

// Small images keep the naive references fast; 24x20 with radius 3 has
// clipped windows on every side and an interior, 24x20 with radius 6 is the
// paper's 13x13 window with the vector path's masked blocks at both ends.
// 27x19 with radius 4 ends each row in a block of 3 pixels, whose other 5
// lanes fall on the next row: they must neither count nor disturb it (the
// symmetric filters add their zero-weighted pairs there).
// 140x12: a wide row, several blocks of each kind per row, a 4-pixel tail.
const Case kCases[] = {{24, 20, 3}, {24, 20, 6}, {27, 19, 4}, {140, 12, 3}};

/// Runs check(image, radius, variant) on every case, for every plugin build.
template <class Check>
void for_each_case(unsigned seed, const Check& check)
{
    for (Variant variant : {Variant::Default, Variant::CappedV3, Variant::ForcedBaseline})
        for (const Case& c : kCases) {
            INFO(variant_name(variant) << ", radius " << c.radius);
            check(noisy_image(c.width, c.height, seed), c.radius, variant);
        }
}

std::string str(int v)
{
    return std::to_string(v);
}

} // namespace

TEST_CASE("the bilateral plugin matches the naive bilateral filter on a noisy image")
{
    for_each_case(1, [](const LabImage& img, int radius, Variant variant) {
        const auto got = run_filter("bilateral", img, {{"radius", str(radius)}}, variant);
        require_close(got, naive_bilateral(img, radius, 2.0, 20.0), kMeanTolerance);
    });
}

TEST_CASE("the extended bilateral plugin matches the naive extended bilateral filter")
{
    for_each_case(2, [](const LabImage& img, int radius, Variant variant) {
        const auto got =
            run_filter("extbilateral", img,
                       {{"radius", str(radius)}, {"sigma_pre_scale", "0.5"}}, variant);
        require_close(got, naive_extbilateral(img, radius, 3.0, 10.0, 1.5),
                      kMeanTolerance);
    });
}

TEST_CASE("the trilateral plugin matches the naive two-pass trilateral filter")
{
    for_each_case(3, [](const LabImage& img, int radius, Variant variant) {
        const auto got =
            run_filter("trilateral", img, {{"radius", str(radius)}}, variant);
        const auto want = naive_trilateral(img, radius, {2.0, 2.236, 20.0, 40.0, 50.0});
        require_close(got, want, kTrilateralTolerance);
        require_close_on_average(got, want, kMeanTolerance);
    });
}

TEST_CASE("the gradient plugin matches the naive eq. 2 on a noisy image with gradients")
{
    for_each_case(4, [](const LabImage& img, int radius, Variant variant) {
        // sigma_g = 0.5 rather than the paper's 3, so that wG varies over
        // [e^-8, 1] and a wrong angle term cannot hide inside the tolerance.
        const auto got = run_filter(
            "gradient", img, {{"radius", str(radius)}, {"sigma_g", "0.5"}}, variant);
        require_close(got, naive_gradient(img, radius, 2.0, 10.0, 0.5), kMeanTolerance);
    });
}

TEST_CASE(
    "the gradient kernel of eq. 1 equals its closed form at 0, 60, 90 and 180 degrees")
{
    // A 3x3 image, radius 1: the centre is L* = 0 with gradient (1,0,0); the
    // eight neighbours are L* = v with the gradient at angle theta. sigma_l is
    // tiny, so wL(neighbour) = 0 and wL(centre) = 1, and wG(centre) = 1:
    //   out = S wG v / (2 + S wG),  S = sum of wD over the eight neighbours,
    // hence wG = 2 out / (S (v - out)).
    const double sigma_d = 1.0, sigma_g = 0.5, v = 50.0;
    const double S       = 4 * gaussian(1, sigma_d) + 4 * gaussian(2, sigma_d);
    const double degrees = GENERATE(0.0, 60.0, 90.0, 180.0);
    const double theta   = degrees * M_PI / 180.0;

    LabImage img(3, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x) {
            img.at(x, y)[0] = float(v);
            float* g        = img.gradient_at(x, y);
            g[0]            = float(std::cos(theta));
            g[1]            = float(std::sin(theta));
        }
    img.at(1, 1)[0]          = 0.0f;
    img.gradient_at(1, 1)[0] = 1.0f;
    img.gradient_at(1, 1)[1] = 0.0f;

    const auto out = run_filter(
        "gradient", img,
        {{"radius", "1"}, {"sigma_d", "1"}, {"sigma_l", "0.01"}, {"sigma_g", "0.5"}});
    const double centre   = out[3 * 4];
    const double measured = 2.0 * centre / (S * (v - centre));
    const double expected =
        std::exp(-std::pow(1.0 - std::cos(theta), 2) / (2 * sigma_g * sigma_g));
    INFO(degrees << " degrees");
    CHECK(measured == Approx(expected).epsilon(1e-4).margin(1e-6));
}

TEST_CASE("every filter returns a constant image unchanged")
{
    const std::string name =
        GENERATE("bilateral", "extbilateral", "trilateral", "gradient");
    LabImage img = noisy_image(24, 20, 5); // keeps its random gradients
    for (size_t i = 0; i < img.lab.size(); i += 3) {
        img.lab[i]     = 63.5f;
        img.lab[i + 1] = -12.25f;
        img.lab[i + 2] = 40.0f;
    }
    const auto out = run_filter(name, img, {{"radius", "3"}});
    INFO(name);
    // A weighted mean of equal values is that value up to float rounding of
    // the sums: a few ulp of 64, well below 1e-4.
    require_close(out, img.lab, 1e-4);
}

namespace {

/// L* = 20 left of column `edge`, 80 from it on; gradients (1,0,0) left and
/// (0,1,0) right, perpendicular across the edge.
LabImage step_edge(int width, int height, int edge)
{
    LabImage img(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            img.at(x, y)[0]                         = x < edge ? 20.0f : 80.0f;
            img.gradient_at(x, y)[x < edge ? 0 : 1] = 1.0f;
        }
    return img;
}

/// L* of the pixels on either side of the edge, in the middle row.
std::pair<double, double> edge_values(const std::vector<float>& lab, int width,
                                      int height, int edge)
{
    const size_t row = size_t(height / 2) * width;
    return {lab[3 * (row + edge - 1)], lab[3 * (row + edge)]};
}

} // namespace

TEST_CASE("a step edge survives the bilateral filter but not a Gaussian blur")
{
    const LabImage img = step_edge(24, 20, 12);
    const auto [left, right] =
        edge_values(run_filter("bilateral", img, {}), img.width, img.height, 12);
    // wL across the edge is exp(-60^2 / 2 20^2) = 0.011: the edge moves < 1 L*.
    CHECK(left == Approx(20.0).margin(1.0));
    CHECK(right == Approx(80.0).margin(1.0));
    const auto [blur_left, blur_right] =
        edge_values(naive_gaussian_blur(img, 6, 2.0), img.width, img.height, 12);
    CHECK(blur_left > 30.0); // so the check above can fail
    CHECK(blur_right < 70.0);
}

TEST_CASE("a step edge survives the gradient filter where the gradient turns across it")
{
    const LabImage img = step_edge(24, 20, 12);
    // At 90 degrees eq. 1 gives exp(-1 / 2 sigma_g^2): 0.946 at the paper's
    // sigma_g = 3, which would add a near-Gaussian blur, and e^-8 at 0.25.
    const auto [left, right] = edge_values(
        run_filter("gradient", img, {{"sigma_g", "0.25"}}), img.width, img.height, 12);
    CHECK(left == Approx(20.0).margin(1.0));
    CHECK(right == Approx(80.0).margin(1.0));
}

TEST_CASE(
    "the bilateral filter with an infinite range sigma is a normalised Gaussian blur")
{
    const LabImage img = noisy_image(24, 20, 6);
    const auto out     = run_filter(
            "bilateral", img, {{"radius", "3"}, {"sigma_d", "1.5"}, {"sigma_l", "1e6"}});
    // With sigma_l = 1e6, wL >= exp(-200^2 / 2e12) = 1 - 2e-8: only the
    // plugins' exp2 error remains.
    require_close(out, naive_gaussian_blur(img, 3, 1.5), kMeanTolerance);
}

TEST_CASE("without gradients the gradient filter is the bilateral filter wD * wL")
{
    LabImage img = noisy_image(24, 20, 7);
    std::fill(img.gradient.begin(), img.gradient.end(), 0.0f);
    const ParamStrings params = {{"radius", "3"}, {"sigma_d", "2"}, {"sigma_l", "10"}};
    const auto out            = run_filter("gradient", img, params);
    require_close(out, naive_bilateral(img, 3, 2.0, 10.0), kMeanTolerance);
    require_close(out, run_filter("bilateral", img, params), kMeanTolerance);
}

TEST_CASE("narrow images give the same result on one thread and on several")
{
    // Below about twice the vector width, a row's last block runs on into
    // several rows; bands of r + 1 rows then raced (issue 9, item 11).
    const std::string name = GENERATE("bilateral", "gradient");
    for (int width = 3; width <= 18; ++width) {
        const int radius          = width >= 13 ? 6 : 1;
        const LabImage img        = noisy_image(width, 40, unsigned(width));
        const ParamStrings params = {{"radius", std::to_string(radius)}};
        INFO(name << " width " << width << " radius " << radius);
        const auto one_thread = run_filter(name, img, params, Variant::Default, 1);
        for (int repeat = 0; repeat < 8; ++repeat)
            REQUIRE(run_filter(name, img, params, Variant::Default, 2) == one_thread);
    }
}

TEST_CASE(
    "a filter run for a region gives the whole-frame run's pixels there, bit for bit")
{
    const std::string name =
        GENERATE("bilateral", "extbilateral", "trilateral", "gradient");
    // 43 columns end every row in a partial block; 57 rows at the default
    // radius are several bands of each parity for the symmetric filters.
    const LabImage img = noisy_image(43, 57, 11);
    const auto whole   = run_filter(name, img, {});
    for (const PixelBox& b :
         {PixelBox{0, 0, 43, 57}, PixelBox{5, 9, 31, 40}, PixelBox{0, 0, 7, 3},
          PixelBox{30, 50, 43, 57}, PixelBox{21, 28, 22, 29}, PixelBox{17, 0, 19, 57},
          PixelBox{0, 22, 43, 23}, PixelBox{40, 13, 43, 30}}) {
        INFO(name << " region x " << b.x_begin << ".." << b.x_end << ", y " << b.y_begin
                  << ".." << b.y_end);
        const auto part  = run_filter_in_region(name, img, b);
        size_t differing = 0;
        for (int y = b.y_begin; y < b.y_end; ++y)
            for (int x = b.x_begin; x < b.x_end; ++x) {
                const size_t i = 3 * (size_t(y) * img.width + x);
                differing += std::memcmp(&part[i], &whole[i], 3 * sizeof(float)) != 0;
            }
        CHECK(differing == 0);
    }
}

TEST_CASE("a filter run for some pixels of a region gives the whole-frame run's pixels "
          "there, bit for bit, and skips blocks with none of them")
{
    const std::string name =
        GENERATE("bilateral", "extbilateral", "trilateral", "gradient");
    const int width = 75, height = 57;
    const LabImage img = noisy_image(width, height, 12);
    const auto whole   = run_filter(name, img, {});
    // Two discs far apart (so that whole blocks of kLanes <= 16 pixels
    // between them lie outside both), one ring, scattered single pixels.
    std::minstd_rand rng(5);
    const auto disc = [](int x, int y, float cx, float cy, float r) {
        return std::hypot(x - cx, y - cy) < r;
    };
    const std::vector<std::pair<const char*, std::function<bool(int, int)>>> patterns = {
        {"two discs",
         [&](int x, int y) { return disc(x, y, 10, 20, 9) || disc(x, y, 64, 30, 9); }},
        {"ring",
         [&](int x, int y) { return disc(x, y, 37, 28, 26) && !disc(x, y, 37, 28, 20); }},
        {"scattered", [&](int, int) { return rng() % 50 == 0; }},
    };
    for (const auto& [label, selected] : patterns) {
        INFO(name << ", " << label);
        std::vector<unsigned char> used(size_t(width) * height, 0);
        PixelBox box{width, height, 0, 0};
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x)
                if (selected(x, y)) {
                    used[size_t(y) * width + x] = 1;
                    box = {std::min(box.x_begin, x), std::min(box.y_begin, y),
                           std::max(box.x_end, x + 1), std::max(box.y_end, y + 1)};
                }
        REQUIRE(!box.empty());
        const PixelBits bits = used_pixel_bits(width, height, [&](int x, int y) {
            return used[size_t(y) * width + x] != 0;
        });
        const auto part      = run_filter_in_region(name, img, box, 2, bits.data());
        size_t differing = 0, used_count = 0;
        for (size_t p = 0; p < used.size(); ++p) {
            if (!used[p]) continue;
            ++used_count;
            differing += std::memcmp(&part[3 * p], &whole[3 * p], 3 * sizeof(float)) != 0;
        }
        CHECK(used_count > 0);
        CHECK(differing == 0);
        // Columns 32..47 of row 20 are 16-aligned and far from both discs: no
        // block there holds a used pixel, so nothing was written. (The
        // trilateral filter's first pass covers the whole box.)
        if (std::string(label) == "two discs" && name != "trilateral")
            for (int x = 32; x < 48; ++x)
                CHECK(part[3 * (size_t(20) * width + x)] == 0.0f);
    }
}

TEST_CASE("a plugin reads a job's region as far as the host's job struct reaches")
{
    // A v2 job grows by appending; a plugin must read only what the host's
    // struct_size covers, and take the rest as "all of it".
    const unsigned char bits[4] = {0xff, 0xff, 0xff, 0xff};
    gkd_filter_job job{};
    job.width            = 16;
    job.height           = 2;
    job.region_x_begin   = 3;
    job.region_y_begin   = 1;
    job.region_x_end     = 9;
    job.region_y_end     = 2;
    job.region_pixels    = bits;
    const auto region_of = [&](size_t struct_size) {
        job.struct_size = struct_size;
        return gkf::job_region(&job);
    };
    SECTION("the whole job: box and pixels")
    {
        const gkf::PixelRegion r = region_of(sizeof(job));
        CHECK((r.x_begin == 3 && r.y_begin == 1 && r.x_end == 9 && r.y_end == 2));
        CHECK(r.used == bits);
        CHECK(r.row_bytes == 2);
    }
    SECTION("a host from before region_pixels: the box, every pixel of it")
    {
        const gkf::PixelRegion r = region_of(offsetof(gkd_filter_job, region_pixels));
        CHECK((r.x_begin == 3 && r.x_end == 9));
        CHECK(r.used == nullptr);
        CHECK(r.any_used(0, 4, 1));
        CHECK_FALSE(r.any_used(0, 3, 1)); // left of the box
        CHECK_FALSE(r.any_used(3, 9, 0)); // above it
    }
    SECTION("a host from before the region: the whole image")
    {
        const gkf::PixelRegion r = region_of(offsetof(gkd_filter_job, region_x_begin));
        CHECK((r.x_begin == 0 && r.y_begin == 0 && r.x_end == 16 && r.y_end == 2));
        CHECK(r.used == nullptr);
    }
    SECTION("the bits decide within the box")
    {
        const unsigned char one_pixel[4] = {0, 0x02, 0, 0}; // x = 9, y = 0
        job.region_y_begin               = 0;
        job.region_x_end                 = 16;
        job.region_pixels                = one_pixel;
        const gkf::PixelRegion r         = region_of(sizeof(job));
        CHECK(r.any_used(8, 10, 0));
        CHECK_FALSE(r.any_used(10, 16, 0));
        CHECK_FALSE(r.any_used(3, 9, 0));
        CHECK_FALSE(r.any_used(0, 16, 1));
    }
}

TEST_CASE("the filters give the same result on one thread and on several")
{
    const std::string name =
        GENERATE("bilateral", "extbilateral", "trilateral", "gradient");
    // 33 rows at radius 6 are five bands of 7 rows for the symmetric
    // filters, so several bands of each parity run at once; 43 columns end
    // every row in a partial block, whose spare lanes reach the next row.
    const LabImage img = noisy_image(43, 33, 8);
    INFO(name);
    const auto one_thread = run_filter(name, img, {}, Variant::Default, 1);
    for (int nthreads : {2, 3, 0}) {
        INFO(nthreads << " threads");
        CHECK(run_filter(name, img, {}, Variant::Default, nthreads) == one_thread);
    }
}
