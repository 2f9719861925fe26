#include "denoise/denoise_op.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <set>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include "common/progress.h"

namespace gk {

using namespace OIIO;
using Strutil::fmt::format;

namespace {

// The layers --denoise reads, as channel indices into the (flat) input.
struct LayerChannels {
    std::vector<int> color, direct, indirect, mask, gradient;
};

// The chosen filter, the bilateral that handles mask < 1, and their values.
struct FilterSetup {
    const FilterPlugin* chosen    = nullptr;
    const FilterPlugin* bilateral = nullptr;
    std::vector<double> chosen_values, bilateral_values;
    int radius = -1; // -1: the chosen filter has no radius parameter
};

// Interleaved float planes of one ROI, as the plugins want them.
struct Planes {
    int width = 0, height = 0;
    size_t pixels() const { return size_t(width) * size_t(height); }
};

std::string image_label(const ImageBuf& src)
{
    return src.name().empty() ? std::string("the input image")
                              : format("input '{}'", src.name());
}

std::string layer_of(const std::string& channel)
{
    size_t dot = channel.rfind('.');
    return dot == std::string::npos ? std::string() : channel.substr(0, dot);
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

bool locate_layers(const ImageSpec& spec, const DenoiseLayers& names, LayerChannels& out,
                   std::string& error)
{
    const std::vector<std::string> rgb = {"R", "G", "B"};
    if (!find_layer(spec, names.color, rgb, "color", out.color, error) ||
        !find_layer(spec, names.direct, rgb, "direct", out.direct, error) ||
        !find_layer(spec, names.indirect, rgb, "indirect", out.indirect, error) ||
        !find_layer(spec, names.mask, {"Y"}, "mask", out.mask, error) ||
        !find_layer(spec, names.gradient, {"X", "Y", "Z"}, "gradient", out.gradient,
                    error))
        return false;
    // Alpha is passed through untouched; a renamed alpha must at least exist.
    if (names.alpha != "A" && spec.channelindex(names.alpha) < 0) {
        error =
            format("has no alpha channel '{}' (channels: {}); pass --denoise:alpha=NAME",
                   names.alpha, Strutil::join(spec.channelnames, ", "));
        return false;
    }
    return true;
}

int radius_of(const FilterPlugin& plugin, const std::vector<double>& values)
{
    const gkd_filter_plugin& desc = plugin.descriptor();
    for (int i = 0; i < desc.num_params; ++i)
        if (std::string(desc.params[i].name) == "radius") return int(values[i]);
    return -1;
}

bool setup_filters(const DenoiseParams& params, FilterSetup& setup, std::string& error)
{
    setup.chosen = params.plugins->find(params.filter, error);
    if (!setup.chosen ||
        !setup.chosen->resolve_params(params.filter_params, setup.chosen_values, error))
        return false;
    setup.radius = radius_of(*setup.chosen, setup.chosen_values);
    if (params.filter == "bilateral") {
        setup.bilateral        = setup.chosen;
        setup.bilateral_values = setup.chosen_values;
        return true;
    }
    // Outside the medium the paper uses the bilateral with its own defaults
    // (sigma_d 2, sigma_l 20) and the same window as the chosen filter.
    ParamStrings fallback;
    if (setup.radius >= 0) fallback["radius"] = std::to_string(setup.radius);
    setup.bilateral = params.plugins->find("bilateral", error);
    return setup.bilateral &&
           setup.bilateral->resolve_params(fallback, setup.bilateral_values, error);
}

std::string describe_params(const FilterPlugin& plugin, const std::vector<double>& values)
{
    const gkd_filter_plugin& desc = plugin.descriptor();
    std::vector<std::string> parts;
    for (int i = 0; i < desc.num_params; ++i)
        parts.push_back(format("{}={}", desc.params[i].name, values[i]));
    return Strutil::join(parts, " ");
}

bool check_window(const FilterSetup& setup, const ROI& roi, std::string& error)
{
    int window = 2 * setup.radius + 1;
    if (setup.radius < 0 || (window <= roi.width() && window <= roi.height()))
        return true;
    error = format("window {}x{} (radius={}) is larger than the {}x{} image; pass "
                   "--denoise:radius=N with 2N+1 <= {}",
                   window, window, setup.radius, roi.width(), roi.height(),
                   std::min(roi.width(), roi.height()));
    return false;
}

void write_channels(ImageBuf& buf, ROI roi, const std::vector<int>& channels,
                    const float* data)
{
    const int n = int(channels.size());
    for (int k = 0; k < n; ++k) {
        ROI one     = roi;
        one.chbegin = channels[k];
        one.chend   = channels[k] + 1;
        buf.set_pixels(one, TypeFloat, data + k, n * sizeof(float),
                       n * sizeof(float) * roi.width());
    }
}

void sanitise_mask(std::vector<float>& mask)
{
    for (float& m : mask)
        m = std::isfinite(m) ? std::clamp(m, 0.0f, 1.0f) : 0.0f;
}

bool run_filter(const FilterPlugin& plugin, const std::vector<double>& values,
                const Planes& planes, const std::vector<float>& lab,
                const std::vector<float>& gradient, int nthreads, std::vector<float>& rgb,
                const DenoiseParams& params, const std::string& space,
                const std::string& xyz_space, std::string& error)
{
    rgb.assign(lab.size(), 0.0f);
    const float* grad = plugin.descriptor().needs_gradient ? gradient.data() : nullptr;
    if (!plugin.run(planes.width, planes.height, lab.data(), grad, rgb.data(), values,
                    nthreads, error)) {
        error = format("filter '{}' failed: {}", plugin.name(), error);
        return false;
    }
    return lab_to_rgb(*params.color, space, xyz_space, rgb.data(), planes.width,
                      planes.height, error);
}

// result = m * chosen + (1 - m) * bilateral, in the image's (linear) colour
// space: the mask is the fraction of camera samples that saw the medium, so
// the pixel is a linear mix of both kinds of light, not a mix of L*a*b*.
void blend(std::vector<float>& chosen, const std::vector<float>& bilateral,
           const std::vector<float>& mask)
{
    parallel_for(size_t(0), mask.size(), [&](size_t i) {
        for (int c = 0; c < 3; ++c) {
            float& out = chosen[3 * i + c];
            out        = mask[i] * out + (1.0f - mask[i]) * bilateral[3 * i + c];
        }
    });
}

// Output channel indices for "<indirect>_denoised.{R,G,B}": existing ones are
// overwritten (denoising a denoised file), missing ones appended.
bool add_denoised_layer(ImageBuf& out, const ImageBuf& in, const DenoiseLayers& names,
                        std::vector<int>& denoised, int nthreads, std::string& error)
{
    const ImageSpec& spec = in.spec();
    std::string layer =
        (names.indirect.empty() ? "indirect" : names.indirect) + kDenoisedSuffix;
    std::vector<int> order(spec.nchannels);
    std::iota(order.begin(), order.end(), 0);
    std::vector<std::string> channel_names = spec.channelnames;
    for (const char* suffix : {"R", "G", "B"}) {
        std::string name = layer_channel(layer, suffix);
        int index        = spec.channelindex(name);
        if (index < 0) {
            index = int(order.size());
            order.push_back(-1);
            channel_names.push_back(name);
        }
        denoised.push_back(index);
    }
    if (!ImageBufAlgo::channels(out, in, int(order.size()), order, {}, channel_names,
                                false, nthreads)) {
        error = out.geterror();
        return false;
    }
    return true;
}

} // namespace

std::string layer_channel(const std::string& layer, const std::string& suffix)
{
    return layer.empty() ? suffix : layer + "." + suffix;
}

// The channels need not be adjacent in the file, so each is read with a stride.
std::vector<float> read_channels(const ImageBuf& buf, ROI roi,
                                 const std::vector<int>& channels)
{
    const int n = int(channels.size());
    std::vector<float> data(size_t(roi.npixels()) * n);
    for (int k = 0; k < n; ++k) {
        ROI one     = roi;
        one.chbegin = channels[k];
        one.chend   = channels[k] + 1;
        buf.get_pixels(one, TypeFloat, data.data() + k, n * sizeof(float),
                       n * sizeof(float) * roi.width());
    }
    return data;
}

bool find_layer(const ImageSpec& spec, const std::string& layer,
                const std::vector<std::string>& suffixes, const std::string& modifier,
                std::vector<int>& channels, std::string& error)
{
    channels.clear();
    for (const std::string& suffix : suffixes)
        channels.push_back(spec.channelindex(layer_channel(layer, suffix)));
    if (std::find(channels.begin(), channels.end(), -1) == channels.end()) return true;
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

bool denoise(ImageBuf& dst, const ImageBuf& src, const DenoiseParams& params, ROI roi,
             int nthreads)
{
    const std::string label = image_label(src);
    auto fail               = [&](const std::string& message) {
        dst.errorfmt("{} {}", label, message);
        return false;
    };
    auto fail_plain = [&](const std::string& message) {
        dst.errorfmt("{}", message);
        return false;
    };
    if (!params.plugins || !params.color)
        return fail_plain("denoise: no plugin registry or colour config given");

    ImageBuf flat;
    const ImageBuf* in = &src;
    if (src.deep()) {
        if (!ImageBufAlgo::flatten(flat, src, {}, nthreads))
            return fail(format("cannot be flattened: {}", flat.geterror()));
        in = &flat;
    }
    const ImageSpec& spec = in->spec();
    if (!roi.defined()) roi = in->roi();
    roi.chbegin = 0;
    roi.chend   = spec.nchannels;

    std::string error, space, xyz_space;
    LayerChannels layers;
    FilterSetup filters;
    if (!locate_layers(spec, params.layers, layers, error)) return fail(error);
    if (!setup_filters(params, filters, error) || !check_window(filters, roi, error) ||
        !params.color->image_colorspace(params.colorspace,
                                        spec.get_string_attribute("oiio:ColorSpace"),
                                        space, error) ||
        !params.color->xyz_colorspace(params.xyz, xyz_space, error))
        return fail_plain(error);

    ProgressBar progress("gkdenoise: denoising", 5, params.progress);
    Planes planes{roi.width(), roi.height()};
    std::vector<float> indirect = read_channels(*in, roi, layers.indirect);
    std::vector<float> mask     = read_channels(*in, roi, layers.mask);
    std::vector<float> gradient = read_channels(*in, roi, layers.gradient);
    NonFiniteReport bad = repair_nonfinite(indirect.data(), planes.width, planes.height,
                                           roi.xbegin, roi.ybegin);
    if (bad.count && params.warn)
        params.warn(
            format("{}: {} non-finite pixel(s) in layer '{}' (first at x={}, y={}); "
                   "each replaced by the mean of its finite 3x3 neighbours (0 if "
                   "none) before filtering",
                   label, bad.count, params.layers.indirect, bad.first_x, bad.first_y));
    sanitise_mask(mask); // the plugin host normalises the gradient
    std::vector<float> lab = indirect;
    if (!rgb_to_lab(*params.color, space, xyz_space, lab.data(), planes.width,
                    planes.height, error))
        return fail_plain(error);
    progress.advance();

    // Each filter runs only if some pixel needs it.
    bool any_medium =
        std::any_of(mask.begin(), mask.end(), [](float m) { return m > 0; });
    bool any_empty = std::any_of(mask.begin(), mask.end(), [](float m) { return m < 1; });
    if (filters.chosen == filters.bilateral) { // filter=bilateral: one run for all
        any_medium = true;
        any_empty  = false;
    }
    std::vector<float> filtered, fallback;
    if (any_medium &&
        !run_filter(*filters.chosen, filters.chosen_values, planes, lab, gradient,
                    nthreads, filtered, params, space, xyz_space, error))
        return fail_plain(error);
    progress.advance(2);
    if (any_empty &&
        !run_filter(*filters.bilateral, filters.bilateral_values, planes, lab, gradient,
                    nthreads, fallback, params, space, xyz_space, error))
        return fail_plain(error);
    progress.advance();
    if (!any_medium)
        filtered.swap(fallback);
    else if (any_empty)
        blend(filtered, fallback, mask);

    ImageBuf out;
    std::vector<int> denoised;
    if (!add_denoised_layer(out, *in, params.layers, denoised, nthreads, error))
        return fail_plain(error);
    if (roi != in->roi()) // outside the ROI the "denoised" layer is the input
        write_channels(out, in->roi(), denoised,
                       read_channels(*in, in->roi(), layers.indirect).data());
    write_channels(out, roi, denoised, filtered.data());
    std::vector<float> beauty = read_channels(*in, roi, layers.direct);
    for (size_t i = 0; i < beauty.size(); ++i)
        beauty[i] += filtered[i];
    write_channels(out, roi, layers.color, beauty.data());

    ImageSpec& meta = out.specmod();
    meta.attribute("gkdenoise:filter", filters.chosen->name());
    meta.attribute("gkdenoise:params",
                   describe_params(*filters.chosen, filters.chosen_values));
    meta.attribute("gkdenoise:fallback",
                   format("bilateral {}",
                          describe_params(*filters.bilateral, filters.bilateral_values)));
    meta.attribute("gkdenoise:colorspace", space);
    progress.advance();
    progress.finish();
    dst.swap(out);
    return true;
}

ImageBuf denoise(const ImageBuf& src, const DenoiseParams& params, ROI roi, int nthreads)
{
    ImageBuf result;
    if (!denoise(result, src, params, roi, nthreads) && !result.has_error())
        result.errorfmt("denoise failed");
    return result;
}

} // namespace gk
