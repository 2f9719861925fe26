// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// --denoise:frames=K, the temporal window: the averaging against what
// statistics predicts, rejection of what does not match, reprojection, and
// the whole chain on a shot rendered by gkrender.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>

#include <OpenImageIO/imagebuf.h>

#include "denoise/temporal_window.h"
#include "test_support.h"

using namespace gk;

namespace {

constexpr int kW = 40, kH = 30;
constexpr size_t kN = size_t(kW) * kH;

/// A frame of one light ("indirect") whose true value is `signal(x, y)`, with
/// independent Gaussian noise of variance `variance` in each half, static
/// guides and no motion.
FrameLayers noisy_frame(const std::function<float(int, int)>& signal, float variance,
                        unsigned seed)
{
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0, std::sqrt(2 * variance)); // of a half
    FrameLayers f;
    for (const char* layer : {"indirect_a", "indirect_b", "indirect_variance",
                              "guide_direct", "guide_indirect"})
        f[layer].assign(3 * kN, 0);
    f["mask"].assign(kN, 1);
    f["motion_prev"].assign(2 * kN, 0);
    f["motion_next"].assign(2 * kN, 0);
    for (size_t p = 0; p < kN; ++p)
        for (int c = 0; c < 3; ++c) {
            const float s                     = signal(int(p % kW), int(p / kW));
            f["indirect_a"][3 * p + c]        = s + noise(rng);
            f["indirect_b"][3 * p + c]        = s + noise(rng);
            f["indirect_variance"][3 * p + c] = variance;
            f["guide_direct"][3 * p + c]      = 0.5f;
            f["guide_indirect"][3 * p + c]    = 0.2f;
        }
    return f;
}

float flat(int, int)
{
    return 1.0f;
}

double sample_variance(const std::vector<float>& v)
{
    double sum = 0, sum2 = 0;
    for (float x : v)
        sum += x, sum2 += double(x) * x;
    const double n = double(v.size());
    return (sum2 - sum * sum / n) / (n - 1);
}

const std::vector<LightLayers> kIndirect = half_buffer_lights({"indirect"});

} // namespace

TEST_CASE("an empty window changes nothing", "[temporal]")
{
    FrameLayers now          = noisy_frame(flat, 0.01f, 1);
    const FrameLayers before = now;
    average_window(now, {}, {}, kW, kH, kIndirect);
    CHECK(now == before);
}

TEST_CASE("identical frames with independent noise: the variance falls as 1/(2K+1)",
          "[temporal]")
{
    const float variance = 0.01f;
    FrameLayers now      = noisy_frame(flat, variance, 1);
    std::vector<FrameLayers> others;
    for (unsigned seed = 2; seed <= 5; ++seed)
        others.push_back(noisy_frame(flat, variance, seed));
    const TemporalReport report = average_window(
        now, {&others[0], &others[1]}, {&others[2], &others[3]}, kW, kH, kIndirect);
    // Nearly every sample passes: the colour test rejects ~0.3% at 3 sigma.
    CHECK(report.samples_kept >= 0.98 * report.samples_offered);
    CHECK(report.samples_offered == 4 * long(kN));
    // A half's variance is twice the layer's; five frames divide it by five.
    const double measured = sample_variance(now.at("indirect_a"));
    CHECK(measured == Approx(2 * variance / 5).epsilon(0.1));
    // The variance layer says what the average's variance is.
    CHECK(now.at("indirect_variance")[7] == Approx(variance / 5).epsilon(0.05));
}

TEST_CASE("a disocclusion is rejected, not smeared", "[temporal]")
{
    // In the neighbours, a second cloud covers a square: its guides differ,
    // and so does its light.
    const float variance = 0.001f;
    FrameLayers now      = noisy_frame(flat, variance, 1);
    auto in_square = [](int x, int y) { return x >= 10 && x < 20 && y >= 8 && y < 18; };
    auto occluded  = [&](unsigned seed) {
        FrameLayers f = noisy_frame(
            [&](int x, int y) { return in_square(x, y) ? 3.0f : 1.0f; }, variance, seed);
        for (size_t p = 0; p < kN; ++p)
            if (in_square(int(p % kW), int(p / kW)))
                for (int c = 0; c < 3; ++c)
                    f["guide_direct"][3 * p + c] = 1.5f;
        return f;
    };
    const FrameLayers before = now, a = occluded(2), b = occluded(3);
    average_window(now, {&a}, {&b}, kW, kH, kIndirect);
    for (size_t p = 0; p < kN; ++p) {
        const int x = int(p % kW), y = int(p / kW);
        if (in_square(x, y)) {
            INFO("pixel " << x << "," << y);
            REQUIRE(now.at("indirect_a")[3 * p] == before.at("indirect_a")[3 * p]);
        }
    }
    // Outside, the average is of all three frames: still 1 on average.
    double sum = 0;
    for (size_t p = 0; p < kN; ++p)
        sum += now.at("indirect_a")[3 * p];
    CHECK(sum / kN < 1.0 + 0.05);
}

