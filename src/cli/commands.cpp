// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "cli/commands.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <functional>

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include "common/exr_compression.h"
#include "common/memory_reuse.h"
#include "common/parallel_chunks.h"
#include "common/spelling.h"
#include "common/user_attribute.h"
#include "denoise/deep_redistribute.h"
#include "denoise/denoise_op.h"
#include "denoise/half_buffers.h"
#include "denoise/lab_error.h"
#include "denoise/renderer_presets.h"

namespace gk::cli {

using namespace OIIO;
using Strutil::fmt::format;

namespace {

// The layers a filter may read besides those above, renamed by a modifier of
// the same name (filter_plugin.h's list).
const std::vector<std::string> kOtherLayerModifiers = {
    "direct_a",     "direct_b",        "indirect_a",
    "indirect_b",   "direct_variance", "indirect_variance",
    "guide_direct", "guide_indirect",  "guide_transmitted",
    "depth",        "optical_depth",   "motion_prev",
    "motion_next"};

const std::vector<std::string> kDenoiseModifiers = [] {
    std::vector<std::string> m = {"filter",     "preset", "color",    "direct",
                                  "indirect",   "mask",   "gradient", "alpha",
                                  "colorspace", "xyz",    "frames"};
    m.insert(m.end(), kOtherLayerModifiers.begin(), kOtherLayerModifiers.end());
    return m;
}();

const std::vector<std::string> kDataTypes = {"uint8", "int8", "uint16", "int16", "uint32",
                                             "int32", "half", "float",  "double"};

// Per-channel file formats of `result`, by channel name from the inputs; a
// channel computed from several takes the widest of theirs (half + float is
// stored as float, as oiiotool does), so -o loses no precision it had.
std::map<std::string, TypeDesc> inherit_formats(const ImageBuf& result,
                                                const std::vector<StackImage>& inputs)
{
    std::map<std::string, TypeDesc> formats;
    for (const std::string& name : result.spec().channelnames)
        for (const StackImage& input : inputs)
            if (auto it = input.formats.find(name); it != input.formats.end()) {
                auto [slot, added] = formats.emplace(name, it->second);
                if (!added)
                    slot->second = TypeDesc::basetype_merge(slot->second, it->second);
            }
    return formats;
}

// Pops `ninputs`, runs `op` into a new image, pushes it: the shape of every
// image-producing command.
bool apply(Session& session, const Invocation& inv, int ninputs,
           const std::function<bool(ImageBuf&, const std::vector<StackImage>&)>& op)
{
    std::vector<StackImage> inputs;
    if (!session.pop(ninputs, inv.token, inv.command.name, inputs)) return false;
    auto result = std::make_shared<ImageBuf>();
    if (!op(*result, inputs))
        return session.fail(inv.token,
                            format("{}: {}", inv.command.name, result->geterror()));
    StackImage image{result, inherit_formats(*result, inputs), inv.command.name,
                     inv.token};
    session.push(std::move(image));
    return true;
}

/// A boolean modifier: 1/0, true/false, yes/no, on/off. Anything else is an
/// error (stoi read "true" as 0, so :verbose=true meant false).
bool modifier_flag(Session& s, const Invocation& inv, const std::string& name,
                   bool fallback, bool& value)
{
    auto it = inv.command.modifiers.find(name);
    value   = fallback;
    if (it == inv.command.modifiers.end()) return true;
    const std::string v = Strutil::lower(it->second);
    const bool yes      = v == "1" || v == "true" || v == "yes" || v == "on";
    const bool no       = v == "0" || v == "false" || v == "no" || v == "off";
    value               = yes;
    if (yes || no) return true;
    return s.fail(inv.token, format("{}: '{}={}' is not a yes/no value (use 1 or 0, true "
                                    "or false)",
                                    inv.command.name, name, it->second));
}

std::string modifier(const Invocation& inv, const std::string& name,
                     const std::string& fallback = "")
{
    auto it = inv.command.modifiers.find(name);
    return it == inv.command.modifiers.end() ? fallback : it->second;
}

/// A whole-number modifier in [lo, hi]; anything else is an error naming it.
bool modifier_int(Session& s, const Invocation& inv, const std::string& name,
                  int fallback, int lo, int hi, int& value)
{
    value               = fallback;
    const std::string v = modifier(inv, name);
    if (v.empty()) return true;
    long long parsed     = 0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), parsed);
    if (ec == std::errc() && end == v.data() + v.size() && parsed >= lo && parsed <= hi) {
        value = int(parsed);
        return true;
    }
    return s.fail(inv.token, format("{}: '{}={}' must be a whole number in {}..{}",
                                    inv.command.name, name, v, lo, hi));
}

/// The most frames --denoise:frames= takes on each side.
constexpr int kMaxWindow = 8;

// --- stack and I/O ----------------------------------------------------------

bool action_input(Session& s, const Invocation& inv)
{
    return s.push_file(inv.args[0], inv.token + 1);
}

