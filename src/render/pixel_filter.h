// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The pixel filter: how far from its pixel a camera sample may land, and with
// what weight. Sampled in proportion to the filter (filter importance
// sampling, as Cycles does), so every sample has weight one and the image
// stays an unbiased mean; separable, x and y drawn apart.
//
// The noise-free mask, gradient and depth are means over the camera samples
// too, so matching another renderer's filter makes their edge pixels match
// that renderer's alpha (docs/interop.md).
#pragma once

#include <string>
#include <vector>

namespace gk {

/// Widths mean what Cycles' Film > Pixel Filter width means.
enum class PixelFilterType {
    box,            // uniform over `width` pixels
    gaussian,       // exp(-8 x^2 / width^2): sigma = width / 4, cut at 1.5 width
    blackman_harris // a Blackman-Harris window 2 width pixels wide
};

struct PixelFilterDesc {
    PixelFilterType type = PixelFilterType::box;
    float width          = 1; // pixels
};

/// "box", "gaussian", "blackman-harris".
const char* pixel_filter_name(PixelFilterType type);

class PixelFilter {
public:
    explicit PixelFilter(const PixelFilterDesc& desc);

    /// Where a sample lands, in pixels from the top-left corner of its pixel,
    /// for u uniform in [0, 1). A 1-pixel box gives u itself, bit for bit,
    /// which keeps earlier renders reproducible.
    float offset(float u) const;

    /// Half the filter's support, in pixels.
    float radius() const { return radius_; }

    /// The filter's weight at `x` pixels from the pixel's centre (not
    /// normalised; 0 outside the support).
    static double weight(const PixelFilterDesc& desc, double x);
    static double radius_of(const PixelFilterDesc& desc);

private:
    PixelFilterDesc desc_;
    float radius_;
    /// The cumulative weight at kTableSize equal steps across the support,
    /// normalised to end at 1 (empty for a box, which needs none).
    std::vector<float> cdf_;
};

} // namespace gk