TEST_CASE("light that changed where the guides did not is rejected by the colour test",
          "[temporal]")
{
    const float variance = 0.001f;
    FrameLayers now      = noisy_frame(flat, variance, 1);
    // A light that brightens the right half by 30 standard errors.
    FrameLayers brighter =
        noisy_frame([](int x, int) { return x >= kW / 2 ? 1.3f : 1.0f; }, variance, 2);
    const FrameLayers before = now;
    average_window(now, {&brighter}, {}, kW, kH, kIndirect);
    int changed_right = 0, changed_left = 0;
    for (size_t p = 0; p < kN; ++p) {
        const bool differs =
            now.at("indirect_a")[3 * p] != before.at("indirect_a")[3 * p];
        (int(p % kW) >= kW / 2 + 3 ? changed_right : changed_left) += differs;
    }
    CHECK(changed_right == 0);
    CHECK(changed_left > 0);
}

TEST_CASE("the neighbours are reprojected along the motion AOVs", "[temporal]")
{
    // A ramp that moves 3 pixels right a frame: a point now at x was at x - 3
    // in the previous frame and will be at x + 3 in the next.
    const float variance = 1e-6f;
    auto ramp_at         = [](float shift) {
        return [shift](int x, int y) { return 0.05f * (float(x) - shift) + 0.01f * y; };
    };
    FrameLayers now      = noisy_frame(ramp_at(0), variance, 1);
    FrameLayers previous = noisy_frame(ramp_at(-3), variance, 2);
    FrameLayers next     = noisy_frame(ramp_at(3), variance, 3);
    for (FrameLayers* f : {&now, &previous, &next})
        for (size_t p = 0; p < kN; ++p) {
            (*f)["motion_prev"][2 * p] = -3;
            (*f)["motion_next"][2 * p] = 3;
        }
    const TemporalReport report =
        average_window(now, {&previous}, {&next}, kW, kH, kIndirect);
    // All but the 3 columns that leave the image on each side are kept, and
    // the average is the ramp itself: reprojected, not blurred.
    CHECK(report.samples_kept >= report.samples_offered * 0.97);
    for (int y = 0; y < kH; ++y)
        for (int x = 4; x < kW - 4; ++x) {
            const size_t p = size_t(y) * kW + x;
            REQUIRE(now.at("indirect_a")[3 * p] ==
                    Approx(ramp_at(0)(x, y)).margin(0.005));
        }
}

TEST_CASE("the window averages the same on one thread as on several", "[temporal]")
{
    // Half the pixels change between the frames, so both the kept and the
    // rejected paths run; every pixel writes only its own sums.
    auto half_changed          = [](int x, int) { return x < kW / 2 ? 1.0f : 3.0f; };
    const FrameLayers previous = noisy_frame(half_changed, 1e-4f, 2);
    const FrameLayers next     = noisy_frame(flat, 1e-4f, 3);
    auto averaged              = [&](int threads) {
        OIIO::attribute("threads", threads);
        FrameLayers now = noisy_frame(flat, 1e-4f, 1);
        const TemporalReport report =
            average_window(now, {&previous}, {&next}, kW, kH, kIndirect);
        return std::make_pair(now, report);
    };
    const auto [one, one_report]   = averaged(1);
    const auto [four, four_report] = averaged(4);
    OIIO::attribute("threads", 0);
    CHECK(one_report.samples_kept < one_report.samples_offered);
    CHECK(one_report.samples_kept == four_report.samples_kept);
    CHECK(one_report.samples_offered == four_report.samples_offered);
    for (const char* layer : {"indirect_a", "indirect_b", "indirect_variance"})
        REQUIRE(std::memcmp(one.at(layer).data(), four.at(layer).data(),
                            one.at(layer).size() * sizeof(float)) == 0);
}