bool check_datatype(Session& s, int token, const std::string& type)
{
    if (type.empty() ||
        std::find(kDataTypes.begin(), kDataTypes.end(), type) != kDataTypes.end())
        return true;
    return s.fail(token, format("unknown data type '{}'{} (known: {})", type,
                                did_you_mean(type, kDataTypes),
                                Strutil::join(kDataTypes, ", ")));
}

bool action_output(Session& s, const Invocation& inv)
{
    if (s.stack.empty())
        return s.fail(inv.token,
                      "-o has no image to write: the stack is empty; put an image "
                      "name or -i FILE before -o");
    std::string type = modifier(inv, "datatype", s.options.datatype);
    if (!check_datatype(s, inv.token, type)) return false;
    const std::string compression = modifier(inv, "compression", s.options.compression);
    std::string error;
    // "" is the writer's default; other formats have compressions of their own.
    const bool exr = Strutil::iends_with(inv.args[0], ".exr");
    if (exr && !compression.empty() && !check_exr_compression(compression, error))
        return s.fail(inv.token, "-o: " + error);
    if (!s.read_if_unread(s.stack.back())) return false;
    return s.write(s.stack.back(), inv.args[0], inv.token + 1, type, compression);
}

// oiiotool's channel-list syntax: "R,G,B", "0,2", "Y=R", "A=1.0", "=0.5";
// stricter in that an unknown channel name is an error, not a fill with 0.
bool decode_channel_list(const ImageSpec& spec, std::string list,
                         std::vector<std::string>& names, std::vector<int>& order,
                         std::vector<float>& values, std::string& error)
{
    if (list == "RGB") // the synonyms oiiotool accepts
        list = "R,G,B";
    else if (list == "RGBA")
        list = "R,G,B,A";
    const char* defaults[] = {"R", "G", "B", "A", "Z"};
    for (const std::string& item : Strutil::splits(list, ",")) {
        size_t eq          = item.find('=');
        std::string target = eq == std::string::npos ? "" : item.substr(0, eq);
        std::string source = eq == std::string::npos ? item : item.substr(eq + 1);
        int channel        = spec.channelindex(source);
        if (channel < 0 && Strutil::string_is_int(source) && eq == std::string::npos)
            channel = Strutil::stoi(source);
        float value = 0.0f;
        if (channel < 0 &&
            !(eq != std::string::npos && Strutil::string_is_float(source))) {
            error = format("--ch: no channel '{}'{} (channels: {})", source,
                           did_you_mean(source, spec.channelnames),
                           Strutil::join(spec.channelnames, ","));
            return false;
        }
        if (channel >= spec.nchannels) {
            error = format("--ch: channel index {} is out of range (the image has {})",
                           channel, spec.nchannels);
            return false;
        }
        if (channel < 0) value = Strutil::stof(source);
        size_t c = names.size();
        if (target.empty())
            target = channel >= 0 ? spec.channelnames[channel]
                                  : (c <= 4 ? defaults[c] : format("channel{}", c));
        names.push_back(target);
        order.push_back(channel);
        values.push_back(value);
    }
    return true;
}

bool action_channels(Session& s, const Invocation& inv)
{
    std::vector<StackImage> inputs;
    if (!s.pop(1, inv.token, inv.command.name, inputs)) return false;
    const ImageBuf& src = *inputs[0].buf;
    std::vector<std::string> names;
    std::vector<int> order;
    std::vector<float> values;
    std::string error;
    if (!decode_channel_list(src.spec(), inv.args[0], names, order, values, error))
        return s.fail(inv.token + 1, error);
    auto result = std::make_shared<ImageBuf>();
    if (!ImageBufAlgo::channels(*result, src, int(names.size()), order, values, names,
                                false, s.options.threads))
        return s.fail(inv.token, "--ch: " + result->geterror());
    StackImage image{result, {}, inv.command.name, inv.token};
    for (size_t c = 0; c < names.size(); ++c) // a renamed channel keeps its format
        if (order[c] >= 0)
            if (auto it = inputs[0].formats.find(src.spec().channelnames[order[c]]);
                it != inputs[0].formats.end())
                image.formats[names[c]] = it->second;
    s.push(std::move(image));
    return true;
}

bool action_attrib(Session& s, const Invocation& inv)
{
    std::string error;
    if (!check_user_attribute(inv.args[0], inv.args[1], error))
        return s.fail(inv.token + 1, error);
    std::vector<StackImage> inputs;
    if (!s.pop(1, inv.token, inv.command.name, inputs)) return false;
    StackImage image = std::move(inputs[0]);
    // A frame kept for the temporal window shares its buffer: write a copy.
    if (image.buf.use_count() > 1) image.buf = std::make_shared<ImageBuf>(*image.buf);
    image.buf->specmod().attribute(inv.args[0], inv.args[1]);
    s.push(std::move(image));
    return true;
}

