// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/half_buffers.h"

#include <algorithm>
#include <numeric>

#include <OpenImageIO/imagebufalgo.h>

#include "common/parallel_chunks.h"
#include "denoise/layer_lookup.h"

namespace gk {

using namespace OIIO;

namespace {

/// (2r+1)^2 box mean of one interleaved 3-channel plane, clamped at the edges.
std::vector<float> box_mean(const std::vector<float>& v, int w, int h, int r)
{
    std::vector<float> rows(v.size()), out(v.size());
    parallel_each(0, h, [&](int64_t y) {
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                double sum = 0;
                int n      = 0;
                for (int k = std::max(0, x - r); k <= std::min(w - 1, x + r); ++k, ++n)
                    sum += v[3 * (size_t(y) * w + k) + c];
                rows[3 * (size_t(y) * w + x) + c] = float(sum / n);
            }
    });
    parallel_each(0, h, [&](int64_t y) {
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                double sum = 0;
                int n      = 0;
                for (int k = std::max(0, int(y) - r); k <= std::min(h - 1, int(y) + r);
                     ++k, ++n)
                    sum += rows[3 * (size_t(k) * w + x) + c];
                out[3 * (size_t(y) * w + x) + c] = float(sum / n);
            }
    });
    return out;
}

/// A data window as OpenEXR prints it: (xmin, ymin) - (xmax, ymax).
std::string data_window(const ImageSpec& spec)
{
    return Strutil::fmt::format("({}, {}) - ({}, {})", spec.x, spec.y,
                                spec.x + spec.width - 1, spec.y + spec.height - 1);
}

bool same_layout(const ImageBuf& a, const ImageBuf& b, const std::string& name_a,
                 const std::string& name_b, std::string& error)
{
    const ImageSpec &sa = a.spec(), &sb = b.spec();
    if (a.deep() || b.deep())
        error = "takes flat renders; --flatten deep ones first";
    else if (sa.x != sb.x || sa.y != sb.y || sa.width != sb.width ||
             sa.height != sb.height)
        error = Strutil::fmt::format("'{}' has the data window {} but '{}' {}: two "
                                     "renders of one frame have the same data window",
                                     name_a, data_window(sa), name_b, data_window(sb));
    else if (sa.channelnames != sb.channelnames)
        error = Strutil::fmt::format("'{}' and '{}' have different channels: two renders "
                                     "of one frame have the same passes",
                                     name_a, name_b);
    return error.empty();
}

} // namespace

std::vector<float> variance_of_mean(const std::vector<float>& a,
                                    const std::vector<float>& b, int width, int height,
                                    int radius)
{
    std::vector<float> spread(a.size());
    for (size_t i = 0; i < a.size(); ++i) {
        const float d = 0.5f * (a[i] - b[i]);
        spread[i]     = d * d;
    }
    return box_mean(spread, width, height, radius);
}

std::string variance_layer_of(const std::string& base)
{
    return base == "beauty" ? "variance" : base + "_variance";
}

bool merge_halves(ImageBuf& dst, const ImageBuf& a, const ImageBuf& b,
                  const HalvesParams& params, int nthreads)
{
    std::string error;
    auto fail = [&](const std::string& message) {
        dst.errorfmt("{}", message);
        return false;
    };
    const std::string name_a =
        params.name_a.empty() ? std::string(a.name()) : params.name_a;
    const std::string name_b =
        params.name_b.empty() ? std::string(b.name()) : params.name_b;
    if (!same_layout(a, b, name_a, name_b, error)) return fail(error);
    ImageBuf mean = ImageBufAlgo::add(a, b, {}, nthreads);
    mean          = ImageBufAlgo::mul(mean, 0.5f, {}, nthreads);
    if (mean.has_error()) return fail(mean.geterror());
    mean.specmod().extra_attribs = a.spec().extra_attribs;
    const ImageSpec& spec        = a.spec();
    const int w = spec.width, h = spec.height;
    std::vector<std::string> names;
    std::vector<std::vector<float>> planes;
    bool any_difference = false;
    for (const HalvedLayer& layer : params.layers) {
        // The light layers are optional (a render may have the colour only).
        if (layer.base != "beauty" && !has_layer(spec, layer.file_layer)) continue;
        std::vector<int> channels;
        const std::string modifier = layer.base == "beauty" ? "color" : layer.base;
        if (!find_layer(spec, layer.file_layer, {"R", "G", "B"}, modifier, channels,
                        error))
            return fail(Strutil::replace(error, "--denoise:", "--halves:", true));
        for (const std::string& half :
             {layer.base + "_a", layer.base + "_b", variance_layer_of(layer.base)})
            if (has_layer(spec, half))
                return fail(Strutil::fmt::format(
                    "'{}' already has a layer '{}': it has half buffers of its own",
                    name_a, half));
        std::vector<float> va = read_channels(a, a.roi(), channels);
        std::vector<float> vb = read_channels(b, b.roi(), channels);
        any_difference |= va != vb;
        std::vector<float> variance =
            variance_of_mean(va, vb, w, h, params.variance_radius);
        planes.push_back(std::move(va));
        planes.push_back(std::move(vb));
        planes.push_back(std::move(variance));
        for (const std::string& half :
             {layer.base + "_a", layer.base + "_b", variance_layer_of(layer.base)})
            names.push_back(half);
    }
    if (!params.layers.empty() && !any_difference)
        return fail(Strutil::fmt::format(
            "'{}' and '{}' are the same render: the halves must come from different "
            "seeds (Cycles: Render Properties > Sampling > Seed)",
            name_a, name_b));
    // Append the halves as new float layers after every channel of the mean.
    ImageSpec added(w, h, int(names.size() * 3), TypeFloat);
    added.x = spec.x, added.y = spec.y;
    added.set_roi_full(spec.roi_full()); // else channel_append widens the display window
    added.channelnames.clear();
    for (const std::string& name : names)
        for (const char* c : {"R", "G", "B"})
            added.channelnames.push_back(name + "." + c);
    ImageBuf halves(added);
    std::vector<int> three(3);
    for (size_t k = 0; k < planes.size(); ++k) {
        std::iota(three.begin(), three.end(), int(3 * k));
        write_channels(halves, halves.roi(), three, planes[k].data());
    }
    if (!ImageBufAlgo::channel_append(dst, mean, halves, {}, nthreads)) return false;
    dst.specmod().extra_attribs = a.spec().extra_attribs;
    dst.specmod().attribute("gkdenoise:halves",
                            Strutil::fmt::format("{} | {}", name_a, name_b));
    return true;
}

} // namespace gk
