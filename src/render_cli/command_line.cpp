// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "command_line.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <functional>

#include <OpenImageIO/strutil.h>

#include "common/aov_layers.h"
#include "common/exr_compression.h"
#include "common/spelling.h"
#include "common/user_attribute.h"
#include "gk/version.h"

namespace gk::render_cli {

namespace Strutil = OIIO::Strutil;

void fail(const std::string& message)
{
    throw CommandLineError(message);
}

namespace {

const char* kIntro =
    "gkrender " GK_VERSION_STRING
    " -- unbiased volumetric path tracer for OpenVDB media\n\n"
    "Renders one participating medium (delta tracking against a DDA-walked\n"
    "majorant grid, ratio-tracked shadow rays, next-event estimation to the\n"
    "sun and to environment maps, MIS with phase sampling for the maps; a\n"
    "constant sky is found by phase sampling alone after the first\n"
    "scattering event) and writes one multi-layer EXR with the AOVs the\n"
    "denoiser reads (listed at the end of this text; see docs/aovs.md).\n"
    "Scenes may be shots: keyed cameras, media and lights, and VDB sequences\n"
    "(docs/scene-format.md, \"Animation\").\n\n"
    "Samples are traced in passes over the whole image. Ctrl-C stops after\n"
    "the pass in progress and writes what was rendered, with its true spp in\n"
    "gkrender:spp (exit 130); a second Ctrl-C quits at once, writing nothing.";

const char* kUsage = "gkrender [--scene cloud|smoke|cloud-anim|FILE.json] -o OUT.exr "
                     "[options]";

const char* kExamples = R"(Examples
  gkrender --scene cloud --spp 64 -o cloud.exr --preview cloud.png
  gkrender --scene shot.json --res 960x540 --deep shot_deep.exr -o shot.exr
  gkrender --scene cloud-anim --frames 1-48 --res 400x400 -o shot.####.exr
  gkrender --scene from_blender.json --guides-only --layer-prefix ViewLayer \
      -o guides.exr
  gkrender --scene cloud_vdb.json --camera-from arnold_beauty.exr \
      --guides-only -o guides.exr)";

/// The flat file's layers, from the one AOV list, each summary wrapped to
/// 80 columns under its own column.
std::string layers_text()
{
    constexpr int kSummaryColumn = 29; // "  " + 26 for the channels + " "
    std::string out              = Strutil::sprintf(
                     "\nLayers of the flat EXR (--no-guides leaves out the guides; the "
                                  "motion layers are\nwritten for the frames of a shot)\n");
    for (const AovLayer& layer : aov_layers()) {
        std::string channels = Strutil::join(layer.channels, ",");
        if (*layer.name)
            channels = std::string(layer.name) + "." +
                       (layer.channels.size() > 1 ? "{" + channels + "}" : channels);
        const std::string summary =
            std::string(layer.summary) + (layer.guide ? " (guide)" : "");
        out += Strutil::sprintf("  %-26s %s\n", channels,
                                Strutil::wordwrap(summary, 80, kSummaryColumn));
    }
    return out;
}

int parse_int(const std::string& flag, const std::string& text, int lo, int hi)
{
    // from_chars reports overflow; Strutil::stoi clamped 99999999999 to INT_MAX,
    // which then passed the range check.
    long long value   = 0;
    const char* end   = text.data() + text.size();
    const auto [p, e] = std::from_chars(text.data(), end, value);
    if (e != std::errc() || p != end || value < lo || value > hi)
        fail(Strutil::fmt::format("{} expects an integer in {}..{}, not '{}'", flag, lo,
                                  hi, text));
    return int(value);
}

/// One flag: its spelling with the names of its values ("--res WxH"), its
/// help line, and what it does with its values.
struct Flag {
    const char* spelling;
    const char* help;
    std::function<void(const std::vector<std::string>&)> apply;
};

/// Every flag, by section, in --help order: the one table of the command line.
std::vector<std::pair<const char*, std::vector<Flag>>> flag_table(Options& o)
{
    auto integer = [](const char* flag, int& dst, int lo, int hi) {
        return [flag, &dst, lo, hi](const std::vector<std::string>& v) {
            dst = parse_int(flag, v[0], lo, hi);
        };
    };
    auto text = [](std::string& dst) {
        return [&dst](const std::vector<std::string>& v) { dst = v[0]; };
    };
    auto set = [](bool& dst, bool value) {
        return [&dst, value](const std::vector<std::string>&) { dst = value; };
    };
    return {
        {"Scene",
         {{"--scene NAME",
           "built-in 'cloud' (default), 'smoke' or 'cloud-anim' (a shot), "
           "or a JSON scene file (docs/scene-format.md)",
           text(o.scene)},
          {"--camera-from FILE.exr",
           "take the camera (pose, field of view, resolution) from another renderer's "
           "frame, from OpenEXR's standard worldToCamera and worldToNDC header "
           "attributes (gkrender writes them; a file that uses another convention is "
           "refused). With a frame wildcard, each frame of a shot takes its own file's "
           "camera",
           text(o.camera_from)},
          {"--res WxH", "image size (overrides the scene)",
           [&o](const std::vector<std::string>& v) {
               auto parts = Strutil::splits(v[0], "x");
               if (parts.size() != 2)
                   fail("--res expects WxH, for example 400x400, not '" + v[0] + "'");
               o.width  = parse_int("--res", parts[0], 1, 65536);
               o.height = parse_int("--res", parts[1], 1, 65536);
           }},
          {"--spp N", "samples per pixel", integer("--spp", o.spp, 1, 1 << 20)},
          {"--seed N",
           "random seed; same seed, same image, any thread count (a frame of a shot "
           "mixes in its number)",
           [&o](const std::vector<std::string>& v) {
               o.seed = parse_int("--seed", v[0], 0, 2147483647);
           }},
          {"--max-depth N", "maximum number of scattering events",
           integer("--max-depth", o.max_depth, 1, 1 << 20)},
          {"--transparent",
           "escaping camera rays are transparent (premultiplied RGB, A = medium "
           "opacity) instead of seeing the sky",
           set(o.transparent, true)}}},
        {"Shots",
         {{"--frames RANGE",
           "render these frames (1-48, 1-48x2, 3,5,7) of a shot; -o and the other "
           "outputs then need a frame wildcard (shot.####.exr). Default: the scene's "
           "own range. A frame alone is bit-identical to it in the sequence",
           text(o.frames)}}},
        {"Farm (docs/farm.md)",
         {{"--sample-half a|b",
           "trace only the even- (a) or odd-numbered (b) samples and write their sums to "
           "-o FILE.gkhalf: one frame's two halves on two machines. No guides, deep file "
           "or preview; a half stopped by Ctrl-C writes nothing",
           [&o](const std::vector<std::string>& v) {
               if (v[0] != "a" && v[0] != "b")
                   fail("--sample-half takes a (the even-numbered samples) or b (the "
                        "odd), "
                        "not '" +
                        v[0] + "'");
               o.sample_half = v[0];
           }},
          {"--join-halves A B",
           "develop the two half renders of one frame (A from --sample-half a, B from b, "
           "same scene and options) into the EXR one render of all their samples "
           "writes, bit for bit, guides included. With --frames, A and B have the frame "
           "wildcard",
           [&o](const std::vector<std::string>& v) {
               o.join_even = v[0];
               o.join_odd  = v[1];
           }},
          {"--attrib NAME VALUE",
           "a string attribute in every output's header (a farm's record of what made "
           "the file); may be repeated",
           [&o](const std::vector<std::string>& v) { o.attributes[v[0]] = v[1]; }}}},
        {"Output",
         {{"-o FILE", "flat multi-layer EXR (written to a temporary, renamed)",
           text(o.output)},
          {"--deep FILE", "also a deep scanline EXR binning light by depth",
           text(o.deep_output)},
          {"--deep-bins N", "depth bins per pixel for --deep (default 16)",
           integer("--deep-bins", o.deep_bins, 1, 1024)},
          {"--half", "colour layers as half float (data layers stay float)",
           set(o.half, true)},
          {"--no-guides",
           "skip the noise-free guide layers (about 2 s of a 400x400 render); "
           "gkdenoise's default filter needs them",
           set(o.guides, false)},
          {"--guides-only",
           "only the noise-free layers (mask, gradient, depth, guides, motion): no light "
           "is traced. For a render of the same VDB and camera from another renderer; "
           "join with gkdenoise --chappend",
           set(o.guides_only, true)},
          {"--layer-prefix NAME",
           "prefix every layer: NAME.mask.Y... (Blender: ViewLayer)",
           text(o.layer_prefix)},
          {"--compression NAME", "EXR compression (default zip)",
           [&o](const std::vector<std::string>& v) {
               std::string error;
               if (!check_exr_compression(v[0], error)) fail("--compression: " + error);
               o.compression = v[0];
           }},
          {"--preview FILE", "sRGB preview of the beauty (.png or .jpg)",
           text(o.preview)},
          {"--write-vdb FILE", "write the scene's density grid as OpenVDB and exit",
           text(o.write_vdb)}}},
        {"Other",
         {{"--threads N",
           "worker threads (default: all cores; more than the cores are "
           "not used)",
           integer("--threads", o.threads, 0, 4096)},
          {"-q", "quiet: no progress bar, no summary", set(o.quiet, true)},
          {"--runstats",
           "at the end, the time taken and the peak memory, next to the estimate that "
           "gkrender checks against the machine's memory before it starts",
           set(o.runstats, true)}}},
    };
}

/// --sample-half and --join-halves: what each leaves out; --attrib names.
void check_farm_options(const Options& o)
{
    const bool half = !o.sample_half.empty(), join = !o.join_even.empty();
    if (half && join)
        fail("--sample-half renders a half and --join-halves joins two: give one");
    if (half && (!o.deep_output.empty() || !o.preview.empty() || o.guides_only ||
                 o.half || !o.write_vdb.empty()))
        fail("--sample-half writes only the half's sample sums: --deep, --preview, "
             "--guides-only, --half and --write-vdb belong to the --join-halves run");
    if (join && (!o.deep_output.empty() || o.guides_only))
        fail("--join-halves has no deep samples to write (half renders keep none) and "
             "joins traced light: drop --deep and --guides-only");
    if (half && !Strutil::iends_with(o.output, ".gkhalf"))
        fail("--sample-half writes sample sums, not an image: name -o like "
             "frame_a.gkhalf, not '" +
             o.output + "'");
    for (const auto& [name, value] : o.attributes)
        if (std::string error; !check_user_attribute(name, value, error)) fail(error);
}

void check_options(const Options& o)
{
    if (o.output.empty() && o.write_vdb.empty())
        fail("no output: pass -o FILE.exr (see --help)");
    if (o.guides_only && !o.guides)
        fail("--guides-only and --no-guides leave nothing to write");
    if (o.guides_only && (!o.deep_output.empty() || !o.preview.empty()))
        fail("--guides-only traces no light, so there is no deep image or preview to "
             "write; drop --deep and --preview");
    if (!o.camera_from.empty() && o.width > 0)
        fail("--res and --camera-from both set the image size: drop --res, the camera's "
             "file gives its display window");
    check_farm_options(o);
    if (o.layer_prefix.find('.') != std::string::npos)
        fail("--layer-prefix '" + o.layer_prefix +
             "' must be one layer name, without '.': for example ViewLayer");
}

/// The flag whose first word is `name`, with the number of values it takes.
struct FoundFlag {
    const Flag* flag = nullptr;
    size_t values    = 0;
};

} // namespace