// The production-render workflow: a render and the guides gkrender made for
// it, joined into one image. Stricter than oiiotool: a channel name in both
// is an error, not a silent rename, and so are different data windows.
bool append_channels(ImageBuf& dst, const std::vector<StackImage>& in, int nthreads)
{
    const ImageSpec &a = in[0].buf->spec(), &b = in[1].buf->spec();
    if (in[0].buf->deep() || in[1].buf->deep()) {
        dst.errorfmt("cannot append the channels of a deep image; --flatten it first");
        return false;
    }
    if (a.x != b.x || a.y != b.y || a.width != b.width || a.height != b.height) {
        dst.errorfmt(
            "'{}' is {}x{}{:+d}{:+d} but '{}' is {}x{}{:+d}{:+d}; both must have "
            "the same data window",
            in[0].label, a.width, a.height, a.x, a.y, in[1].label, b.width, b.height, b.x,
            b.y);
        return false;
    }
    for (const std::string& name : b.channelnames)
        if (a.channelindex(name) >= 0) {
            dst.errorfmt("channel '{}' is in both '{}' and '{}'; drop or rename one with "
                         "--ch first",
                         name, in[0].label, in[1].label);
            return false;
        }
    return ImageBufAlgo::channel_append(dst, *in[0].buf, *in[1].buf, {}, nthreads);
}

bool action_chappend(Session& s, const Invocation& inv)
{
    return apply(s, inv, 2, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return append_channels(dst, in, s.options.threads);
    });
}

/// Non-finite values found in `image` (a flat one), over all channels.
long long nonfinite_count(const ImageBuf& image, int nthreads)
{
    const ImageBufAlgo::PixelStats stats =
        ImageBufAlgo::computePixelStats(image, {}, nthreads);
    long long count = 0; // no counts where the statistics failed
    for (size_t c = 0; c < stats.nancount.size() && c < stats.infcount.size(); ++c)
        count += stats.nancount[c] + stats.infcount[c];
    return count;
}

/// `in`'s flat image, or where it holds NaN or Inf a copy in `storage` with
/// each repaired by the mean of its finite 3x3 neighbours, and a warning
/// naming the image: no command passes a NaN on to its output.
const ImageBuf& finite_image(Session& s, const StackImage& in, const std::string& command,
                             ImageBuf& storage)
{
    const long long bad = nonfinite_count(*in.buf, s.options.threads);
    if (bad == 0) return *in.buf;
    if (!ImageBufAlgo::fixNonFinite(storage, *in.buf, ImageBufAlgo::NONFINITE_BOX3,
                                    nullptr, {}, s.options.threads))
        return *in.buf; // the command then reports what it finds
    s.warn(format("{}: '{}' has {} NaN or Inf value(s); each was replaced by the mean of "
                  "its finite 3x3 neighbours",
                  command, in.label, bad));
    return storage;
}

// For gkrender's deep output, whose guides are in the flat file of the same
// render: denoise the flat file, then hand the change to the deep samples.
bool deep_match(Session& s, ImageBuf& dst, const std::vector<StackImage>& in,
                const std::vector<std::string>& channels)
{
    const int nthreads   = s.options.threads;
    const ImageBuf& deep = *in[0].buf;
    if (!deep.deep() || in[1].buf->deep()) {
        const ImageBuf& flat = *in[1].buf;
        dst.errorfmt("needs a deep image under a flat one (the stack has '{}' ({}) under "
                     "'{}' ({}))",
                     in[0].label, deep.deep() ? "deep" : "flat", in[1].label,
                     flat.deep() ? "deep" : "flat");
        return false;
    }
    ImageBuf repaired;
    const ImageBuf& flat = finite_image(s, in[1], "--deepmatch", repaired);
    const ImageSpec &d = deep.spec(), &f = flat.spec();
    if (d.x != f.x || d.y != f.y || d.width != f.width || d.height != f.height) {
        dst.errorfmt(
            "'{}' is {}x{} but '{}' is {}x{}; both must have the same data window",
            in[0].label, d.width, d.height, in[1].label, f.width, f.height);
        return false;
    }
    ImageBuf flattened;
    std::string error;
    if (!ImageBufAlgo::flatten(flattened, deep, {}, nthreads) || !dst.copy(deep) ||
        !redistribute_to_deep(dst, flattened, flat, channels, error, nthreads)) {
        dst.errorfmt("{}", error.empty() ? flattened.geterror() + dst.geterror() : error);
        return false;
    }
    return true;
}

bool action_deepmatch(Session& s, const Invocation& inv)
{
    const std::vector<std::string> channels =
        Strutil::splits(modifier(inv, "channels", "R,G,B"), ",");
    return apply(s, inv, 2, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return deep_match(s, dst, in, channels);
    });
}

