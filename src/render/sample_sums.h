// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The sums of each pixel's camera samples, kept apart for the even- and the
// odd-numbered samples. A render's layers are computed from the two halves'
// sums added in one fixed order, so that the halves may be traced by two
// processes on two machines (gkrender --sample-half) and joined afterwards
// (--join-halves) into the image one process would have made, bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "geometry.h"

namespace gk {

/// Sums over the samples of one parity of one pixel. Plain data: a half
/// render writes these as they lie in memory (sample_sums_file.h). Doubles
/// keep the variance accurate at thousands of samples.
struct HalfSums {
    enum Light { kBeauty, kDirect, kIndirect, kLights };
    double sum[kLights][3]  = {};
    double sum2[kLights][3] = {};
    double depth_sum        = 0;
    double motion_sum[2][2] = {}; // previous, next frame: raster x, y offsets
    float position_sum[3]   = {}; // float, as Imath's Vec3 is not plain data
    float gradient_sum[3]   = {};
    int samples = 0, collided = 0, surface_hits = 0;
    int motion_count[2] = {};
    int unused          = 0; // the tail padding, named so that files hold no stray bytes

    /// `a` then `b`, field by field: the one order in which halves combine.
    friend HalfSums operator+(const HalfSums& a, const HalfSums& b);
};
static_assert(std::is_trivially_copyable_v<HalfSums>);
static_assert(sizeof(HalfSums) ==
                  23 * sizeof(double) + 6 * sizeof(float) + 6 * sizeof(int),
              "HalfSums has padding that its files would carry");

/// Light of the samples whose first scattering fell in one depth bin.
struct DeepBin {
    int count = 0;
    RGB beauty{0}, direct{0}, indirect{0};
};

/// Everything a pixel keeps between passes.
struct PixelSums {
    explicit PixelSums(int deep_bins) : bins(size_t(deep_bins)) {}

    HalfSums half[2];          // even-, odd-numbered samples
    std::vector<DeepBin> bins; // empty unless the render is deep
    DeepBin background;        // deep: samples that met no medium
};

/// The sums of a whole image; `half` says which samples were traced.
struct SampleSums {
    enum Halves { kBoth = -1, kEven = 0, kOdd = 1 };
    int width = 0, height = 0;
    Halves halves = kBoth;
    /// Samples per pixel traced (of both halves); fewer than asked where the
    /// render was stopped.
    int samples_per_pixel = 0;
    std::vector<PixelSums> pixels;
};

/// "a" for the even half, "b" for the odd, as the half-buffer layers name them.
const char* half_name(SampleSums::Halves half);

} // namespace gk
