// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "pixel_filter.h"

#include <algorithm>
#include <cmath>

namespace gk {

namespace {

/// Intervals of the tabulated CDF: the sampled density is the filter's,
/// piecewise constant in steps of 2 radius / kTableSize (a few thousandths of
/// a pixel).
constexpr int kTableSize = 1024;

constexpr double kTwoPi = 6.283185307179586;

} // namespace

const char* pixel_filter_name(PixelFilterType type)
{
    switch (type) {
    case PixelFilterType::box:
        return "box";
    case PixelFilterType::gaussian:
        return "gaussian";
    case PixelFilterType::blackman_harris:
        return "blackman-harris";
    }
    return "?";
}

double PixelFilter::radius_of(const PixelFilterDesc& desc)
{
    switch (desc.type) {
    case PixelFilterType::box:
        return 0.5 * desc.width;
    case PixelFilterType::gaussian:
        return 1.5 * desc.width;
    case PixelFilterType::blackman_harris:
        return desc.width;
    }
    return 0.5 * desc.width;
}

double PixelFilter::weight(const PixelFilterDesc& desc, double x)
{
    const double w = desc.width;
    if (!(std::abs(x) <= radius_of(desc))) return 0;
    switch (desc.type) {
    case PixelFilterType::box:
        return 1;
    case PixelFilterType::gaussian:
        return std::exp(-8 * x * x / (w * w));
    case PixelFilterType::blackman_harris: {
        const double t = kTwoPi * (x / (2 * w) + 0.5);
        return 0.35875 - 0.48829 * std::cos(t) + 0.14128 * std::cos(2 * t) -
               0.01168 * std::cos(3 * t);
    }
    }
    return 0;
}

PixelFilter::PixelFilter(const PixelFilterDesc& desc)
    : desc_(desc), radius_(float(radius_of(desc)))
{
    if (desc.type == PixelFilterType::box) return;
    // Simpson's rule on each interval; the filters are smooth.
    std::vector<double> cdf(kTableSize + 1, 0.0);
    const double r = radius_of(desc), step = 2 * r / kTableSize;
    for (int i = 0; i < kTableSize; ++i) {
        const double x0 = -r + step * i;
        cdf[i + 1]      = cdf[i] + step / 6 *
                                  (weight(desc, x0) + 4 * weight(desc, x0 + step / 2) +
                                   weight(desc, x0 + step));
    }
    cdf_.resize(cdf.size());
    for (size_t i = 0; i < cdf.size(); ++i)
        cdf_[i] = float(cdf[i] / cdf.back());
}

float PixelFilter::offset(float u) const
{
    if (cdf_.empty()) // a box: u * 1 + 0 is u exactly for the 1-pixel box
        return u * desc_.width + 0.5f * (1 - desc_.width);
    const auto above = std::upper_bound(cdf_.begin(), cdf_.end(), u);
    const int i      = std::clamp(int(above - cdf_.begin()) - 1, 0, kTableSize - 1);
    const float span = cdf_[i + 1] - cdf_[i];
    const float t    = span > 0 ? std::clamp((u - cdf_[i]) / span, 0.0f, 1.0f) : 0.5f;
    return 0.5f + radius_ * (2 * (float(i) + t) / kTableSize - 1);
}

} // namespace gk