// Two renders of one frame with different seeds, as the half buffers the
// volume filter needs. The light layers are the preset's (as --denoise
// would read them) unless named.
bool action_halves(Session& s, const Invocation& inv)
{
    std::vector<StackImage> in;
    if (!s.pop(2, inv.token, inv.command.name, in)) return false;
    const ImageSpec& spec = in[0].buf->spec();
    std::string evidence, preset_name = modifier(inv, "preset");
    const RendererPreset* preset = preset_name.empty()
                                       ? detect_renderer(spec, evidence)
                                       : find_renderer_preset(preset_name);
    if (!preset && !preset_name.empty())
        return s.fail(inv.token, "--halves: " + unknown_preset_message(preset_name));
    if (!preset) preset = find_renderer_preset("gkrender");
    const PresetLayers names = preset_layers(*preset, spec);
    HalvesParams params;
    params.layers = {{modifier(inv, "color", names.color), "beauty"},
                     {modifier(inv, "direct", names.direct), "direct"},
                     {modifier(inv, "indirect", names.indirect), "indirect"}};
    auto result   = std::make_shared<ImageBuf>();
    params.name_a = in[0].label;
    params.name_b = in[1].label;
    ImageBuf repaired_a, repaired_b;
    // Deep renders are refused by merge_halves, with the hint to flatten.
    const ImageBuf& a =
        in[0].buf->deep() ? *in[0].buf : finite_image(s, in[0], "--halves", repaired_a);
    const ImageBuf& b =
        in[1].buf->deep() ? *in[1].buf : finite_image(s, in[1], "--halves", repaired_b);
    if (!merge_halves(*result, a, b, params, s.options.threads))
        return s.fail(inv.token, "--halves: " + result->geterror());
    s.push({result, inherit_formats(*result, in), inv.command.name, inv.token});
    return true;
}

bool action_flatten(Session& s, const Invocation& inv)
{
    return apply(s, inv, 1, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return ImageBufAlgo::flatten(dst, *in[0].buf, {}, s.options.threads);
    });
}

bool action_add(Session& s, const Invocation& inv)
{
    return apply(s, inv, 2, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return ImageBufAlgo::add(dst, *in[0].buf, *in[1].buf, {}, s.options.threads);
    });
}

bool action_sub(Session& s, const Invocation& inv)
{
    return apply(s, inv, 2, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return ImageBufAlgo::sub(dst, *in[0].buf, *in[1].buf, {}, s.options.threads);
    });
}

// --- colour -----------------------------------------------------------------

bool action_colorconfig(Session& s, const Invocation& inv)
{
    s.options.colorconfig = inv.args[0];
    return s.color(inv.token + 1) != nullptr; // fail here, not at first use
}

bool action_colorconvert(Session& s, const Invocation& inv)
{
    ColorConfig* config       = s.oiio_color(inv.token);
    const ColorContext* color = s.color(inv.token);
    if (!config || !color) return false;
    for (int k = 0; k < 2; ++k)
        if (!color->has_colorspace(inv.args[k]))
            return s.fail(
                inv.token + 1 + k,
                format("--colorconvert: no colour space '{}' in '{}'{} (known: {})",
                       inv.args[k], color->path(),
                       did_you_mean(inv.args[k], color->colorspace_names()),
                       Strutil::join(color->colorspace_names(), ", ")));
    bool unpremult = false;
    if (!modifier_flag(s, inv, "unpremult", false, unpremult)) return false;
    return apply(s, inv, 1, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
        return ImageBufAlgo::colorconvert(dst, *in[0].buf, inv.args[0], inv.args[1],
                                          unpremult, "", "", config, {},
                                          s.options.threads);
    });
}

// --- denoising and measurement ---------------------------------------------

