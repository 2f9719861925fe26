// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "memory_estimate.h"

#include <algorithm>
#include <vector>

#include "common/aov_layers.h"
#include "film.h"
#include "renderer.h"

namespace gk {

namespace {

/// glibc's malloc adds a size word to each block and rounds it up to 16
/// bytes: a pixel's own vector of bins or deep samples costs this much more.
double heap_block_bytes(size_t payload)
{
    if (payload == 0) return 0;
    return double((payload + sizeof(size_t) + 15) / 16 * 16);
}

} // namespace

RenderMemory estimate_render_memory(int width, int height, int spp, int deep_bins,
                                    double guide_fields)
{
    size_t channels = 0;
    for (const AovLayer& layer : aov_layers())
        channels += layer.channels.size();
    const double pixels = double(width) * double(height);
    const int bins      = std::max(0, deep_bins);

    RenderMemory m;
    m.guide_fields = guide_fields;
    m.film         = pixels * double(channels) * sizeof(float);
    m.flat_copy    = m.film;
    // The accumulators sit in one array; each one's bins in a block of its own.
    const size_t accumulator = sample_sums_bytes_per_pixel(0);
    const size_t bins_block  = sample_sums_bytes_per_pixel(bins) - accumulator;
    m.sample_sums = pixels * (double(accumulator) + heap_block_bytes(bins_block));
    if (bins > 0) {
        const size_t samples = size_t(std::min(bins, std::max(1, spp))) + 1;
        m.deep_samples       = pixels * (double(sizeof(std::vector<DeepSample>)) +
                                   heap_block_bytes(samples * sizeof(DeepSample)));
    }
    return m;
}

} // namespace gk
