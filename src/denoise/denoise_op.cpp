#include "denoise/denoise_op.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <set>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/parallel.h>
#include <OpenImageIO/strutil.h>

#include "common/aov_layers.h"
#include "common/progress.h"

namespace gk {

using namespace OIIO;
using Strutil::fmt::format;

namespace {

// The chosen filter, the bilateral that handles mask < 1 for a filter that
// covers only the medium, and their values.
struct FilterSetup {
    const FilterPlugin* chosen    = nullptr;
    const FilterPlugin* bilateral = nullptr; // null: the chosen covers every pixel
    std::vector<double> chosen_values, bilateral_values;
    int radius = -1; // -1: the chosen filter has no radius parameter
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

/// The channel suffixes of a plugin layer name: from the AOV list where it
/// names a layer there (indirect_lab is the indirect layer).
std::vector<std::string> layer_suffixes(const std::string& plugin_layer)
{
    const std::string name = plugin_layer == "indirect_lab" ? "indirect" : plugin_layer;
    for (const AovLayer& layer : aov_layers())
        if (name == layer.name) return {layer.channels.begin(), layer.channels.end()};
    return {"R", "G", "B"};
}

/// Whether any channel of `spec` belongs to `layer`.
bool has_layer(const ImageSpec& spec, const std::string& layer)
{
    return std::any_of(spec.channelnames.begin(), spec.channelnames.end(),
                       [&](const std::string& c) { return layer_of(c) == layer; });
}

/// Where each plugin layer, the colour and alpha are in the (flat) input.
struct LayerChannels {
    std::vector<int> color;
    std::map<std::string, std::vector<int>> layers; // plugin layer name -> channels
};

/// The plugin layers the run needs: what the chosen filter reads, the light
/// layers the beauty is rebuilt from, and the mask if a fallback blends.
std::vector<std::pair<std::string, bool>> needed_layers(const FilterSetup& setup)
{
    std::vector<std::pair<std::string, bool>> needed; // name, required
    auto add = [&](const std::string& name, bool required) {
        for (auto& [n, r] : needed)
            if (n == name) {
                r = r || required;
                return;
            }
        needed.emplace_back(name, required);
    };
    for (const gkd_layer_desc& l : setup.chosen->inputs())
        add(l.name, !(l.flags & GKD_LAYER_OPTIONAL));
    add("direct", true);
    add("indirect", true);
    if (setup.bilateral) add("mask", true);
    return needed;
}

/// Finds every needed layer; all that are missing are named in one error.
bool locate_layers(const ImageSpec& spec, const DenoiseParams& params,
                   const FilterSetup& setup, LayerChannels& out, std::string& error)
{
    std::vector<std::string> problems, absent, modifiers;
    std::string problem;
    if (!find_layer(spec, params.layers.color, {"R", "G", "B"}, "color", out.color,
                    problem))
        problems.push_back(problem);
    for (const auto& [name, required] : needed_layers(setup)) {
        const std::string file_layer = params.layers.file_layer(name);
        const std::string modifier   = name == "indirect_lab" ? "indirect" : name;
        std::vector<int> channels;
        if (find_layer(spec, file_layer, layer_suffixes(name), modifier, channels,
                       problem))
            out.layers[name] = channels;
        else if (required && has_layer(spec, file_layer))
            problems.push_back(problem); // there, but with the wrong channels
        else if (required) {
            absent.push_back("'" + (file_layer.empty() ? "(unprefixed)" : file_layer) +
                             "'");
            modifiers.push_back("--denoise:" + modifier + "=NAME");
        }
    }
    if (!absent.empty())
        problems.insert(problems.begin(),
                        format("has no layer {} (layers: {}); pass {}",
                               Strutil::join(absent, ", "), layers_present(spec),
                               Strutil::join(modifiers, ", ")));
    // Alpha is passed through untouched; a renamed alpha must at least exist.
    if (params.layers.alpha != "A" && spec.channelindex(params.layers.alpha) < 0)
        problems.push_back(
            format("has no alpha channel '{}' (channels: {}); pass --denoise:alpha=NAME",
                   params.layers.alpha, Strutil::join(spec.channelnames, ", ")));
    if (problems.empty()) return true;
    error = Strutil::join(problems, "; and ");
    return false;
}

int radius_of(const FilterPlugin& plugin, const std::vector<double>& values)
{
    for (size_t i = 0; i < plugin.params().size(); ++i)
        if (std::string(plugin.params()[i].name) == "radius") return int(values[i]);
    return -1;
}

bool declares(const FilterPlugin& plugin, const std::string& param)
{
    return std::any_of(plugin.params().begin(), plugin.params().end(),
                       [&](const gkd_param_desc& p) { return param == p.name; });
}

/// Why the default filter cannot denoise this input well, or "" if it can:
/// layers it needs are missing, or there are too few samples for two halves.
std::string default_filter_unusable(const ImageSpec& spec, const DenoiseParams& params,
                                    const FilterPlugin& preferred)
{
    std::vector<std::string> missing;
    std::string error;
    for (const gkd_layer_desc& l : preferred.inputs()) {
        std::vector<int> channels;
        if (!(l.flags & GKD_LAYER_OPTIONAL) &&
            !find_layer(spec, params.layers.file_layer(l.name), layer_suffixes(l.name),
                        l.name, channels, error))
            missing.push_back(params.layers.file_layer(l.name));
    }
    if (!missing.empty())
        return format("has no layer {} (written by gkrender)",
                      Strutil::join(missing, ", "));
    // One sample per pixel leaves one half empty and no variance to weigh by.
    const int spp = spec.get_int_attribute("gkrender:spp", 0);
    if (spp == 1) return "was rendered with 1 sample per pixel (gkrender:spp)";
    return "";
}

/// The filter to run: the one asked for; else the default, unless the input
/// does not suit it or parameters only the fallback declares were given, in
/// which case the fallback, with a warning that says why.
std::string filter_name(const ImageSpec& spec, const DenoiseParams& params,
                        const std::string& label)
{
    if (!params.filter.empty()) return params.filter;
    std::string error;
    const FilterPlugin* preferred = params.plugins->find(kDefaultFilter, error);
    const FilterPlugin* fallback  = params.plugins->find(kFallbackFilter, error);
    if (!preferred || !fallback) return kDefaultFilter;
    bool default_only = false, fallback_only = false;
    std::string fallback_param;
    for (const auto& [name, value] : params.filter_params) {
        default_only |= declares(*preferred, name) && !declares(*fallback, name);
        if (!declares(*preferred, name) && declares(*fallback, name)) {
            fallback_only  = true;
            fallback_param = name;
        }
    }
    // Parameters meant for one of them decide (the command line has checked
    // that each belongs to one); with both kinds the default reports the rest.
    if (default_only) return kDefaultFilter;
    std::string why = fallback_only
                          ? format("'{}' is a parameter of {}, not of {}", fallback_param,
                                   kFallbackFilter, kDefaultFilter)
                          : default_filter_unusable(spec, params, *preferred);
    if (why.empty()) return kDefaultFilter;
    if (!fallback_only) why = label + " " + why;
    if (params.warn)
        params.warn(format("{}; denoising with filter={} instead of the default {}", why,
                           kFallbackFilter, kDefaultFilter));
    return kFallbackFilter;
}

bool setup_filters(const DenoiseParams& params, const std::string& filter,
                   FilterSetup& setup, std::string& error)
{
    setup.chosen = params.plugins->find(filter, error);
    if (!setup.chosen ||
        !setup.chosen->resolve_params(params.filter_params, setup.chosen_values, error))
        return false;
    setup.radius = radius_of(*setup.chosen, setup.chosen_values);
    // filter=bilateral, or a filter that covers every pixel itself: one run.
    if (!setup.chosen->medium_only() || filter == "bilateral") return true;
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
    std::vector<std::string> parts;
    for (size_t i = 0; i < plugin.params().size(); ++i)
        parts.push_back(format("{}={}", plugin.params()[i].name, values[i]));
    return Strutil::join(parts, " ");
}

/// The paper's filters refuse a window larger than the image; the others
/// clip their windows (as the volume filter's help says).
bool check_window(const FilterSetup& setup, const ROI& roi, std::string& error)
{
    int window = 2 * setup.radius + 1;
    if (setup.radius < 0 || !setup.chosen->medium_only() ||
        (window <= roi.width() && window <= roi.height()))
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

/// What a run works on: the layers read from the input, in linear RGB or as
/// data, over the ROI.
struct Inputs {
    int width = 0, height = 0;
    std::map<std::string, std::vector<float>> layers;
    const std::vector<float>& at(const std::string& name) const
    {
        return layers.at(name);
    }
};

bool read_inputs(const ImageBuf& in, const ROI& roi, const LayerChannels& channels,
                 const DenoiseParams& params, const std::string& label, Inputs& out)
{
    out.width  = roi.width();
    out.height = roi.height();
    for (const auto& [name, idx] : channels.layers) {
        if (name == "indirect_lab") continue; // made from "indirect" below
        std::vector<float> data = read_channels(in, roi, idx);
        if (idx.size() == 3) {
            NonFiniteReport bad = repair_nonfinite(data.data(), out.width, out.height,
                                                   roi.xbegin, roi.ybegin);
            if (bad.count && params.warn)
                params.warn(format(
                    "{}: {} non-finite pixel(s) in layer '{}' (first at x={}, y={}); "
                    "each replaced by the mean of its finite 3x3 neighbours (0 if "
                    "none) before filtering",
                    label, bad.count, params.layers.file_layer(name), bad.first_x,
                    bad.first_y));
        }
        if (name == "mask") sanitise_mask(data);
        out.layers[name] = std::move(data);
    }
    return true;
}

/// Runs `plugin` on `inputs`. A filter of Lab gets the indirect light in Lab
/// and its result is brought back to linear; the result is, per light layer
/// it filtered ("direct", "indirect"), that layer in linear RGB.
bool run_filter(const FilterPlugin& plugin, const std::vector<double>& values,
                const Inputs& inputs, const DenoiseParams& params,
                const std::string& space, const std::string& xyz_space, int nthreads,
                std::map<std::string, std::vector<float>>& results, std::string& error,
                const CancelCheck& progress = {})
{
    const size_t n = size_t(inputs.width) * inputs.height;
    LayerImages layers;
    std::vector<float> lab;
    if (plugin.reads("indirect_lab")) {
        lab = inputs.at("indirect");
        if (!rgb_to_lab(*params.color, space, xyz_space, lab.data(), inputs.width,
                        inputs.height, error))
            return false;
        layers.inputs["indirect_lab"] = lab.data();
    }
    for (const auto& [name, data] : inputs.layers)
        layers.inputs[name] = data.data();
    for (const gkd_layer_desc& l : plugin.outputs()) {
        const std::string light =
            std::string(l.name) == "indirect_lab" ? "indirect" : l.name;
        results[light].assign(n * 3, 0.0f);
        layers.outputs[l.name] = results[light].data();
    }
    if (!plugin.run(inputs.width, inputs.height, layers, values, nthreads, error,
                    progress)) {
        error = format("filter '{}' failed: {}", plugin.name(), error);
        return false;
    }
    if (plugin.writes("indirect_lab") &&
        !lab_to_rgb(*params.color, space, xyz_space, results["indirect"].data(),
                    inputs.width, inputs.height, error))
        return false;
    return true;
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

// Output channel indices for "<layer>_denoised.{R,G,B}" of each filtered
// light layer: existing ones are overwritten (denoising a denoised file),
// missing ones appended.
bool add_denoised_layers(ImageBuf& out, const ImageBuf& in,
                         const std::vector<std::string>& layers,
                         std::vector<std::vector<int>>& denoised, int nthreads,
                         std::string& error)
{
    const ImageSpec& spec = in.spec();
    std::vector<int> order(spec.nchannels);
    std::iota(order.begin(), order.end(), 0);
    std::vector<std::string> channel_names = spec.channelnames;
    for (const std::string& layer : layers) {
        denoised.emplace_back();
        for (const char* suffix : {"R", "G", "B"}) {
            std::string name = layer_channel(layer + kDenoisedSuffix, suffix);
            int index        = spec.channelindex(name);
            if (index < 0) {
                index = int(order.size());
                order.push_back(-1);
                channel_names.push_back(name);
            }
            denoised.back().push_back(index);
        }
    }
    if (!ImageBufAlgo::channels(out, in, int(order.size()), order, {}, channel_names,
                                false, nthreads)) {
        error = out.geterror();
        return false;
    }
    return true;
}

/// The chosen filter where it applies and, for the paper's filters, the
/// bilateral elsewhere (each runs only if some pixel needs it), blended by
/// the mask: the filtered light layers, by name.
bool filter_frame(const FilterSetup& filters, const Inputs& inputs,
                  const DenoiseParams& params, const std::string& space,
                  const std::string& xyz_space, int nthreads, ProgressBar& progress,
                  std::map<std::string, std::vector<float>>& filtered, std::string& error)
{
    bool any_medium = true, any_empty = false;
    if (filters.bilateral) {
        const std::vector<float>& mask = inputs.at("mask");
        any_medium = std::any_of(mask.begin(), mask.end(), [](float m) { return m > 0; });
        any_empty  = std::any_of(mask.begin(), mask.end(), [](float m) { return m < 1; });
    }
    long long filter_steps            = 0; // of the chosen filter's 80, shown so far
    const CancelCheck filter_progress = [&](double fraction) {
        const long long steps = std::clamp<long long>(std::llround(80 * fraction), 0, 80);
        if (steps > filter_steps) progress.advance(steps - filter_steps);
        filter_steps = std::max(filter_steps, steps);
        return false; // gkdenoise itself never cancels a run
    };
    std::map<std::string, std::vector<float>> fallback;
    if (any_medium &&
        !run_filter(*filters.chosen, filters.chosen_values, inputs, params, space,
                    xyz_space, nthreads, filtered, error, filter_progress))
        return false;
    progress.advance(80 - filter_steps);
    if (any_empty && !run_filter(*filters.bilateral, filters.bilateral_values, inputs,
                                 params, space, xyz_space, nthreads, fallback, error))
        return false;
    progress.advance(10);
    if (!any_medium)
        filtered.swap(fallback);
    else if (any_empty)
        blend(filtered.at("indirect"), fallback.at("indirect"), inputs.at("mask"));
    return true;
}

/// A copy of `in` with "<layer>_denoised" per filtered light layer, and the
/// beauty as the sum of the light layers, filtered where they were.
bool assemble(ImageBuf& out, const ImageBuf& in, const ROI& roi,
              const LayerChannels& channels, const Inputs& inputs,
              const std::map<std::string, std::vector<float>>& filtered,
              const DenoiseParams& params, int nthreads, std::string& error)
{
    const std::vector<std::string> lights = {"direct", "indirect"};
    std::vector<std::string> filtered_lights, file_layers;
    for (const std::string& light : lights)
        if (filtered.count(light)) {
            filtered_lights.push_back(light);
            const std::string layer = params.layers.file_layer(light);
            file_layers.push_back(layer.empty() ? light : layer);
        }
    std::vector<std::vector<int>> denoised;
    if (!add_denoised_layers(out, in, file_layers, denoised, nthreads, error))
        return false;
    for (size_t k = 0; k < filtered_lights.size(); ++k) {
        const std::string& light = filtered_lights[k];
        if (roi != in.roi()) // outside the ROI the "denoised" layer is the input
            write_channels(out, in.roi(), denoised[k],
                           read_channels(in, in.roi(), channels.layers.at(light)).data());
        write_channels(out, roi, denoised[k], filtered.at(light).data());
    }
    std::vector<float> beauty(size_t(roi.npixels()) * 3, 0.0f);
    for (const std::string& light : lights) {
        const std::vector<float>& v =
            filtered.count(light) ? filtered.at(light) : inputs.at(light);
        for (size_t i = 0; i < beauty.size(); ++i)
            beauty[i] += v[i];
    }
    write_channels(out, roi, channels.color, beauty.data());
    return true;
}

void add_denoise_metadata(ImageSpec& meta, const FilterSetup& filters,
                          const std::string& space)
{
    meta.attribute("gkdenoise:filter", filters.chosen->name());
    meta.attribute("gkdenoise:params",
                   describe_params(*filters.chosen, filters.chosen_values));
    if (filters.chosen->medium_only()) {
        const FilterPlugin& fb = filters.bilateral ? *filters.bilateral : *filters.chosen;
        const std::vector<double>& fb_values =
            filters.bilateral ? filters.bilateral_values : filters.chosen_values;
        meta.attribute("gkdenoise:fallback",
                       format("bilateral {}", describe_params(fb, fb_values)));
    }
    meta.attribute("gkdenoise:colorspace", space);
}

} // namespace

std::string DenoiseLayers::file_layer(const std::string& name) const
{
    if (name == "direct") return direct;
    if (name == "indirect" || name == "indirect_lab") return indirect;
    if (name == "mask") return mask;
    if (name == "gradient") return gradient;
    auto it = others.find(name);
    return it == others.end() ? name : it->second;
}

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

    // Locate and validate.
    std::string error, space, xyz_space;
    FilterSetup filters;
    LayerChannels channels;
    if (!setup_filters(params, filter_name(spec, params, label), filters, error))
        return fail_plain(error);
    if (!locate_layers(spec, params, filters, channels, error)) return fail(error);
    if (!check_window(filters, roi, error) ||
        !params.color->image_colorspace(params.colorspace,
                                        spec.get_string_attribute("oiio:ColorSpace"),
                                        space, error) ||
        !params.color->xyz_colorspace(params.xyz, xyz_space, error))
        return fail_plain(error);

    // Steps of the bar: reading 5, the chosen filter 80 (as it reports its
    // own progress), the fallback 10, assembling 5.
    ProgressBar progress("gkdenoise: denoising", 100, params.progress);
    Inputs inputs;
    read_inputs(*in, roi, channels, params, label, inputs);
    progress.advance(5);
    std::map<std::string, std::vector<float>> filtered;
    if (!filter_frame(filters, inputs, params, space, xyz_space, nthreads, progress,
                      filtered, error))
        return fail_plain(error);
    ImageBuf out;
    if (!assemble(out, *in, roi, channels, inputs, filtered, params, nthreads, error))
        return fail_plain(error);
    add_denoise_metadata(out.specmod(), filters, space);
    progress.advance(5);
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