bool denoise_params(Session& s, const Invocation& inv, DenoiseParams& params)
{
    params.plugins = &s.plugins();
    params.color   = s.color(inv.token);
    if (!params.color) return false;
    params.filter = modifier(inv, "filter", params.filter);
    std::string error;
    // Without filter=, a parameter may be the default filter's or the
    // fallback's (scripts written when gradient was the default); --denoise
    // then picks the filter (denoise_op.cpp, filter_name).
    const bool chosen = !params.filter.empty();
    const std::string filter =
        chosen ? params.filter : std::string(kDefaultFilter) + "' or '" + kFallbackFilter;
    std::vector<std::string> plugin_names;
    for (const std::string& name :
         chosen ? std::vector<std::string>{params.filter}
                : std::vector<std::string>{kDefaultFilter, kFallbackFilter}) {
        const FilterPlugin* plugin = params.plugins->find(name, error);
        if (!plugin) return s.fail(inv.token, "--denoise: " + error);
        for (const gkd_param_desc& p : plugin->params())
            if (std::find(plugin_names.begin(), plugin_names.end(), p.name) ==
                plugin_names.end())
                plugin_names.emplace_back(p.name);
    }
    std::vector<std::string> all = kDenoiseModifiers;
    all.insert(all.end(), plugin_names.begin(), plugin_names.end());
    for (const auto& [name, value] : inv.command.modifiers) {
        if (std::find(kDenoiseModifiers.begin(), kDenoiseModifiers.end(), name) !=
            kDenoiseModifiers.end())
            continue;
        if (std::find(plugin_names.begin(), plugin_names.end(), name) ==
            plugin_names.end())
            return s.fail(
                inv.token,
                format("--denoise: unknown modifier '{}'{} (filter '{}' takes: {}; "
                       "--denoise takes: {})",
                       name, did_you_mean(name, all), filter,
                       Strutil::join(plugin_names, ", "),
                       Strutil::join(kDenoiseModifiers, ", ")));
        params.filter_params[name] = value;
    }
    DenoiseLayers& layers = params.layers;
    layers.color          = modifier(inv, "color", layers.color);
    layers.direct         = modifier(inv, "direct", layers.direct);
    layers.indirect       = modifier(inv, "indirect", layers.indirect);
    layers.mask           = modifier(inv, "mask", layers.mask);
    layers.gradient       = modifier(inv, "gradient", layers.gradient);
    layers.alpha          = modifier(inv, "alpha", layers.alpha);
    for (const std::string& name : kOtherLayerModifiers)
        if (inv.command.modifiers.count(name)) layers.others[name] = modifier(inv, name);
    for (const char* role : {"color", "direct", "indirect", "mask", "gradient", "alpha"})
        if (inv.command.modifiers.count(role)) layers.given.insert(role);
    params.preset     = modifier(inv, "preset");
    params.colorspace = modifier(inv, "colorspace");
    params.xyz        = modifier(inv, "xyz");
    params.warn       = [&s](const std::string& message) { s.warn(message); };
    params.note       = [&s](const std::string& message) { s.note(message); };
    params.progress   = !s.options.quiet;
    return true;
}

/// --denoise on an image nothing else holds: the result replaces it on the
/// stack, written into the same buffer where it has room (denoise_op.h).
bool denoise_in_place(Session& s, const Invocation& inv, const DenoiseParams& params)
{
    std::vector<StackImage> popped;
    if (!s.pop(1, inv.token, inv.command.name, popped)) return false;
    StackImage image = std::move(popped[0]);
    if (!denoise(*image.buf, *image.buf, params, {}, s.options.threads))
        return s.fail(inv.token,
                      format("{}: {}", inv.command.name, image.buf->geterror()));
    image.label = inv.command.name;
    image.token = inv.token;
    image.used  = false;
    s.push(std::move(image));
    return true;
}

/// --runstats: where --denoise's time went (before the line with its total).
void print_denoise_times(const DenoiseTimes& times)
{
    std::string runs;
    for (const auto& [name, seconds] : times.plugin_runs)
        runs += format("{}{} {:.3f}s", runs.empty() ? "" : ", ", name, seconds);
    std::fprintf(stderr,
                 "gkdenoise: --denoise: layers %.3fs, Lab %.3fs, filters %.3fs (plugin "
                 "runs: %s), assembly %.3fs\n",
                 times.layers, times.lab, times.filters, runs.c_str(), times.assembly);
}

bool action_denoise(Session& s, const Invocation& inv)
{
    DenoiseParams params;
    if (s.stack.empty())
        return s.fail(inv.token, "--denoise has no image to denoise: the stack is empty");
    if (!denoise_params(s, inv, params)) return false;
    int window = 0;
    if (!modifier_int(s, inv, "frames", 0, 0, kMaxWindow, window)) return false;
    // A file read just before: its pixels come with room for the layers the
    // run adds (not for a window's frame, which later frames read as it is).
    if (StackImage& top = s.stack.back(); top.unread) {
        const std::vector<std::string> spare =
            window > 0 ? std::vector<std::string>{}
                       : denoised_channels(top.buf->spec(), params);
        if (!s.read_pixels(top, spare)) return false;
    }
    // The step's planes reuse each other's memory from here on (memory_reuse.h).
    reuse_freed_memory();
    if (window > 0 &&
        !s.frame_window(s.stack.back(), window, inv.token, params.earlier, params.later))
        return false;
    DenoiseTimes times;
    if (s.options.runstats) params.times = &times;
    const bool ok =
        s.stack.back().buf.use_count() == 1
            ? denoise_in_place(s, inv, params)
            : apply(s, inv, 1, [&](ImageBuf& dst, const std::vector<StackImage>& in) {
                  return denoise(dst, *in[0].buf, params, {}, s.options.threads);
              });
    if (!ok) return false;
    if (s.options.runstats) print_denoise_times(times);
    // The filtered layer is stored like the layer it was made from.
    StackImage& top  = s.stack.back();
    std::string from = params.layers.indirect;
    for (const char* c : {"R", "G", "B"})
        if (auto it = top.formats.find(layer_channel(from, c)); it != top.formats.end())
            top.formats[layer_channel(from + kDenoisedSuffix, c)] = it->second;
    return true;
}

