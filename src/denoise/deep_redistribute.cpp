// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/deep_redistribute.h"

#include <cmath>

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebufalgo.h>

#include "common/parallel_chunks.h"
#include "denoise/layer_lookup.h"

namespace gk {

using namespace OIIO;

namespace {

// Below this a flattened value is treated as no light to scale.
constexpr float kNoLight = 1e-8f;

struct ChannelMap {
    int deep, flat, target;
};

void redistribute_pixel(DeepData& dd, int64_t pixel, const ChannelMap& channel,
                        float before, float after)
{
    const int n = dd.samples(pixel);
    if (n == 0 || before == after) return;
    const float ratio = after / before;
    if (std::abs(before) > kNoLight && ratio >= 0.0f && std::isfinite(ratio)) {
        for (int s = 0; s < n; ++s)
            dd.set_deep_value(pixel, channel.deep, s,
                              ratio * dd.deep_value(pixel, channel.deep, s));
        return;
    }
    // The first sample is composited with weight 1 (nothing in front of it),
    // so adding the difference there changes the flattened value by exactly it.
    dd.set_deep_value(pixel, channel.deep, 0,
                      dd.deep_value(pixel, channel.deep, 0) + (after - before));
}

} // namespace

bool redistribute_to_deep(ImageBuf& deep, const ImageBuf& flattened,
                          const ImageBuf& target,
                          const std::vector<std::string>& channels, std::string& error,
                          int nthreads)
{
    std::vector<ChannelMap> maps;
    for (const std::string& name : channels) {
        ChannelMap m{deep.spec().channelindex(name), flattened.spec().channelindex(name),
                     target.spec().channelindex(name)};
        if (m.deep < 0 || m.flat < 0 || m.target < 0) {
            error = "no channel '" + name + "' in the " +
                    (m.deep < 0 || m.flat < 0 ? "deep image" : "flat image given for it");
            return false;
        }
        maps.push_back(m);
    }
    std::vector<int> flat_channels, target_channels;
    for (const ChannelMap& m : maps) {
        flat_channels.push_back(m.flat);
        target_channels.push_back(m.target);
    }
    const ROI roi                   = deep.roi();
    const std::vector<float> before = read_channels(flattened, roi, flat_channels);
    const std::vector<float> after  = read_channels(target, roi, target_channels);
    DeepData& dd                    = *deep.deepdata();
    const size_t k                  = maps.size();
    // Each pixel's samples are its own, so pixels can be done in parallel.
    parallel_each(
        0, int64_t(roi.npixels()),
        [&](int64_t pixel) {
            for (size_t c = 0; c < k; ++c)
                redistribute_pixel(dd, pixel, maps[c], before[size_t(pixel) * k + c],
                                   after[size_t(pixel) * k + c]);
        },
        nthreads);
    return true;
}

} // namespace gk
