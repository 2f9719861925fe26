// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/layer_lookup.h"

#include <algorithm>

#include <OpenImageIO/strutil.h>

#include "common/memory_reuse.h"
#include "common/parallel_chunks.h"

namespace gk {

using namespace OIIO;
using Strutil::fmt::format;

std::string layer_of(const std::string& channel)
{
    size_t dot = channel.rfind('.');
    return dot == std::string::npos ? std::string() : channel.substr(0, dot);
}

std::string layer_channel(const std::string& layer, const std::string& suffix)
{
    return layer.empty() ? suffix : layer + "." + suffix;
}

bool has_layer(const ImageSpec& spec, const std::string& layer)
{
    return std::any_of(spec.channelnames.begin(), spec.channelnames.end(),
                       [&](const std::string& c) { return layer_of(c) == layer; });
}

std::string layers_present(const ImageSpec& spec)
{
    std::vector<std::string> layers, unprefixed;
    for (const std::string& name : spec.channelnames) {
        std::string layer = layer_of(name);
        if (layer.empty())
            unprefixed.push_back(name);
        else if (std::find(layers.begin(), layers.end(), layer) == layers.end())
            layers.push_back(layer);
    }
    if (!unprefixed.empty())
        layers.insert(layers.begin(),
                      "(unprefixed " + Strutil::join(unprefixed, ",") + ")");
    return Strutil::join(layers, ", ");
}

float* float_pixels(const ImageBuf& buf)
{
    const ImageSpec& spec = buf.spec();
    if (buf.deep() || spec.format != TypeFloat || !spec.channelformats.empty() ||
        spec.depth != 1)
        return nullptr;
    return static_cast<float*>(const_cast<void*>(buf.localpixels()));
}

namespace {

/// Calls visit(file_value, packed_value) for every pixel of `roi` and each
/// of `channels`; `packed` holds them interleaved over the ROI.
template <typename Visit>
void for_each_channel_value(const ImageBuf& buf, float* pixels, const ROI& roi,
                            const std::vector<int>& channels, float* packed,
                            Visit&& visit)
{
    const ImageSpec& spec = buf.spec();
    const size_t nc = size_t(spec.nchannels), n = channels.size();
    parallel_each(roi.ybegin, roi.yend, [&](int64_t y) {
        float* row =
            pixels +
            (size_t(y - spec.y) * size_t(spec.width) + size_t(roi.xbegin - spec.x)) * nc;
        float* out_row = packed + size_t(y - roi.ybegin) * size_t(roi.width()) * n;
        for (int x = 0; x < roi.width(); ++x)
            for (size_t k = 0; k < n; ++k)
                visit(row[size_t(x) * nc + size_t(channels[k])],
                      out_row[size_t(x) * n + k]);
    });
}

} // namespace

// The channels need not be adjacent in the file, so each is read with a stride.
std::vector<float> read_channels(const ImageBuf& buf, ROI roi,
                                 const std::vector<int>& channels)
{
    return std::move(read_channel_sets(buf, roi, {channels}).front());
}

std::vector<std::vector<float>>
read_channel_sets(const ImageBuf& buf, ROI roi, const std::vector<std::vector<int>>& sets)
{
    size_t floats = 0;
    for (const std::vector<int>& channels : sets)
        floats += size_t(roi.npixels()) * channels.size();
    fault_in_heap(floats * sizeof(float)); // in parallel, not as they are zeroed
    std::vector<std::vector<float>> data;
    for (const std::vector<int>& channels : sets)
        data.emplace_back(size_t(roi.npixels()) * channels.size());
    float* pixels = float_pixels(buf);
    if (!pixels || !buf.roi().contains(roi)) {
        for (size_t s = 0; s < sets.size(); ++s) {
            const int n = int(sets[s].size());
            for (int k = 0; k < n; ++k) {
                ROI one     = roi;
                one.chbegin = sets[s][k];
                one.chend   = sets[s][k] + 1;
                buf.get_pixels(one, TypeFloat, data[s].data() + k, n * sizeof(float),
                               n * sizeof(float) * roi.width());
            }
        }
        return data;
    }
    const ImageSpec& spec = buf.spec();
    const size_t nc = size_t(spec.nchannels), width = size_t(roi.width());
    parallel_each(roi.ybegin, roi.yend, [&](int64_t y) {
        const float* row =
            pixels +
            (size_t(y - spec.y) * size_t(spec.width) + size_t(roi.xbegin - spec.x)) * nc;
        const size_t first = size_t(y - roi.ybegin) * width;
        for (size_t x = 0; x < width; ++x)
            for (size_t s = 0; s < sets.size(); ++s) {
                const size_t n = sets[s].size();
                float* out     = data[s].data() + (first + x) * n;
                for (size_t k = 0; k < n; ++k)
                    out[k] = row[x * nc + size_t(sets[s][k])];
            }
    });
    return data;
}

void write_channels(ImageBuf& buf, ROI roi, const std::vector<int>& channels,
                    const float* data)
{
    const int n = int(channels.size());
    if (float* pixels = float_pixels(buf); pixels && buf.roi().contains(roi)) {
        for_each_channel_value(buf, pixels, roi, channels, const_cast<float*>(data),
                               [](float& file, float packed) { file = packed; });
        return;
    }
    for (int k = 0; k < n; ++k) {
        ROI one     = roi;
        one.chbegin = channels[k];
        one.chend   = channels[k] + 1;
        buf.set_pixels(one, TypeFloat, data + k, n * sizeof(float),
                       n * sizeof(float) * roi.width());
    }
}

bool find_layer(const ImageSpec& spec, const std::string& layer,
                const std::vector<std::string>& suffixes, const std::string& modifier,
                std::vector<int>& channels, std::string& error)
{
    channels.clear();
    for (const std::string& suffix : suffixes)
        channels.push_back(spec.channelindex(layer_channel(layer, suffix)));
    if (std::find(channels.begin(), channels.end(), -1) == channels.end()) return true;
    // A mask may be one channel of another layer: the alpha of a render with
    // a transparent film, or an opacity AOV.
    if (suffixes.size() == 1 && spec.channelindex(layer) >= 0) {
        channels = {spec.channelindex(layer)};
        return true;
    }
    std::vector<int> in_layer;
    for (int c = 0; c < spec.nchannels; ++c)
        if (layer_of(spec.channelnames[c]) == layer) in_layer.push_back(c);
    std::string shown = layer.empty() ? "(unprefixed)" : layer;
    if (in_layer.empty()) {
        error = format("has no layer '{}' (layers: {}); pass --denoise:{}=NAME", shown,
                       layers_present(spec), modifier);
        return false;
    }
    if (in_layer.size() != suffixes.size()) {
        std::vector<std::string> present;
        for (int c : in_layer)
            present.push_back(spec.channelnames[c]);
        error =
            format("layer '{}' has {} channel(s) ({}) but --denoise needs {} ({}); pass "
                   "--denoise:{}=NAME naming a {}-channel layer",
                   shown, in_layer.size(), Strutil::join(present, ", "), suffixes.size(),
                   Strutil::join(suffixes, ","), modifier, suffixes.size());
        return false;
    }
    channels = in_layer; // same count, other names (e.g. lower case): file order
    return true;
}

} // namespace gk