bool action_rmslab(Session& s, const Invocation& inv)
{
    LabErrorParams params;
    params.color = s.color(inv.token);
    if (!params.color) return false;
    params.layer      = modifier(inv, "layer");
    params.colorspace = modifier(inv, "colorspace");
    params.xyz        = modifier(inv, "xyz");
    std::vector<StackImage> inputs;
    if (!s.pop(2, inv.token, inv.command.name, inputs)) return false;
    StackImage delta{std::make_shared<ImageBuf>(), {}, "--rmslab", inv.token, true};
    double rms = 0;
    if (!lab_error(*delta.buf, *inputs[0].buf, *inputs[1].buf, params, rms, {},
                   s.options.threads))
        return s.fail(inv.token, "--rmslab: " + delta.buf->geterror());
    // A metric over NaN is NaN: where an input holds NaN or Inf, the error is
    // refused naming it, not printed.
    if (!std::isfinite(rms))
        for (const StackImage& image : inputs)
            if (const long long bad = nonfinite_count(*image.buf, s.options.threads))
                return s.fail(inv.token,
                              format("--rmslab: '{}' has {} NaN or Inf value(s), so the "
                                     "error is not a number; repair them first (oiiotool "
                                     "--fixnan box3)",
                                     image.label, bad));
    std::printf("RMS Lab error (eq. 3) of %s vs %s%s: %.6g\n", inputs[0].label.c_str(),
                inputs[1].label.c_str(),
                params.layer.empty() ? "" : (" layer " + params.layer).c_str(), rms);
    std::string out = modifier(inv, "out");
    return out.empty() || s.write(delta, out, inv.token, "float", s.options.compression);
}

// --- inspection and help ----------------------------------------------------

bool action_info(Session& s, const Invocation& inv)
{
    if (s.stack.empty())
        return s.fail(inv.token, "--info has no image to describe: the stack is empty");
    StackImage& top       = s.stack.back();
    const ImageSpec& spec = top.buf->spec();
    std::printf("%s : %4d x %4d, %d channel, %s%s\n", top.label.c_str(), spec.width,
                spec.height, spec.nchannels, spec.format.c_str(),
                top.buf->deep() ? " deep" : "");
    std::printf("    channel list: %s\n", Strutil::join(spec.channelnames, ", ").c_str());
    std::printf(
        "    data window: (%d, %d) - (%d, %d)   display window: (%d, %d) - (%d, %d)\n",
        spec.x, spec.y, spec.x + spec.width - 1, spec.y + spec.height - 1, spec.full_x,
        spec.full_y, spec.full_x + spec.full_width - 1,
        spec.full_y + spec.full_height - 1);
    bool verbose = false;
    if (!modifier_flag(s, inv, "verbose", false, verbose)) return false;
    if (s.options.verbose || verbose)
        for (const ParamValue& p : spec.extra_attribs)
            std::printf("    %s: %s\n", p.name().c_str(),
                        spec.metadata_val(p, true).c_str());
    top.used = true;
    return true;
}

bool action_help(Session& s, const Invocation&)
{
    std::fputs(help_text().c_str(), stdout);
    s.stop();
    return true;
}

bool action_list_filters(Session& s, const Invocation& inv)
{
    const PluginRegistry& plugins  = s.plugins();
    std::vector<std::string> names = plugins.names();
    if (names.empty())
        return s.fail(inv.token, format("no filter plugins found (searched: {}); set "
                                        "$GKDENOISE_PLUGIN_PATH",
                                        Strutil::join(plugins.search_path(), ":")));
    // A broken module is reported and the listing goes on: one bad file in a
    // plugin folder must not hide the filters that work.
    for (const std::string& name : names) {
        std::string error;
        const FilterPlugin* plugin = plugins.find(name, error);
        if (plugin)
            std::printf("%-14s %s\n", name.c_str(), plugin->descriptor().summary);
        else
            s.warn(error);
    }
    return true;
}

bool action_help_filter(Session& s, const Invocation& inv)
{
    std::string error;
    const FilterPlugin* plugin = s.plugins().find(inv.args[0], error);
    if (!plugin) return s.fail(inv.token + 1, error);
    std::fputs(plugin->help_text().c_str(), stdout);
    return true;
}

// --- options ----------------------------------------------------------------

bool option_datatype(Session& s, const Invocation& inv)
{
    if (!check_datatype(s, inv.token + 1, inv.args[0])) return false;
    s.options.datatype = inv.args[0];
    return true;
}

bool option_compression(Session& s, const Invocation& inv)
{
    s.options.compression = inv.args[0]; // checked by -o, which knows the format
    return true;
}

bool option_threads(Session& s, const Invocation& inv)
{
    const std::string& text = inv.args[0];
    long long count         = -1;
    const auto [end, error] =
        std::from_chars(text.data(), text.data() + text.size(), count);
    if (error != std::errc() || end != text.data() + text.size() || count < 0 ||
        count > 4096)
        return s.fail(inv.token + 1, format("--threads needs a count in 0..4096 (0 = all "
                                            "cores), not '{}'",
                                            text));
    s.options.threads = usable_threads(int(count));
    // OIIO's own pool (reading, writing, IBA) and OpenEXR's, so that a farm
    // slot of N threads gets no more than N.
    const int pool = s.options.threads;
    OIIO::attribute("threads", pool);
    OIIO::attribute("exr_threads", pool);
    return true;
}

