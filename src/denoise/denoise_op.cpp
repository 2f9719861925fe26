// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/denoise_op.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/timer.h>

#include "common/aov_layers.h"
#include "common/echo.h"
#include "common/memory_reuse.h"
#include "common/parallel_chunks.h"
#include "common/progress.h"
#include "denoise/deep_redistribute.h"
#include "denoise/input_checks.h"
#include "denoise/pixel_repair.h"
#include "denoise/remainder.h"
#include "denoise/renderer_presets.h"
#include "denoise/temporal_window.h"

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
    int radius     = -1;    // -1: the chosen filter has no radius parameter
    bool temporal  = false; // a window of neighbouring frames (frames=K)
    bool remainder = false; // the chosen filter denoises the remainder (remainder.h)
};

/// The layers of the remainder, which the host makes (add_remainder).
bool remainder_layer(const std::string& name)
{
    return Strutil::starts_with(name, "remainder");
}

/// The light layers a run may filter, in the order of their "_denoised" layers.
const std::vector<std::string> kLights = {"direct", "indirect", "remainder"};

/// Whether the frame's renderer leaves the background seen through the
/// medium out of its light layers (Cycles, Arnold, Karma), so that the colour
/// is more than direct + indirect by design.
bool has_remainder(const DenoiseParams& params)
{
    const RendererPreset* preset = find_renderer_preset(params.preset);
    return preset && !preset->lights_hold_background;
}

/// Whether a run with `params` denoises the frame's remainder: the filter
/// reads one, and the frame's renderer leaves the background seen through
/// the medium out of its light layers.
bool denoises_remainder(const DenoiseParams& params, const FilterPlugin& plugin)
{
    return plugin.reads("remainder") && has_remainder(params);
}

std::string image_label(const ImageBuf& src)
{
    return src.name().empty() ? std::string("the input image")
                              : format("input '{}'", src.name());
}

/// The light layer a plugin layer is made from or written back to.
std::string light_of(const std::string& plugin_layer)
{
    return plugin_layer == "indirect_lab" ? "indirect" : plugin_layer;
}

/// The channel suffixes of a plugin layer name: from the AOV list where it
/// names a layer there (indirect_lab is the indirect layer).
std::vector<std::string> layer_suffixes(const std::string& plugin_layer)
{
    const std::string name = light_of(plugin_layer);
    for (const AovLayer& layer : aov_layers())
        if (name == layer.name) return {layer.channels.begin(), layer.channels.end()};
    return {"R", "G", "B"};
}

/// Where each plugin layer, the colour and alpha are in the (flat) input.
struct LayerChannels {
    std::vector<int> color;
    std::map<std::string, std::vector<int>> layers; // plugin layer name -> channels
};

/// The plugin layers the run needs: what the chosen filter reads, the input
/// of each light layer it filters (the beauty is rebuilt as colour - light +
/// filtered light), the mask if a fallback blends, and the direct light if
/// present, to check that the light layers add up to the colour.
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
        if (!remainder_layer(l.name)) add(l.name, !(l.flags & GKD_LAYER_OPTIONAL));
    for (const gkd_layer_desc& l : setup.chosen->outputs())
        if (!remainder_layer(l.name)) add(light_of(l.name), true);
    if (setup.remainder)
        for (const std::string& name : colour_half_layers())
            add(name, false);
    add("indirect", false);
    add("direct", false);
    if (setup.bilateral) add("mask", true);
    if (setup.temporal)
        for (const std::string& name : temporal_guide_layers())
            add(name, true);
    return needed;
}

/// For missing layers (plugin names in `roles`): how the renderer the preset
/// names writes the ones it has, how to make the ones only gkrender has, or
/// the preset whose names the file has.
std::string renderer_hint(const ImageSpec& spec, const DenoiseParams& params,
                          const std::vector<std::string>& roles)
{
    auto missing = [&](std::initializer_list<const char*> names) {
        return std::any_of(names.begin(), names.end(), [&](const char* n) {
            return std::find(roles.begin(), roles.end(), n) != roles.end();
        });
    };
    const RendererPreset* applied = find_renderer_preset(params.preset);
    std::vector<std::string> hints;
    if (applied && std::string(applied->name) != "gkrender") {
        if (missing({"direct", "indirect", "indirect_lab", "mask"}))
            hints.push_back(format("in {}, {}", applied->label, applied->how_to_enable));
        if (missing({"direct_a", "direct_b", "indirect_a", "indirect_b",
                     "direct_variance", "indirect_variance"}))
            hints.push_back("two renders of the frame with different seeds, joined by "
                            "--halves, give the half buffers and variances");
        if (missing({"guide_direct", "guide_indirect", "gradient"}))
            hints.push_back(
                "gkrender --guides-only renders the guides, gradient and mask "
                "for the same VDB and camera (docs/gkdenoise.md)");
        return hints.empty() ? std::string()
                             : format(" (preset={}: {})", applied->name,
                                      Strutil::join(hints, "; "));
    }
    if (const RendererPreset* match = preset_matching_layers(spec))
        return format("; the layers look like a {} render: pass --denoise:preset={}",
                      match->label, match->name);
    return "";
}

