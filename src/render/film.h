// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The image being made: one interleaved float plane per layer of the AOV list
// (common/aov_layers.h, docs/aovs.md). Each pixel is written by exactly one
// thread.
#pragma once

#include <array>
#include <vector>

#include "common/aov_layers.h"
#include "geometry.h"

namespace gk {

/// One depth bin of one pixel for deep output: premultiplied colour of the
/// light that scattered first inside [z, z_back), as seen unoccluded.
struct DeepSample {
    float z, z_back, alpha;
    RGB beauty, direct, indirect;
};

class Film {
public:
    Film(int w, int h, bool keep_deep);

    int width, height;
    /// Samples per pixel in the sampled layers: fewer than the scene asks
    /// for where the render was stopped (RenderOptions::stop).
    int samples_per_pixel = 0;
    std::vector<std::vector<DeepSample>> deep; // empty unless keep_deep

    size_t index(int x, int y) const { return size_t(y) * width + x; }
    size_t pixels() const { return size_t(width) * height; }

    /// The whole plane of `id`: aov_channel_count(id) floats per pixel.
    std::vector<float>& plane(Aov id) { return planes_[size_t(id)]; }
    const std::vector<float>& plane(Aov id) const { return planes_[size_t(id)]; }
    float* at(Aov id, size_t pixel) { return plane(id).data() + stride(id) * pixel; }
    const float* at(Aov id, size_t pixel) const
    {
        return plane(id).data() + stride(id) * pixel;
    }
    float value(Aov id, size_t pixel, int channel = 0) const
    {
        return at(id, pixel)[channel];
    }
    RGB rgb(Aov id, size_t pixel) const
    {
        const float* v = at(id, pixel);
        return RGB(v[0], v[1], v[2]);
    }
    void set_rgb(Aov id, size_t pixel, const RGB& v)
    {
        float* dst = at(id, pixel);
        dst[0] = v.x, dst[1] = v.y, dst[2] = v.z;
    }

private:
    size_t stride(Aov id) const { return size_t(aov_channel_count(id)); }
    std::array<std::vector<float>, size_t(Aov::count)> planes_;
};

} // namespace gk