bool option_verbose(Session& s, const Invocation&)
{
    return s.options.verbose = true;
}
bool option_quiet(Session& s, const Invocation&)
{
    return s.options.quiet = true;
}
bool option_runstats(Session& s, const Invocation&)
{
    return s.options.runstats = true;
}
// Read before the run, when the frame list is made; here it only consumes its argument.
bool option_frames(Session&, const Invocation&)
{
    return true;
}

} // namespace

const std::vector<CommandSpec>& command_table()
{
    static const std::vector<CommandSpec> table = {
        {"-i",
         "FILE",
         1,
         "Read FILE and push it (same as a bare FILE)",
         {},
         false,
         action_input,
         "Stack and I/O"},
        {"-o",
         "FILE",
         1,
         "Write the top image to FILE (via a temporary file and a rename)",
         {"datatype", "compression"},
         false,
         action_output,
         "Stack and I/O"},
        {"--ch",
         "LIST",
         1,
         "Select/reorder/rename channels: R,G,B | 0,2 | Y=R | A=1.0 (oiiotool syntax)",
         {},
         false,
         action_channels,
         "Stack and I/O"},
        {"--attrib",
         "NAME VALUE",
         2,
         "Set a string attribute in the top image's header (as oiiotool's --attrib; a "
         "farm's record of what made the file)",
         {},
         false,
         action_attrib,
         "Stack and I/O"},
        {"--chappend",
         "",
         0,
         "Pop B then A, push A's channels followed by B's (e.g. a render and its guides)",
         {},
         false,
         action_chappend,
         "Stack and I/O"},
        {"--deepmatch",
         "",
         0,
         "Pop flat F then deep D; push D with its samples rescaled so it flattens to F "
         "(:channels=R,G,B)",
         {"channels"},
         false,
         action_deepmatch,
         "Stack and I/O"},
        {"--flatten",
         "",
         0,
         "Flatten a deep image to a flat one",
         {},
         false,
         action_flatten,
         "Stack and I/O"},
        {"--add", "", 0, "Pop B then A, push A + B", {}, false, action_add, "Arithmetic"},
        {"--sub", "", 0, "Pop B then A, push A - B", {}, false, action_sub, "Arithmetic"},
        {"--colorconfig",
         "FILE",
         1,
         "Use the OCIO config FILE (default: $OCIO, else shipped)",
         {},
         false,
         action_colorconfig,
         "Colour"},
        {"--colorconvert",
         "FROM TO",
         2,
         "Convert the top image between OCIO colour spaces",
         {"unpremult"},
         false,
         action_colorconvert,
         "Colour"},
        {"--halves",
         "",
         0,
         "Pop B then A, two renders of a frame with different seeds; push their mean "
         "with half buffers and variances for the volume filter",
         {"preset", "color", "direct", "indirect"},
         false,
         action_halves,
         "Denoising and measurement"},
        {"--denoise", "", 0,
         "Denoise the light layers; beauty = colour - light + filtered light",
         kDenoiseModifiers, true, action_denoise, "Denoising and measurement"},
        {"--rmslab",
         "",
         0,
         "Print the RMS CIE Lab distance (paper eq. 3) of the top two images; pops both",
         {"out", "layer", "colorspace", "xyz"},
         false,
         action_rmslab,
         "Denoising and measurement"},
        {"--info",
         "",
         0,
         "Describe the top image (-v or :verbose=1 adds metadata)",
         {"verbose"},
         false,
         action_info,
         "Inspection and help"},
        {"--help",
         "",
         0,
         "Print this help",
         {},
         false,
         action_help,
         "Inspection and help"},
        {"--list-filters",
         "",
         0,
         "List the filter plugins found",
         {},
         false,
         action_list_filters,
         "Inspection and help"},
        {"--help-filter",
         "NAME",
         1,
         "Print a filter's method and parameter table",
         {},
         false,
         action_help_filter,
         "Inspection and help"},
        {"-d",
         "TYPE",
         1,
         "Output data type: uint8 int8 uint16 int16 uint32 int32 half float "
         "double (default: as read)",
         {},
         false,
         option_datatype,
         "Options"},
        {"--compression",
         "NAME",
         1,
         "Output compression (e.g. zip, piz, dwaa, none)",
         {},
         false,
         option_compression,
         "Options"},
        {"--threads",
         "N",
         1,
         "Threads to use (0 = all cores; more than the cores are not used)",
         {},
         false,
         option_threads,
         "Options"},
        {"--frames",
         "RANGE",
         1,
         "Frames for '#'/'@' wildcards: 1-10, 1-10x2, 3,5,7",
         {},
         false,
         option_frames,
         "Options"},
        {"-v", "", 0, "Verbose messages", {}, false, option_verbose, "Options"},
        {"-q",
         "",
         0,
         "Quiet: errors only, no warnings or progress",
         {},
         false,
         option_quiet,
         "Options"},
        {"--runstats",
         "",
         0,
         "Print time and memory used at the end",
         {},
         false,
         option_runstats,
         "Options"},
    };
    return table;
}