/// Finds every needed layer; all that are missing are named in one error.
bool locate_layers(const ImageSpec& spec, const DenoiseParams& params,
                   const FilterSetup& setup, LayerChannels& out, std::string& error)
{
    std::vector<std::string> problems, absent, modifiers, roles;
    std::string problem;
    if (!find_layer(spec, params.layers.color, {"R", "G", "B"}, "color", out.color,
                    problem))
        problems.push_back(problem);
    for (const auto& [name, required] : needed_layers(setup)) {
        const std::string file_layer = params.layers.file_layer(name);
        const std::string modifier   = light_of(name);
        std::vector<int> channels;
        if (find_layer(spec, file_layer, layer_suffixes(name), modifier, channels,
                       problem))
            out.layers[name] = channels;
        else if (required && has_layer(spec, file_layer))
            problems.push_back(problem); // there, but with the wrong channels
        else if (required) {
            // indirect_lab and indirect are one file layer: named once.
            const std::string quoted =
                "'" + (file_layer.empty() ? "(unprefixed)" : file_layer) + "'";
            if (std::find(absent.begin(), absent.end(), quoted) != absent.end()) continue;
            absent.push_back(quoted);
            modifiers.push_back("--denoise:" + modifier + "=NAME");
            roles.push_back(name);
        }
    }
    if (!absent.empty()) {
        std::string hint;
        if (std::find(modifiers.begin(), modifiers.end(), "--denoise:gradient=NAME") !=
            modifiers.end())
            hint = format("; filter={} needs the density gradient gkrender writes, which "
                          "production renders lack: render it with gkrender for the same "
                          "VDB and camera, or use filter={}, which needs none",
                          setup.chosen->name(), kPlainFilter);
        if (std::find(roles.begin(), roles.end(), "motion_prev") != roles.end())
            hint +=
                "; frames= reprojects along the motion layers gkrender writes for the "
                "frames of a shot: render them with gkrender --frames";
        problems.insert(problems.begin(),
                        format("has no layer{} {} (layers: {}); pass {}{}{}",
                               absent.size() > 1 ? "s" : "", Strutil::join(absent, ", "),
                               layers_present(spec), Strutil::join(modifiers, ", "),
                               renderer_hint(spec, params, roles), hint));
    }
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

/// The file layers `plugin` needs that `spec` lacks, the mask included for a
/// filter that covers only the medium.
std::vector<std::string> missing_layers(const ImageSpec& spec,
                                        const DenoiseParams& params,
                                        const FilterPlugin& plugin)
{
    std::vector<std::string> needed, missing;
    for (const gkd_layer_desc& l : plugin.inputs())
        if (!(l.flags & GKD_LAYER_OPTIONAL)) needed.push_back(l.name);
    if (plugin.medium_only()) needed.push_back("mask");
    for (const std::string& name : needed) {
        std::vector<int> channels;
        std::string error;
        const std::string file_layer = params.layers.file_layer(name);
        // A layer with the wrong channels is not missing: the run reports it.
        // indirect_lab is made from indirect: one file layer, named once.
        const std::string quoted = "'" + file_layer + "'";
        if (!find_layer(spec, file_layer, layer_suffixes(name), name, channels, error) &&
            !has_layer(spec, file_layer) &&
            std::find(missing.begin(), missing.end(), quoted) == missing.end())
            missing.push_back(quoted);
    }
    return missing;
}

/// Why the default filter cannot denoise this input well, or "" if it can:
/// layers it needs are missing, or there are too few samples for two halves.
std::string default_filter_unusable(const ImageSpec& spec, const DenoiseParams& params,
                                    const FilterPlugin& preferred)
{
    const std::vector<std::string> missing = missing_layers(spec, params, preferred);
    if (!missing.empty())
        return format("has no layer{} {} (gkrender's noise-free guides: gkrender "
                      "--guides-only renders them for another renderer's frame of the "
                      "same VDB and camera, and with them filter={} denoises this one "
                      "render; docs/interop.md)",
                      missing.size() > 1 ? "s" : "", Strutil::join(missing, ", "),
                      kDefaultFilter);
    // One sample per pixel leaves one half empty and no variance to weigh by.
    const int spp = spec.get_int_attribute("gkrender:spp", 0);
    if (spp == 1) return "was rendered with 1 sample per pixel (gkrender:spp)";
    return "";
}

/// The fallback for an input without gkrender's guides, or, for one without
/// a density gradient or mask either (a production render), the bilateral,
/// which needs neither; the warning says which and why.
std::string usable_fallback(const ImageSpec& spec, const DenoiseParams& params,
                            const FilterPlugin& fallback, const std::string& why,
                            bool fallback_params)
{
    const std::vector<std::string> missing = missing_layers(spec, params, fallback);
    const bool bilateral                   = !missing.empty() && !fallback_params;
    const std::string chosen               = bilateral ? kPlainFilter : kFallbackFilter;
    if (params.warn)
        params.warn(format(
            "{}{}; denoising with filter={} instead of the default {}", why,
            bilateral ? format(", and no layer {} for filter={} (a production render "
                               "has no density gradient or medium mask)",
                               Strutil::join(missing, ", "), kFallbackFilter)
                      : std::string(),
            chosen, kDefaultFilter));
    return chosen;
}

/// The filter to run: the one asked for; else the default, unless the input
/// does not suit it or parameters only the fallback declares were given, in
/// which case a fallback (usable_fallback), with a warning that says why.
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
    return usable_fallback(spec, params, *fallback, why, fallback_only);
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
    if (!setup.chosen->medium_only() || filter == kPlainFilter) return true;
    // Outside the medium the paper uses the bilateral with its own defaults
    // (sigma_d 2, sigma_l 20) and the same window as the chosen filter.
    ParamStrings fallback;
    if (setup.radius >= 0) fallback["radius"] = std::to_string(setup.radius);
    setup.bilateral = params.plugins->find(kPlainFilter, error);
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

void sanitise_mask(std::vector<float>& mask)
{
    for (float& m : mask)
        m = std::isfinite(m) ? std::clamp(m, 0.0f, 1.0f) : 0.0f;
}

/// What a run works on: the colour and the layers read from the input, in
/// linear RGB or as data, over the ROI.
struct Inputs {
    int width = 0, height = 0;
    std::vector<float> color;
    std::map<std::string, std::vector<float>> layers; // plugin layer name -> pixels
    /// "color" and the 3-channel layers that were finite as read, so that
    /// their channels in the frame need no repair when read again.
    std::set<std::string> read_finite;
    /// The frame's channels whose non-finite values were reported when read.
    std::set<int> reported_channels;
    /// Layers already made what the plugins are promised (LayerImages).
    std::set<std::string> conforming;
    const std::vector<float>& at(const std::string& name) const
    {
        return layers.at(name);
    }
    const std::vector<float>* find(const std::string& name) const
    {
        auto it = layers.find(name);
        return it == layers.end() ? nullptr : &it->second;
    }
};

/// A colour or vector layer (3 channels) read over `roi` has its non-finite
/// pixels repaired, with a warning naming `file_layer`. True if it was
/// checked and had none.
bool repair_layer(std::vector<float>& data, size_t channels, const ROI& roi,
                  const std::string& file_layer,
                  const std::function<void(const std::string&)>& warn,
                  const std::string& label)
{
    if (channels != 3) return false;
    NonFiniteReport bad =
        repair_nonfinite(data.data(), roi.width(), roi.height(), roi.xbegin, roi.ybegin);
    if (bad.count && warn)
        warn(format("{}: {} non-finite pixel(s) in layer '{}' (first at x={}, "
                    "y={}); each replaced by the mean of its finite 3x3 "
                    "neighbours (0 if none) before filtering",
                    label, bad.count, file_layer, bad.first_x, bad.first_y));
    return bad.count == 0;
}

/// Whether `role` is gkrender's own layer, which is what its name says by
/// construction; the sanity checks are for layers of other renderers.
bool own_layer(const DenoiseParams& params, const std::string& role)
{
    return params.preset == "gkrender" && !params.layers.given.count(role) &&
           params.layers.file_layer(role) == DenoiseLayers().file_layer(role);
}

/// Warns (through params.warn) about layers that do not look like what they
/// stand for: input_checks.h.
void check_inputs(const Inputs& inputs, const ImageSpec& spec,
                  const LayerChannels& channels, const ROI& roi,
                  const DenoiseParams& params, const std::string& label)
{
    if (!params.warn) return;
    std::vector<std::string> warnings;
    const DenoiseLayers& names = params.layers;
    if (const std::vector<float>* indirect = inputs.find("indirect"))
        warnings.push_back(check_light_split(
            inputs.color, inputs.find("direct"), *indirect, names.direct, names.indirect,
            {roi.width(), roi.xbegin, roi.ybegin}, inputs.find("guide_transmitted"),
            has_remainder(params)));
    const std::vector<float>* mask     = inputs.find("mask");
    const std::vector<float>* gradient = inputs.find("gradient");
    if (mask && gradient && !own_layer(params, "gradient")) {
        std::vector<std::string> gradient_channels;
        for (int c : channels.layers.at("gradient"))
            gradient_channels.push_back(spec.channelnames[c]);
        warnings.push_back(
            check_gradient(*gradient, *mask, gradient_channels, names.gradient));
    }
    for (const std::string& warning : warnings)
        if (!warning.empty()) params.warn(label + ": " + warning);
}

/// Reads the layers `channels` names over `roi`, repairing and checking them;
/// with `remainder`, the frame's light layers leave out the background seen
/// through the medium, and the remainder layers are made from them.
bool read_inputs(const ImageBuf& in, const ROI& roi, const LayerChannels& channels,
                 const DenoiseParams& params, const std::string& label, bool remainder,
                 Inputs& out)
{
    out.width  = roi.width();
    out.height = roi.height();
    // One pass over the frame for every layer: a frame of 49 channels
    // streamed once per layer cost a sixth of a 2K --denoise.
    std::vector<std::string> names;
    std::vector<std::vector<int>> sets = {channels.color};
    for (const auto& [name, idx] : channels.layers)
        if (name != "indirect_lab") { // made from "indirect" (to_lab)
            names.push_back(name);
            sets.push_back(idx);
        }
    std::vector<std::vector<float>> read = read_channel_sets(in, roi, sets);
    out.color                            = std::move(read[0]);
    auto reported                        = [&](const std::vector<int>& set) {
        out.reported_channels.insert(set.begin(), set.end());
    };
    if (repair_layer(out.color, sets[0].size(), roi, params.layers.color, params.warn,
                     label))
        out.read_finite.insert("color");
    else if (sets[0].size() == 3)
        reported(sets[0]);
    for (size_t i = 0; i < names.size(); ++i) {
        const std::string& name      = names[i];
        const std::string file_layer = params.layers.file_layer(name);
        std::vector<float> data      = std::move(read[i + 1]);
        if (repair_layer(data, sets[i + 1].size(), roi, file_layer, params.warn, label))
            out.read_finite.insert(name);
        else if (sets[i + 1].size() == 3)
            reported(sets[i + 1]);
        if (name == "mask") {
            if (std::string problem =
                    check_mask(data, file_layer, own_layer(params, "mask"));
                !problem.empty() && params.warn) {
                params.warn(label + ": " + problem);
                reported(sets[i + 1]);
            }
            sanitise_mask(data);
        }
        out.layers[name] = std::move(data);
    }
    check_inputs(out, in.spec(), channels, roi, params, label);
    if (remainder) add_remainder(out.layers, out.color, out.width, out.height);
    return true;
}

/// The bounding box of the pixels whose mask value `selected` accepts.
template <class Selected>
PixelBox mask_bounds(const std::vector<float>& mask, int width, int height,
                     Selected selected)
{
    PixelBox box{width, height, 0, 0};
    for (int y = 0; y < height; ++y) {
        const float* row = mask.data() + size_t(y) * width;
        int first = 0, last = width - 1;
        while (first < width && !selected(row[first]))
            ++first;
        if (first == width) continue;
        while (!selected(row[last]))
            --last;
        box = {std::min(box.x_begin, first), std::min(box.y_begin, y),
               std::max(box.x_end, last + 1), y + 1};
    }
    return box;
}

/// Where a filter's result is used: a box and, within it, the pixels
/// (LayerImages' used bits; empty: all of the box).
struct FilterRegion {
    PixelBox box;
    PixelBits pixels;
};

/// Runs `plugin` on `inputs`, for the pixels of `region`. A filter of Lab
/// reads "indirect_lab" (to_lab) and its result is brought back to linear;
/// the result is, per light layer it filtered ("direct", "indirect"), that
/// layer in linear RGB, zero where the plugin left it.
bool run_filter(const FilterPlugin& plugin, const std::vector<double>& values,
                const Inputs& inputs, const FilterRegion& region,
                const DenoiseParams& params, const std::string& space,
                const std::string& xyz_space, int nthreads,
                std::map<std::string, std::vector<float>>& results, std::string& error,
                const CancelCheck& progress = {})
{
    const size_t n = size_t(inputs.width) * inputs.height;
    LayerImages layers;
    layers.region     = region.box;
    layers.used       = region.pixels.empty() ? nullptr : region.pixels.data();
    layers.conforming = inputs.conforming;
    for (const auto& [name, data] : inputs.layers)
        layers.inputs[name] = data.data();
    // An optional output only where its light is an input (the remainder).
    std::vector<std::string> wanted;
    for (const gkd_layer_desc& l : plugin.outputs())
        if (!(l.flags & GKD_LAYER_OPTIONAL) || inputs.find(light_of(l.name)))
            wanted.push_back(l.name);
    fault_in_heap(wanted.size() * n * 3 * sizeof(float));
    for (const std::string& name : wanted) {
        const std::string light = light_of(name);
        results[light].assign(n * 3, 0.0f);
        layers.outputs[name] = results[light].data();
    }
    // The inputs are read-only to the plugin, and the next filter and the
    // assembly read them again: those finite before must be finite after.
    std::vector<std::string> finite_inputs;
    for (const auto& [name, data] : inputs.layers)
        if (all_finite(data.data(), data.size())) finite_inputs.push_back(name);
    OIIO::Timer run_time;
    const bool ran = plugin.run(inputs.width, inputs.height, layers, values, nthreads,
                                error, progress);
    if (params.times) params.times->plugin_runs.emplace_back(plugin.name(), run_time());
    if (!ran) {
        error = format("filter '{}' failed: {}", plugin.name(), error);
        return false;
    }
    // Its inputs were finite, so a NaN out is the plugin's bug: refuse to
    // write it rather than spread it into the beauty.
    for (const auto& [light, pixels] : results) {
        if (all_finite(pixels.data(), pixels.size())) continue;
        const auto bad     = std::find_if(pixels.begin(), pixels.end(),
                                          [](float v) { return !std::isfinite(v); });
        const size_t pixel = size_t(bad - pixels.begin()) / 3;
        error = format("filter '{}' ({}) returned {} non-finite value(s) for layer '{}', "
                       "the first at x={}, y={} of the region, from finite inputs; "
                       "nothing was written (a bug in the plugin)",
                       plugin.name(), plugin.path(),
                       std::count_if(pixels.begin(), pixels.end(),
                                     [](float v) { return !std::isfinite(v); }),
                       light, pixel % size_t(inputs.width), pixel / size_t(inputs.width));
        return false;
    }
    for (const std::string& name : finite_inputs) {
        const std::vector<float>& data = inputs.at(name);
        if (all_finite(data.data(), data.size())) continue;
        error = format("filter '{}' ({}) wrote non-finite values into its input layer "
                       "'{}', which it may only read; nothing was written (a bug in the "
                       "plugin)",
                       plugin.name(), plugin.path(), name);
        return false;
    }
    // Only the region's rows: the rest is blended away (or, with no blend,
    // the region is the whole frame).
    const PixelBox& box = region.box;
    if (plugin.writes("indirect_lab")) {
        float* rows = results["indirect"].data() + size_t(box.y_begin) * inputs.width * 3;
        const size_t count = size_t(box.y_end - box.y_begin) * inputs.width * 3;
        if (!lab_to_rgb(*params.color, space, xyz_space, rows, inputs.width,
                        box.y_end - box.y_begin, error))
            return false;
        // Finite Lab far outside any colour (L* = 1e30) converts to Inf or NaN.
        if (!all_finite(rows, count)) {
            const size_t pixel =
                size_t(std::find_if(rows, rows + count,
                                    [](float v) { return !std::isfinite(v); }) -
                       rows) /
                3;
            error =
                format("filter '{}' ({}) returned L*a*b* values that are no colour (they "
                       "convert to non-finite RGB), the first at x={}, y={}; nothing was "
                       "written (a bug in the plugin)",
                       plugin.name(), plugin.path(), pixel % size_t(inputs.width),
                       size_t(box.y_begin) + pixel / size_t(inputs.width));
            return false;
        }
    }
    return true;
}

// result = m * chosen + (1 - m) * bilateral, in the image's (linear) colour
// space: the mask is the fraction of camera samples that saw the medium, so
// the pixel is a linear mix of both kinds of light, not a mix of L*a*b*.
void blend(std::vector<float>& chosen, const std::vector<float>& bilateral,
           const std::vector<float>& mask)
{
    parallel_each(0, int64_t(mask.size()), [&](int64_t i) {
        for (int c = 0; c < 3; ++c) {
            float& out = chosen[3 * i + c];
            out        = mask[i] * out + (1.0f - mask[i]) * bilateral[3 * i + c];
        }
    });
}

/// The channels of `spec` after "<layer>_denoised.{R,G,B}" of each filtered
/// light layer are added: existing ones are overwritten (denoising a
/// denoised file), missing ones appended; `denoised` gets their indices.
std::vector<std::string> with_denoised_channels(const ImageSpec& spec,
                                                const std::vector<std::string>& layers,
                                                std::vector<std::vector<int>>& denoised)
{
    std::vector<std::string> channel_names = spec.channelnames;
    for (const std::string& layer : layers) {
        denoised.emplace_back();
        for (const char* suffix : {"R", "G", "B"}) {
            std::string name = layer_channel(layer + kDenoisedSuffix, suffix);
            int index        = spec.channelindex(name);
            if (index < 0) {
                index = int(channel_names.size());
                channel_names.push_back(name);
            }
            denoised.back().push_back(index);
        }
    }
    return channel_names;
}

/// `out` as `in` with the denoised channels; nothing to do when `out` is
/// `in` and has them all.
bool add_denoised_layers(ImageBuf& out, const ImageBuf& in,
                         const std::vector<std::string>& layers,
                         std::vector<std::vector<int>>& denoised, int nthreads,
                         std::string& error)
{
    const ImageSpec& spec = in.spec();
    const std::vector<std::string> channel_names =
        with_denoised_channels(spec, layers, denoised);
    if (&out == &in && int(channel_names.size()) == spec.nchannels) return true;
    std::vector<int> order(channel_names.size(), -1);
    std::iota(order.begin(), order.begin() + spec.nchannels, 0);
    ImageBuf copy;
    if (!ImageBufAlgo::channels(copy, in, int(order.size()), order, {}, channel_names,
                                false, nthreads)) {
        error = copy.geterror();
        return false;
    }
    out.swap(copy);
    return true;
}

/// The lights whose half buffers and variance `plugin` reads: those the
/// temporal window averages.
std::vector<std::string> window_lights(const FilterPlugin& plugin)
{
    std::set<std::string> reads;
    for (const gkd_layer_desc& l : plugin.inputs())
        reads.insert(l.name);
    std::vector<std::string> lights;
    for (const char* light : {"direct", "indirect"})
        if (reads.count(std::string(light) + "_a") &&
            reads.count(std::string(light) + "_b") &&
            reads.count(std::string(light) + "_variance"))
            lights.push_back(light);
    return lights;
}

/// --denoise:frames=K: each neighbour read like this frame (the same layers,
/// the same size), then the half buffers averaged over the window.
bool average_over_window(const FilterSetup& filters, const ImageSpec& spec,
                         const ROI& roi, const DenoiseParams& params, Inputs& inputs,
                         std::string& error)
{
    std::vector<Inputs> frames;
    for (const auto* side : {&params.earlier, &params.later})
        for (const auto& frame : *side) {
            const std::string label = image_label(*frame);
            ImageBuf flat;
            const ImageBuf* in = frame.get();
            if (frame->deep()) { // as this frame is: its flattened image
                if (!ImageBufAlgo::flatten(flat, *frame)) {
                    error = format("{} cannot be flattened: {}", label, flat.geterror());
                    return false;
                }
                in = &flat;
            }
            if (in->spec().width != spec.width || in->spec().height != spec.height ||
                !in->roi().contains(roi)) {
                auto window = [](const ImageSpec& s) {
                    return format("({}, {}) - ({}, {})", s.x, s.y, s.x + s.width - 1,
                                  s.y + s.height - 1);
                };
                error = format("{} cannot be in this frame's window: its data window is "
                               "{}, this frame's {}",
                               label, window(in->spec()), window(spec));
                return false;
            }
            LayerChannels channels;
            if (!locate_layers(in->spec(), params, filters, channels, error)) {
                error = label + " " + error;
                return false;
            }
            frames.emplace_back();
            read_inputs(*in, roi, channels, params, label, filters.remainder,
                        frames.back());
        }
    std::vector<const FrameLayers*> earlier, later;
    for (size_t i = 0; i < frames.size(); ++i)
        (i < params.earlier.size() ? earlier : later).push_back(&frames[i].layers);
    // The lights whose halves and variance this frame has (a plugin may read
    // them as optional layers).
    std::vector<std::string> lights;
    for (const std::string& light : window_lights(*filters.chosen))
        if (inputs.find(light + "_a") && inputs.find(light + "_b") &&
            inputs.find(light + "_variance"))
            lights.push_back(light);
    const TemporalReport report =
        average_window(inputs.layers, earlier, later, inputs.width, inputs.height,
                       half_buffer_lights(lights));
    if (params.note)
        params.note(format("temporal window: {} before, {} after; {:.1f}% of the "
                           "neighbours' samples kept",
                           earlier.size(), later.size(),
                           100.0 * double(report.samples_kept) /
                               double(std::max(1LL, report.samples_offered))));
    return true;
}

/// Where each filter's result is used: for the paper's filters, the chosen
/// one where mask > 0 and the bilateral where mask < 1; any other filter
/// everywhere. The filters compute only there, with the same result as over
/// the whole frame (GKDENOISE_WHOLE_FRAME=1 runs them whole, to check that).
bool chosen_pixel(float mask)
{
    return mask > 0;
}
bool fallback_pixel(float mask)
{
    return mask < 1;
}

bool whole_frame_requested()
{
    const char* whole_frame = std::getenv("GKDENOISE_WHOLE_FRAME");
    return whole_frame && std::string(whole_frame) == "1";
}

/// The bounding box of the pixels that `used` accepts (empty: the filter
/// does not run).
PixelBox used_box(const Inputs& inputs, bool (*used)(float))
{
    const PixelBox box =
        mask_bounds(inputs.at("mask"), inputs.width, inputs.height, used);
    return whole_frame_requested() && !box.empty()
               ? PixelBox{0, 0, inputs.width, inputs.height}
               : box;
}

/// `box` and the pixels in it that `used` accepts, a bit each: made just
/// before the filter runs and let go of after it, so that the two filters'
/// are never held at once.
FilterRegion used_region(const Inputs& inputs, const PixelBox& box, bool (*used)(float))
{
    FilterRegion region{box, {}};
    if (whole_frame_requested()) return region;
    const std::vector<float>& mask = inputs.at("mask");
    region.pixels = used_pixel_bits(inputs.width, inputs.height, [&](int x, int y) {
        return used(mask[size_t(y) * inputs.width + x]);
    });
    return region;
}

bool read_by_a_filter(const FilterSetup& filters, const std::string& layer)
{
    return filters.chosen->reads(layer) ||
           (filters.bilateral && filters.bilateral->reads(layer));
}

/// "indirect_lab" for the filters of Lab, once for both: converted in place
/// unless a filter also reads the linear "indirect".
bool to_lab(const FilterSetup& filters, const DenoiseParams& params,
            const std::string& space, const std::string& xyz_space, Inputs& inputs,
            std::string& error)
{
    if (!read_by_a_filter(filters, "indirect_lab")) return true;
    auto linear = inputs.layers.find("indirect");
    if (linear == inputs.layers.end()) { // locate_layers requires it
        error = "a filter of Lab was given no indirect layer";
        return false;
    }
    std::vector<float> lab;
    if (read_by_a_filter(filters, "indirect")) {
        lab = linear->second;
    } else {
        lab = std::move(linear->second);
        inputs.layers.erase(linear);
    }
    if (!rgb_to_lab(*params.color, space, xyz_space, lab.data(), inputs.width,
                    inputs.height, error))
        return false;
    inputs.layers["indirect_lab"] = std::move(lab);
    return true;
}

/// The gradient made unit-or-zero in place (read_inputs made it finite),
/// once for every plugin that reads it: each run would otherwise check it
/// and normalise a copy, at 4K a 200 MB plane more while the filter's
/// planes are held.
void normalise_gradient(Inputs& inputs)
{
    auto gradient       = inputs.layers.find("gradient");
    const size_t pixels = size_t(inputs.width) * size_t(inputs.height);
    if (gradient == inputs.layers.end() || gradient->second.size() != 3 * pixels) return;
    normalise_directions(gradient->second.data(), pixels);
    inputs.conforming.insert("gradient");
}

/// Lets go of what no filter reads: the colour and the light layers were
/// checked on reading and are read again by assemble, and at
/// 4K each is 200 MB that the filters would otherwise hold for nothing. The
/// mask stays for the blend.
void release_unread_layers(const FilterSetup& filters, Inputs& inputs)
{
    std::vector<float>().swap(inputs.color);
    // A light's whole layer is not passed where its halves are: a filter that
    // reads both (the volume filter) takes the halves then.
    auto halved = [&](const std::string& name) {
        return (name == "direct" || name == "indirect") && inputs.find(name + "_a") &&
               inputs.find(name + "_b") && inputs.find(name + "_variance");
    };
    for (auto it = inputs.layers.begin(); it != inputs.layers.end();)
        if (it->first != "mask" &&
            (!read_by_a_filter(filters, it->first) || halved(it->first)))
            it = inputs.layers.erase(it);
        else
            ++it;
}

/// The chosen filter where it applies and, for the paper's filters, the
/// bilateral elsewhere (filter_regions), blended by the mask: the filtered
/// light layers, by name.
bool filter_frame(const FilterSetup& filters, const Inputs& inputs,
                  const DenoiseParams& params, const std::string& space,
                  const std::string& xyz_space, int nthreads, ProgressBar& progress,
                  std::map<std::string, std::vector<float>>& filtered, std::string& error)
{
    const PixelBox whole{0, 0, inputs.width, inputs.height};
    const PixelBox medium = filters.bilateral ? used_box(inputs, chosen_pixel) : whole;
    const PixelBox empty =
        filters.bilateral ? used_box(inputs, fallback_pixel) : PixelBox{};
    const bool any_medium = !medium.empty(), any_empty = !empty.empty();
    long long filter_steps            = 0; // of the chosen filter's 80, shown so far
    const CancelCheck filter_progress = [&](double fraction) {
        const long long steps = std::clamp<long long>(std::llround(80 * fraction), 0, 80);
        if (steps > filter_steps) progress.advance(steps - filter_steps);
        filter_steps = std::max(filter_steps, steps);
        return false; // gkdenoise itself never cancels a run
    };
    std::map<std::string, std::vector<float>> fallback;
    if (any_medium &&
        !run_filter(*filters.chosen, filters.chosen_values, inputs,
                    filters.bilateral ? used_region(inputs, medium, chosen_pixel)
                                      : FilterRegion{whole, {}},
                    params, space, xyz_space, nthreads, filtered, error, filter_progress))
        return false;
    progress.advance(80 - filter_steps);
    if (any_empty && !run_filter(*filters.bilateral, filters.bilateral_values, inputs,
                                 used_region(inputs, empty, fallback_pixel), params,
                                 space, xyz_space, nthreads, fallback, error))
        return false;
    progress.advance(10);
    if (!any_medium)
        filtered.swap(fallback);
    else if (any_empty)
        blend(filtered.at("indirect"), fallback.at("indirect"), inputs.at("mask"));
    return true;
}

/// The file layer of each light layer `filtered_lights` names, in the order
/// the "_denoised" layers are added.
std::vector<std::string>
denoised_file_layers(const std::vector<std::string>& filtered_lights,
                     const DenoiseParams& params)
{
    std::vector<std::string> file_layers;
    for (const std::string& light : filtered_lights) {
        const std::string layer = params.layers.file_layer(light);
        file_layers.push_back(layer.empty() ? light : layer);
    }
    return file_layers;
}

/// assemble's usual case in one pass over the frame: in place, float
/// pixels, the whole frame, and the colour and each light layer either held
/// in `inputs` or finite when read_inputs checked them (so that reading them
/// again needs no repair). Per pixel it does what assemble does over the
/// frame, in the same order (the "_denoised" channels are written before
/// the colour and the light are read), so the result is the same, bit for
/// bit; at 2K it saves a read of the frame and a write.
bool assemble_in_one_pass(ImageBuf& frame, const ROI& roi, const LayerChannels& channels,
                          const Inputs& inputs, const std::vector<std::string>& lights,
                          const std::vector<std::vector<int>>& denoised,
                          const std::map<std::string, std::vector<float>>& filtered)
{
    float* pixels = float_pixels(frame);
    if (!pixels || roi != frame.roi() || channels.color.size() != 3 ||
        !inputs.read_finite.count("color"))
        return false;
    struct Light {
        const float* after;  // filtered, interleaved RGB
        const float* kept;   // the linear light as read, or null: in the frame
        const int* channels; // of the linear light in the frame, if not kept
        const int* denoised; // of its "_denoised" channels
    };
    std::vector<Light> parts;
    for (size_t k = 0; k < lights.size(); ++k) {
        const std::vector<float>* kept = inputs.find(lights[k]);
        const auto file                = channels.layers.find(lights[k]);
        const bool in_frame = file != channels.layers.end() && file->second.size() == 3 &&
                              inputs.read_finite.count(lights[k]);
        if (!kept && !in_frame) return false;
        parts.push_back({filtered.at(lights[k]).data(), kept ? kept->data() : nullptr,
                         in_frame ? file->second.data() : nullptr, denoised[k].data()});
    }
    const size_t nc = size_t(frame.nchannels()), npixels = size_t(roi.npixels());
    const int* colour = channels.color.data();
    parallel_chunks(0, int64_t(npixels), [&](int64_t p0, int64_t p1) {
        for (size_t p = size_t(p0); p < size_t(p1); ++p) {
            float* pixel = pixels + p * nc;
            for (const Light& l : parts)
                for (int c = 0; c < 3; ++c)
                    pixel[l.denoised[c]] = l.after[3 * p + c];
            float beauty[3] = {pixel[colour[0]], pixel[colour[1]], pixel[colour[2]]};
            for (const Light& l : parts)
                for (int c = 0; c < 3; ++c) {
                    const float linear =
                        l.kept ? l.kept[3 * p + c] : pixel[l.channels[c]];
                    beauty[c] += l.after[3 * p + c] - linear;
                }
            for (int c = 0; c < 3; ++c)
                pixel[colour[c]] = beauty[c];
        }
    });
    return true;
}

/// A light over the whole of `in`, as read: the remainder made from the
/// colour and the light layers.
std::vector<float> light_as_read(const ImageBuf& in, const LayerChannels& channels,
                                 const std::string& light)
{
    if (!remainder_layer(light))
        return read_channels(in, in.roi(), channels.layers.at(light));
    std::vector<std::vector<float>> read = read_channel_sets(
        in, in.roi(),
        {channels.color, channels.layers.at("direct"), channels.layers.at("indirect")});
    for (size_t i = 0; i < read[0].size(); ++i)
        read[0][i] -= read[1][i] + read[2][i];
    return std::move(read[0]);
}

/// `in` with "<layer>_denoised" per filtered light layer, and the colour with
/// each filtered light layer swapped for its filtered version; into `out`,
/// which may be `in` itself.
bool assemble(ImageBuf& out, const ImageBuf& in, const ROI& roi,
              const LayerChannels& channels, const Inputs& inputs,
              const std::map<std::string, std::vector<float>>& filtered,
              const DenoiseParams& params, int nthreads, std::string& error)
{
    std::vector<std::string> filtered_lights;
    for (const std::string& light : kLights)
        if (filtered.count(light)) filtered_lights.push_back(light);
    const std::vector<std::string> file_layers =
        denoised_file_layers(filtered_lights, params);
    std::vector<std::vector<int>> denoised;
    if (!add_denoised_layers(out, in, file_layers, denoised, nthreads, error))
        return false;
    if (&out == &in && assemble_in_one_pass(out, roi, channels, inputs, filtered_lights,
                                            denoised, filtered))
        return true;
    for (size_t k = 0; k < filtered_lights.size(); ++k) {
        const std::string& light = filtered_lights[k];
        // Outside the ROI the "denoised" layer is the input. (Pixels only:
        // `in` may have just gained the denoised channels.)
        const ROI whole = in.roi();
        if (roi.xbegin != whole.xbegin || roi.xend != whole.xend ||
            roi.ybegin != whole.ybegin || roi.yend != whole.yend)
            write_channels(out, in.roi(), denoised[k],
                           light_as_read(in, channels, light).data());
        write_channels(out, roi, denoised[k], filtered.at(light).data());
    }
    // colour - light + filtered light: what the light layers do not hold
    // (the background, surfaces, emission) is kept as it was. The colour,
    // and the light layers no filter read, were let go of before the
    // filters (release_unread_layers): read again, repaired as before (which
    // was reported then).
    std::vector<std::vector<int>> sets = {channels.color};
    for (const std::string& light : filtered_lights)
        if (!inputs.find(light)) sets.push_back(channels.layers.at(light));
    std::vector<std::vector<float>> again = read_channel_sets(in, roi, sets);
    for (size_t i = 0; i < sets.size(); ++i)
        repair_layer(again[i], sets[i].size(), roi, "", {}, "");
    std::vector<float>& beauty = again[0];
    size_t next_read           = 1;
    for (const std::string& light : filtered_lights) {
        const std::vector<float>* kept   = inputs.find(light);
        const std::vector<float>& linear = kept ? *kept : again[next_read++];
        const std::vector<float>& after  = filtered.at(light);
        for (size_t i = 0; i < beauty.size(); ++i)
            beauty[i] += after[i] - linear[i];
    }
    write_channels(out, roi, channels.color, beauty.data());
    return true;
}

/// Whether channel `c` is a depth: OpenEXR's Z or ZBack, of the default
/// layer or of a layer of its own, not the Z of a vector layer (gradient.Z).
/// +Inf is a valid depth there: the sky, in other renderers' files.
bool is_depth_channel(const ImageSpec& spec, int c)
{
    const std::string name  = spec.channel_name(c);
    const size_t dot        = name.rfind('.');
    const std::string base  = dot == std::string::npos ? name : name.substr(dot + 1);
    const std::string layer = dot == std::string::npos ? "" : name.substr(0, dot + 1);
    return (base == "Z" || base == "ZBack") && spec.channelindex(layer + "X") < 0;
}

/// A depth channel's values that are no depth (NaN, -Inf) made +Inf, "no
/// surface"; how many.
long long repair_depth(ImageBuf& out, int c)
{
    long long repaired = 0;
    for (ImageBuf::Iterator<float> it(out); !it.done(); ++it) {
        const float z = it[c];
        if (std::isnan(z) || z == -std::numeric_limits<float>::infinity()) {
            it[c] = std::numeric_limits<float>::infinity();
            ++repaired;
        }
    }
    return repaired;
}

/// The layers the output copies from the input as they were (direct, the
/// guides, the mask, depth, motion) with their non-finite values repaired
/// as the filtered layers' were, each by the mean of its finite 3x3
/// neighbours (a depth's NaN and -Inf by +Inf, which it keeps), and a
/// warning naming the channels not reported when they were read: an output
/// is finite where it can be.
void repair_copied_channels(ImageBuf& out, const std::set<int>& reported,
                            const DenoiseParams& params, const std::string& label,
                            int nthreads)
{
    const float* pixels = float_pixels(out);
    if (pixels &&
        all_finite(pixels, size_t(out.spec().image_pixels()) * size_t(out.nchannels())))
        return;
    const ImageBufAlgo::PixelStats stats =
        ImageBufAlgo::computePixelStats(out, {}, nthreads);
    if (int(stats.nancount.size()) < out.nchannels()) return; // not an image of ours
    std::vector<std::string> channels;
    long long unreported = 0;
    for (int c = 0; c < out.nchannels(); ++c) {
        long long bad = 0;
        if (is_depth_channel(out.spec(), c)) {
            if (stats.nancount[c] + stats.infcount[c] > 0) bad = repair_depth(out, c);
        } else if ((bad = stats.nancount[c] + stats.infcount[c]) > 0) {
            ROI channel     = out.roi();
            channel.chbegin = c, channel.chend = c + 1;
            ImageBufAlgo::fixNonFinite(out, out, ImageBufAlgo::NONFINITE_BOX3, nullptr,
                                       channel, nthreads);
        }
        if (bad == 0 || reported.count(c)) continue;
        channels.push_back(out.spec().channel_name(c));
        unreported += bad;
    }
    if (params.warn && unreported > 0)
        params.warn(format("{}: {} non-finite value(s) in channel(s) {}, copied from the "
                           "input, were each replaced by the mean of its finite 3x3 "
                           "neighbours (in a depth, NaN by +Inf)",
                           label, unreported,
                           echoed(OIIO::Strutil::join(channels, ", "))));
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

/// The frames of the window, before and after this one: "2,2".
void add_window_metadata(ImageSpec& meta, const DenoiseParams& params)
{
    if (!params.earlier.empty() || !params.later.empty())
        meta.attribute("gkdenoise:window",
                       format("{},{}", params.earlier.size(), params.later.size()));
}

/// Layer names from the preset asked for, or from the renderer whose
/// signature the header carries; names given on the command line stay.
/// params.preset is left naming the preset applied ("" for none).
bool apply_preset(const ImageSpec& spec, const std::string& label, DenoiseParams& params,
                  std::string& error)
{
    const RendererPreset* preset = nullptr;
    if (!params.preset.empty()) {
        preset = find_renderer_preset(params.preset);
        if (!preset) {
            error = "--denoise: " + unknown_preset_message(params.preset);
            return false;
        }
    } else {
        std::string evidence;
        preset = detect_renderer(spec, evidence);
        if (!preset) return true;
        if (params.note)
            params.note(format("{} is {} {} render (header attribute {}): reading its "
                               "layers with preset={}",
                               label,
                               Strutil::istarts_with(preset->label, "A") ? "an" : "a",
                               preset->label, evidence, preset->name));
    }
    params.preset            = preset->name;
    const PresetLayers names = preset_layers(*preset, spec);
    const DenoiseLayers defaults;
    DenoiseLayers& layers = params.layers;
    // A name set by the caller (on the command line, or changed from
    // gkrender's default through the API) is kept.
    auto set = [&](const char* role, std::string& field, const std::string& fallback,
                   const std::string& value) {
        if (!layers.given.count(role) && field == fallback) field = value;
    };
    set("color", layers.color, defaults.color, names.color);
    set("direct", layers.direct, defaults.direct, names.direct);
    set("indirect", layers.indirect, defaults.indirect, names.indirect);
    set("mask", layers.mask, defaults.mask, names.mask);
    set("alpha", layers.alpha, defaults.alpha, names.alpha);
    for (const auto& [name, file_layer] : names.joined) {
        if (name == "gradient")
            set("gradient", layers.gradient, defaults.gradient, file_layer);
        else if (name != "mask" && !layers.others.count(name))
            layers.others[name] = file_layer;
    }
    // After the joined layers: --halves' variance of the two renders' mean
    // wins over the renderer's own variance of one render.
    for (const auto& [name, file_layer] : names.variances)
        if (!layers.others.count(name)) layers.others[name] = file_layer;
    // The remainder's "_denoised" layer sits beside the colour layer
    // (ViewLayer.Combined -> ViewLayer.remainder_denoised).
    const size_t dot = layers.color.rfind('.');
    if (!preset->lights_hold_background)
        layers.others["remainder"] = dot == std::string::npos
                                         ? "remainder"
                                         : layers.color.substr(0, dot + 1) + "remainder";
    return true;
}

/// Replaces the flat result `out` by a copy of the deep input whose colour
/// flattens to it (deep_redistribute.h), with the flat result's metadata.
/// The "_denoised" layers are flat-only and are left out.
bool back_to_deep(ImageBuf& out, const ImageBuf& deep_src, const ImageBuf& flattened,
                  const std::vector<int>& color, int nthreads, std::string& error)
{
    ImageBuf deep;
    if (!deep.copy(deep_src)) {
        error = deep.geterror();
        return false;
    }
    std::vector<std::string> names;
    for (int c : color)
        names.push_back(flattened.spec().channelnames[c]);
    if (!redistribute_to_deep(deep, flattened, out, names, error, nthreads)) return false;
    for (const char* attribute : {"gkdenoise:filter", "gkdenoise:params",
                                  "gkdenoise:fallback", "gkdenoise:colorspace"})
        if (const ParamValue* p = out.spec().find_attribute(attribute))
            deep.specmod().attribute(p->name(), p->type(), p->data());
    out.swap(deep);
    return true;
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

bool denoise(ImageBuf& dst, const ImageBuf& src, const DenoiseParams& given, ROI roi,
             int nthreads)
{
    DenoiseParams params    = given; // its layer names resolved by a preset below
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
    if (!apply_preset(spec, label, params, error)) return fail_plain(error);
    if (!setup_filters(params, filter_name(spec, params, label), filters, error))
        return fail_plain(error);
    filters.temporal  = !params.earlier.empty() || !params.later.empty();
    filters.remainder = denoises_remainder(params, *filters.chosen);
    if (filters.temporal && window_lights(*filters.chosen).empty())
        return fail_plain(
            format("--denoise:frames averages half buffers over the frames, "
                   "and filter '{}' reads none: use filter={}",
                   filters.chosen->name(), kDefaultFilter));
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
    DenoiseTimes unused_times;
    DenoiseTimes& times = params.times ? *params.times : unused_times;
    OIIO::Timer stage;
    Inputs inputs;
    read_inputs(*in, roi, channels, params, label, filters.remainder, inputs);
    if (filters.temporal &&
        !average_over_window(filters, spec, roi, params, inputs, error))
        return fail_plain(error);
    normalise_gradient(inputs);
    times.layers = stage.lap();
    if (!to_lab(filters, params, space, xyz_space, inputs, error))
        return fail_plain(error);
    times.lab = stage.lap();
    release_unread_layers(filters, inputs);
    progress.advance(5);
    std::map<std::string, std::vector<float>> filtered;
    if (!filter_frame(filters, inputs, params, space, xyz_space, nthreads, progress,
                      filtered, error))
        return fail_plain(error);
    times.filters = stage.lap();
    // In place when the caller passes one flat image as both (denoise_op.h).
    const bool in_place = &dst == &src && !src.deep();
    ImageBuf copy;
    ImageBuf& out = in_place ? dst : copy;
    if (!assemble(out, *in, roi, channels, inputs, filtered, params, nthreads, error))
        return fail_plain(error);
    repair_copied_channels(out, inputs.reported_channels, params, label, nthreads);
    times.assembly = stage.lap();
    add_denoise_metadata(out.specmod(), filters, space);
    add_window_metadata(out.specmod(), params);
    if (src.deep() && !back_to_deep(out, src, *in, channels.color, nthreads, error))
        return fail_plain(error);
    progress.advance(5);
    progress.finish();
    if (!in_place) dst.swap(out);
    return true;
}

std::vector<std::string> denoised_channels(const ImageSpec& spec,
                                           const DenoiseParams& given)
{
    DenoiseParams params = given;
    params.warn          = {}; // the run itself says what it chose and why
    params.note          = {};
    std::string error;
    FilterSetup filters;
    if (spec.deep || !params.plugins || !params.color ||
        !apply_preset(spec, "", params, error) ||
        !setup_filters(params, filter_name(spec, params, ""), filters, error))
        return {};
    filters.remainder = denoises_remainder(params, *filters.chosen);
    std::vector<std::string> lights;
    for (const std::string& light : kLights)
        for (const gkd_layer_desc& l : filters.chosen->outputs())
            if (light_of(l.name) == light &&
                (!remainder_layer(light) || filters.remainder))
                lights.push_back(light);
    std::vector<std::vector<int>> indices;
    const std::vector<std::string> all =
        with_denoised_channels(spec, denoised_file_layers(lights, params), indices);
    return {all.begin() + spec.nchannels, all.end()};
}

ImageBuf denoise(const ImageBuf& src, const DenoiseParams& params, ROI roi, int nthreads)
{
    ImageBuf result;
    if (!denoise(result, src, params, roi, nthreads) && !result.has_error())
        result.errorfmt("denoise failed");
    return result;
}

} // namespace gk