TEST_CASE("gkdenoise --denoise:frames on a gkrender shot", "[binary]")
{
    // A still rendered as five frames: the same image with independent noise.
    const std::string shot = test::scratch("temporal_shot.####.exr");
    const std::string ref1 = test::scratch("temporal_reference1.exr");
    const std::string ref2 = test::scratch("temporal_reference2.exr");
    REQUIRE(test::gkrender("--res 32x32 --spp 16 --frames 1-5 -o " + shot).status == 0);
    REQUIRE(test::gkrender("--res 32x32 --spp 512 --seed 98 -o " + ref1).status == 0);
    REQUIRE(test::gkrender("--res 32x32 --spp 512 --seed 99 -o " + ref2).status == 0);
    const std::string spatial  = test::scratch("temporal_spatial.####.exr");
    const std::string zero     = test::scratch("temporal_zero.####.exr");
    const std::string windowed = test::scratch("temporal_window.####.exr");
    REQUIRE(test::gkdenoise(shot + " --denoise -o " + spatial + " --frames 1-5").status ==
            0);
    REQUIRE(test::gkdenoise(shot + " --denoise:frames=0 -o " + zero + " --frames 1-5")
                .status == 0);
    test::RunResult r =
        test::gkdenoise(shot + " --denoise:frames=2 -o " + windowed + " --frames 1-5");
    INFO(r.output);
    REQUIRE(r.status == 0);
    auto frame = [](std::string pattern, int n) {
        return pattern.replace(pattern.find("####"), 4, "000" + std::to_string(n));
    };
    // frames=0 is the spatial filter, bit for bit.
    CHECK(test::run("oiiotool " + frame(spatial, 3) + " " + frame(zero, 3) + " --diff")
              .status == 0);
    // The middle frame, averaged over five, is closer to the truth. Its squared
    // error is estimated against two independent references, mean (x - r1) .
    // (x - r2) over pixels and channels, in which their own noise cancels.
    auto pixels = [](const std::string& path) {
        OIIO::ImageBuf buf(path);
        std::vector<float> rgb(size_t(32 * 32 * 3));
        REQUIRE(buf.get_pixels(OIIO::ROI(0, 32, 0, 32, 0, 1, 0, 3), OIIO::TypeFloat,
                               rgb.data()));
        return rgb;
    };
    const std::vector<float> r1 = pixels(ref1), r2 = pixels(ref2);
    auto squared_error = [&](const std::string& image) {
        const std::vector<float> x = pixels(image);
        double sum                 = 0;
        for (size_t i = 0; i < x.size(); ++i)
            sum += double(x[i] - r1[i]) * double(x[i] - r2[i]);
        return sum / double(x.size());
    };
    const double alone    = squared_error(frame(spatial, 3));
    const double averaged = squared_error(frame(windowed, 3));
    INFO("squared error: spatial " << alone << ", window of 5 " << averaged);
    CHECK(averaged < 0.8 * alone); // measured 0.72 (2026-12-16)
    // Errors: no sequence, and a filter without half buffers.
    const std::string still = test::scratch("temporal_still.exr");
    REQUIRE(test::gkrender("--res 16x16 --spp 4 -o " + still).status == 0);
    CHECK_THAT(test::gkdenoise(still + " --denoise:frames=2 -o " + test::scratch("x.exr"))
                   .output,
               Catch::Contains("frames of a shot"));
    CHECK_THAT(test::gkdenoise(shot + " --denoise:frames=2:filter=gradient -o " +
                               windowed + " --frames 1-5")
                   .output,
               Catch::Contains("reads none"));
    CHECK_THAT(
        test::gkdenoise(shot + " --denoise:frames=x -o " + windowed + " --frames 1-5")
            .output,
        Catch::Contains("'frames=x' must be a whole number"));
}

TEST_CASE("--denoise:frames keeps only the window in memory", "[binary]")
{
#if defined(__SANITIZE_ADDRESS__)
    // Under AddressSanitizer freed memory stays resident in its quarantine,
    // so the peak grows with the work done and says nothing about what is
    // kept; the release build's run of this test is the one that counts.
    WARN("skipped under AddressSanitizer: its quarantine holds freed memory");
    return;
#endif
    // 64x64 frames hold 0.9 MB of layers each: were every frame kept, 48 of
    // them would add about 40 MB to the peak of a 5-frame run (and OIIO's
    // cache did grow by about that much before it was dropped between frames).
    const std::string shot = test::scratch("memory_shot.####.exr");
    REQUIRE(test::gkrender("--res 64x64 --spp 2 --frames 1-48 -o " + shot).status == 0);
    auto peak_mb = [&](const std::string& frames) {
        const test::RunResult r =
            test::gkdenoise("-q --runstats " + test::scratch("memory_shot.#.exr") +
                            " --denoise:frames=2 -o " + test::scratch("memory_dn.#.exr") +
                            " --frames " + frames);
        INFO(r.output);
        REQUIRE(r.status == 0);
        return std::stod(r.output.substr(r.output.rfind("peak memory ") + 12));
    };
    const double five = peak_mb("1-5"), all = peak_mb("1-48");
    INFO("peak memory: 5 frames " << five << " MB, 48 frames " << all << " MB");
    CHECK(all <= 1.1 * five);
}