const CommandSpec* find_command(const std::string& name)
{
    for (const CommandSpec& spec : command_table())
        if (spec.name == name) return &spec;
    return nullptr;
}

std::vector<std::string> command_names()
{
    std::vector<std::string> names;
    for (const CommandSpec& spec : command_table())
        names.push_back(spec.name);
    return names;
}

std::string help_text()
{
    std::string text =
        R"(gkdenoise -- denoise path-traced participating media (gradient kernel, CIE Lab)

Usage: gkdenoise [ARGS...]

The command line is read left to right, like oiiotool's. An image name pushes
that image onto a stack; a command pops its inputs and pushes its result.
Modifiers follow a command after colons: --cmd:name=value:name=value.
Unknown commands and modifiers are errors; '-o' writes the top image.

Examples:
  gkdenoise shot.exr --denoise -o shot_dn.exr
  gkdenoise shot.exr --denoise:filter=bilateral:sigma_d=3 -o shot_dn.exr
  gkdenoise shot.#.exr --denoise -o shot_dn.#.exr --frames 1-10
  gkdenoise shot_dn.exr reference.exr --rmslab:out=deltaE.exr
  gkdenoise deep.exr --flatten --ch R,G,B,A -d half -o flat.exr

--denoise modifiers: filter=NAME (default volume, which needs gkrender's
  guides, and runs on half buffers or on one render; on an input without the
  guides, gradient; without a density gradient or mask either, bilateral; see
  --list-filters) and that filter's parameters (see --help-filter NAME);
  preset=gkrender|cycles|arnold|karma: a renderer's layer names (default: the
  renderer the file's header names, e.g. Blender's, else gkrender's);
  layer names color= (default: unprefixed R,G,B) direct= (optional) indirect=
  mask= (a layer, or one channel such as ViewLayer.Combined.A) gradient=
  alpha=, and for the volume filter direct_a= direct_b= indirect_a=
  indirect_b= direct_variance= indirect_variance= guide_direct=
  guide_indirect= guide_transmitted= (and motion_prev= motion_next= for
  frames=);
  colorspace= (default: the file's oiio:ColorSpace, else scene_linear);
  xyz= (only if the config lacks the cie_xyz_d65_interchange role).
  Each filtered light layer replaces its part of the colour. In a Cycles,
  Arnold or Karma frame, the rest (colour - direct - indirect: the
  background seen through the medium) is filtered as a third light on
  guide_transmitted and written as <colour layer's prefix>.remainder_denoised.
  frames=K (0..8, default 0): for a shot read as a sequence with --frames,
  average each frame's half buffers with up to K frames before and after,
  reprojected along gkrender's motion layers, rejecting what does not match
  (docs/denoiser.md); K = 0 is the spatial filter alone.

Shots:
  gkrender --scene cloud-anim --frames 1-48 --spp 16 -o shot.####.exr
  gkdenoise shot.####.exr --denoise:frames=2 -o shot_dn.####.exr --frames 1-48

Production renders:
  gkdenoise cycles.exr --denoise -o cycles_dn.exr     (preset from the header)
  gkdenoise karma.exr --denoise:preset=karma -o karma_dn.exr
  gkdenoise render.exr guides.exr --chappend --denoise -o render_dn.exr
      (one render and gkrender's guides for its VDB and camera: the volume
      filter, with the noise estimated from the render; docs/interop.md)

Deep: a deep input comes back deep, its samples rescaled so that it flattens
to the denoised colour. gkrender's deep file has no guides; denoise the flat
file of the same render and hand the result to the deep one:
  gkdenoise shot_deep.exr shot.exr --denoise --deepmatch -o shot_deep_dn.exr
)";
    std::string group;
    for (const CommandSpec& spec : command_table()) {
        if (spec.group != group) {
            group = spec.group;
            text += "\n" + group + ":\n";
        }
        std::string usage =
            spec.name + (spec.synopsis.empty() ? "" : " " + spec.synopsis);
        // Wrapped to 80 columns, each under its own column; a usage wider
        // than its column puts the help on the next line.
        if (usage.size() > 22) text += format("  {}\n", usage);
        text += format("  {:<22} {}\n", usage.size() > 22 ? "" : usage,
                       Strutil::wordwrap(spec.help, 80, 25));
        if (!spec.modifiers.empty())
            text += format(
                "  {:<22}   {}\n", "",
                Strutil::wordwrap(
                    "modifiers: " + Strutil::join(spec.modifiers, ", ") +
                        (spec.plugin_modifiers ? ", and the filter's parameters" : ""),
                    80, 27));
    }
    return text;
}

} // namespace gk::cli