Options parse_command_line(const std::vector<std::string>& args, bool& help)
{
    Options o;
    auto table = flag_table(o);
    std::map<std::string, FoundFlag> flags;
    std::vector<std::string> names = {"--help"};
    for (auto& [section, section_flags] : table)
        for (const Flag& flag : section_flags) {
            const std::vector<std::string> words = Strutil::splits(flag.spelling, " ");
            flags[words[0]]                      = {&flag, words.size() - 1};
            names.push_back(words[0]);
        }
    help = false;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg == "--help") {
            help = true;
            continue;
        }
        const auto found = flags.find(arg);
        if (found == flags.end()) {
            if (Strutil::starts_with(arg, "-"))
                fail("unknown option '" + arg + "'" + did_you_mean(arg, names) +
                     " (see --help)");
            fail("unexpected argument '" + arg +
                 "': gkrender takes only options (see --help)");
        }
        const size_t count = found->second.values;
        if (args.size() - 1 - i < count) fail(arg + " needs a value (see --help)");
        found->second.flag->apply(
            {args.begin() + long(i) + 1, args.begin() + long(i + count) + 1});
        i += count;
    }
    if (!help) check_options(o);
    return o;
}

std::string help_text()
{
    Options o; // the table's actions bind to it; none runs here
    std::string out       = Strutil::sprintf("%s\n\nUsage: %s\n", kIntro, kUsage);
    constexpr int kIndent = 23;
    for (const auto& [section, flags] : flag_table(o)) {
        out += Strutil::sprintf("\n%s\n", section);
        for (const Flag& flag : flags) {
            // wordwrap counts `kIndent` columns as already used on the first line.
            const std::string help = Strutil::wordwrap(flag.help, 80, kIndent);
            if (std::strlen(flag.spelling) < size_t(kIndent - 2))
                out += Strutil::sprintf("  %-*s%s\n", kIndent - 2, flag.spelling, help);
            else // too wide for its column: the text starts on the next line
                out +=
                    Strutil::sprintf("  %s\n%*s%s\n", flag.spelling, kIndent, "", help);
        }
    }
    out += Strutil::sprintf("  %-*s%s\n\n%s\n", kIndent - 2, "--help", "this text",
                            kExamples);
    return out + layers_text();
}

} // namespace gk::render_cli
