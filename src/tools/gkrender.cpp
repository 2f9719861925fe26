// gkrender: an unbiased volumetric path tracer for OpenVDB media that writes
// the EXR AOVs gkdenoise needs. A thin main over src/render.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>

#include <unistd.h>

#include <OpenImageIO/argparse.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>
#include <openvdb/io/File.h>
#include <tbb/global_control.h>

#include "common/aov_layers.h"
#include "common/atomic_output.h"
#include "common/exr_compression.h"
#include "common/frames.h"
#include "common/image_check.h"
#include "common/interrupt.h"
#include "common/parallel_chunks.h"
#include "common/peak_memory.h"
#include "common/spelling.h"
#include "common/user_attribute.h"
#include "gk/version.h"
#include "render/aov_output.h"
#include "render/exr_camera.h"
#include "render/guides.h"
#include "render/half_render.h"
#include "render/memory_estimate.h"
#include "render/procedural_scenes.h"
#include "render/renderer.h"
#include "render/vdb_file_check.h"

using namespace gk;
namespace Strutil = OIIO::Strutil;

namespace {

constexpr int kInterrupted = 130; // the shell's status for SIGINT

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

struct Options {
    std::string scene       = "cloud", output, deep_output, preview, write_vdb,
                compression = "zip";
    int width = 0, height = 0, spp = 0, max_depth = 0, threads = 0, deep_bins = 16;
    long long seed   = -1;
    bool transparent = false, quiet = false, half = false, guides = true,
         guides_only = false, runstats = false;
    std::string layer_prefix;
    std::string frames;              // --frames; "" = the scene's own range, or a still
    std::string camera_from;         // --camera-from; may have a frame wildcard
    std::string sample_half;         // --sample-half a|b: trace one half, write its sums
    std::string join_even, join_odd; // --join-halves A B
    std::map<std::string, std::string> attributes; // --attrib NAME VALUE
};

/// The flat file's layers, from the one AOV list, each summary wrapped to
/// 80 columns under its own column.
void print_layers()
{
    constexpr int kSummaryColumn = 29; // "  " + 26 for the channels + " "
    std::printf("\nLayers of the flat EXR (--no-guides leaves out the guides; the "
                "motion layers are\nwritten for the frames of a shot)\n");
    for (const AovLayer& layer : aov_layers()) {
        std::string channels = Strutil::join(layer.channels, ",");
        if (*layer.name)
            channels = std::string(layer.name) + "." +
                       (layer.channels.size() > 1 ? "{" + channels + "}" : channels);
        const std::string summary =
            std::string(layer.summary) + (layer.guide ? " (guide)" : "");
        std::printf("  %-26s %s\n", channels.c_str(),
                    Strutil::wordwrap(summary, 80, kSummaryColumn).c_str());
    }
}

[[noreturn]] void fail(const std::string& message)
{
    std::fprintf(stderr, "gkrender: %s\n", message.c_str());
    std::exit(1);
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

/// --help from the same table, wrapped to 80 columns (ArgParse 2.4 does not
/// wrap).
void print_help(Options& o)
{
    std::printf("%s\n\nUsage: %s\n", kIntro, kUsage);
    constexpr int kIndent = 23;
    for (const auto& [section, flags] : flag_table(o)) {
        std::printf("\n%s\n", section);
        for (const Flag& flag : flags) {
            // wordwrap counts `kIndent` columns as already used on the first line.
            const std::string help = Strutil::wordwrap(flag.help, 80, kIndent);
            if (std::strlen(flag.spelling) < size_t(kIndent - 2))
                std::printf("  %-*s%s\n", kIndent - 2, flag.spelling, help.c_str());
            else // too wide for its column: the text starts on the next line
                std::printf("  %s\n%*s%s\n", flag.spelling, kIndent, "", help.c_str());
        }
    }
    std::printf("  %-*s%s\n\n%s\n", kIndent - 2, "--help", "this text", kExamples);
    print_layers();
}

/// ArgParse's own messages, in ours: the flag, what is wrong, and a hint.
[[noreturn]] void fail_parse(const std::string& error,
                             const std::vector<std::string>& names)
{
    std::string flag  = error;
    const size_t open = error.find('"'), close = error.rfind('"');
    if (open != std::string::npos && close > open)
        flag = error.substr(open + 1, close - open - 1);
    if (Strutil::starts_with(error, "Invalid option"))
        fail("unknown option '" + flag + "'" + did_you_mean(flag, names) +
             " (see --help)");
    if (Strutil::starts_with(error, "Missing parameter"))
        fail(flag + " needs a value (see --help)");
    fail(error + " (see --help)");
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

Options parse_command_line(int argc, char** argv)
{
    Options o;
    bool help = false;
    OIIO::ArgParse ap;
    ap.add_help(false).exit_on_error(false);
    std::vector<std::string> names = {"--help"};
    for (auto& [section, flags] : flag_table(o)) {
        ap.separator(section);
        for (Flag& flag : flags) {
            const std::vector<std::string> words = Strutil::splits(flag.spelling, " ");
            names.push_back(words[0]);
            ap.arg(flag.spelling)
                .help(flag.help)
                .action([apply = flag.apply](OIIO::cspan<const char*> args) {
                    apply(std::vector<std::string>(args.begin() + 1, args.end()));
                });
        }
    }
    ap.arg("--help").help("this text").action([&help](OIIO::cspan<const char*>) {
        help = true;
    });
    ap.arg("argument").hidden().action([](OIIO::cspan<const char*> args) {
        fail(std::string("unexpected argument '") + args[0] +
             "': gkrender takes only options (see --help)");
    });
    if (ap.parse_args(argc, const_cast<const char**>(argv)) < 0)
        fail_parse(ap.geterror(), names);
    if (help) {
        print_help(o);
        std::exit(0);
    }
    check_options(o);
    return o;
}

SceneDesc load_scene(const Options& o)
{
    SceneDesc desc = Strutil::ends_with(o.scene, ".json") ? load_scene_file(o.scene)
                                                          : builtin_scene(o.scene);
    if (o.width > 0) {
        desc.camera.width  = o.width;
        desc.camera.height = o.height;
    }
    if (o.spp > 0) desc.render.spp = o.spp;
    if (o.seed >= 0) desc.render.seed = uint64_t(o.seed);
    if (o.max_depth > 0) desc.render.max_depth = o.max_depth;
    if (o.transparent) desc.render.transparent = true;
    validate_scene(desc);
    return desc;
}

void write_vdb(const SceneDesc& desc, const std::string& path)
{
    openvdb::FloatGrid::Ptr grid = desc.medium.grid_data;
    if (!grid) grid = read_density_grid(desc.medium.vdb_path, desc.medium.grid);
    std::string temp = temporary_sibling(path), error;
    try {
        openvdb::io::File file(temp);
        file.write({grid});
        file.close();
    } catch (const std::exception& e) {
        discard_temporary(temp);
        fail("cannot write '" + path + "': " + e.what());
    }
    // OpenVDB does not check its stream: a full disk shows as a file shorter
    // than its grid descriptors say.
    auto whole = [](const std::string& written, std::string& problem) {
        try {
            check_vdb_file(written);
            return true;
        } catch (const std::exception& e) {
            problem = e.what();
            return false;
        }
    };
    if (!commit_temporary(temp, path, error, whole)) fail(error);
}

/// The outputs of one frame: every wildcard replaced by its number.
Options frame_options(const Options& o, int frame)
{
    Options f = o;
    for (std::string* path :
         {&f.output, &f.deep_output, &f.preview, &f.write_vdb, &f.join_even, &f.join_odd})
        *path = substitute_frame(*path, frame);
    return f;
}

void check_writable(const std::string& path)
{
    std::string error;
    if (!path.empty() && !output_is_writable(path, error))
        fail("cannot write '" + path + "': " + error);
}

/// Every output can be written, in a format for it, and no two outputs are
/// one file.
void check_outputs(const Options& o)
{
    const std::vector<std::pair<const char*, const std::string*>> outputs = {
        {"-o", &o.output},
        {"--deep", &o.deep_output},
        {"--preview", &o.preview},
        {"--write-vdb", &o.write_vdb}};
    for (size_t i = 0; i < outputs.size(); ++i) {
        const auto& [flag, path] = outputs[i];
        if (path->empty()) continue;
        check_writable(*path);
        for (size_t j = 0; j < i; ++j)
            if (*outputs[j].second == *path)
                fail(Strutil::fmt::format("{} and {} both name '{}': one would overwrite "
                                          "the other",
                                          outputs[j].first, flag, *path));
    }
    for (const std::string* exr : {&o.output, &o.deep_output})
        if (!exr->empty() && o.sample_half.empty() && !Strutil::iends_with(*exr, ".exr"))
            fail("'" + *exr + "' must end in .exr: gkrender writes OpenEXR layers");
    if (!o.preview.empty() && !OIIO::ImageOutput::create(o.preview))
        fail("--preview '" + o.preview +
             "': no image format is known for its extension (use .png or .jpg)");
}

/// Before any rendering: the outputs of the first and the last frame (the
/// folders of the frames between are theirs).
void check_outputs(const std::vector<int>& frames, const Options& shot)
{
    if (frames.empty()) return check_outputs(shot);
    check_outputs(frame_options(shot, frames.front()));
    if (frames.size() > 1) check_outputs(frame_options(shot, frames.back()));
}

/// One frame's memory, as render() and the writers will hold it.
RenderMemory estimate_memory(const SceneDesc& desc, const Options& o)
{
    const double guide_fields =
        o.guides ? guide_field_bytes(guide_light_directions(desc.lights).size()) : 0;
    return estimate_render_memory(desc.camera.width, desc.camera.height, desc.render.spp,
                                  o.deep_output.empty() ? 0 : o.deep_bins, guide_fields);
}

/// Refuses a render that cannot fit in memory, with the figure, before
/// minutes of work end in std::bad_alloc.
void check_memory(const SceneDesc& desc, const Options& o)
{
    const RenderMemory m = estimate_memory(desc, o);
    const double physical =
        double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
    if (physical > 0 && m.peak() > physical)
        fail(Strutil::fmt::format(
            "a {}x{} render needs about {:.1f} GB ({:.1f} GB of layers, {:.1f} GB of "
            "sample sums, {:.1f} GB of deep samples, {:.1f} GB of guide fields for {} "
            "light directions and {:.1f} GB for writing), and this machine has {:.1f} "
            "GB: lower --res{}",
            desc.camera.width, desc.camera.height, m.peak() / 1e9, m.film / 1e9,
            m.sample_sums / 1e9, m.deep_samples / 1e9, m.guide_fields / 1e9,
            o.guides ? guide_light_directions(desc.lights).size() : 0, m.flat_copy / 1e9,
            physical / 1e9, o.deep_output.empty() ? "" : " or --deep-bins"));
}

/// The flat file, the deep file and the preview land all or none.
bool write_outputs(const Options& o, const Film& film, const OutputMetadata& meta,
                   std::string& error)
{
    OutputBatch batch;
    auto failed = [&](const std::string& path) {
        error = "cannot write '" + path + "': " + error;
        return false;
    };
    FlatOutputOptions flat;
    flat.half_colour     = o.half;
    flat.compression     = o.compression;
    flat.guides          = o.guides;
    flat.noise_free_only = o.guides_only;
    flat.motion          = meta.frame >= 0;
    flat.layer_prefix    = o.layer_prefix;
    if (!write_flat_exr(film, batch.add(o.output, check_image_file), meta, flat, error))
        return failed(o.output);
    if (!o.deep_output.empty() &&
        !write_deep_exr(film, batch.add(o.deep_output, check_image_file), meta, error))
        return failed(o.deep_output);
    if (!o.preview.empty() &&
        !write_preview_png(film, batch.add(o.preview, check_image_file), error))
        return failed(o.preview);
    return batch.commit(error);
}

/// The frames to render: --frames, else the scene's own range where -o has
/// a frame wildcard; none for a still.
std::vector<int> frames_to_render(const Options& o, const SceneDesc& desc)
{
    std::string pattern, inline_range;
    const bool wildcard = frame_pattern(o.output, pattern, inline_range) ||
                          frame_pattern(o.write_vdb, pattern, inline_range);
    std::string range = o.frames;
    if (range.empty() && desc.animated()) {
        if (desc.render.frames.empty() || !wildcard)
            fail(Strutil::fmt::format(
                "'{}' is a shot{}: pass --frames N for one frame, or --frames RANGE with "
                "-o NAME.####.exr",
                desc.name,
                desc.render.frames.empty() ? ""
                                           : " (frames " + desc.render.frames + ")"));
        range = desc.render.frames;
    }
    if (range.empty()) {
        if (wildcard)
            fail("the outputs have a frame wildcard, but the scene is a still: pass "
                 "--frames");
        return {};
    }
    std::vector<int> frames;
    std::string error;
    if (!parse_frames(range, frames, error)) fail("--frames: " + error);
    if (frames.size() > 1)
        for (const std::string* path : {&o.output, &o.deep_output, &o.preview,
                                        &o.write_vdb, &o.join_even, &o.join_odd})
            if (!path->empty() && !frame_pattern(*path, pattern, inline_range))
                fail(Strutil::fmt::format(
                    "--frames {} renders {} frames, but '{}' has no frame wildcard, so "
                    "each would overwrite the last: name it like shot.####.exr",
                    range, frames.size(), *path));
    return frames;
}

/// --camera-from: another renderer's camera replaces the scene's. In a shot
/// each frame's file is a camera key at that frame, so that the motion
/// layers follow the camera too (before the first frame and after the last,
/// keys hold).
void take_cameras_from_exr(SceneDesc& desc, const Options& o,
                           const std::vector<int>& frames)
{
    if (o.camera_from.empty()) return;
    std::string pattern, inline_range;
    const bool wildcard = frame_pattern(o.camera_from, pattern, inline_range);
    desc.camera_keys    = {};
    if (!wildcard) {
        desc.camera = read_exr_camera(o.camera_from);
        validate_scene(desc);
        return;
    }
    if (frames.empty())
        fail("--camera-from '" + o.camera_from +
             "' has a frame wildcard, but the scene is a still: pass --frames");
    // The motion layers of frame f look at the cameras of f - 1 and f + 1:
    // key them too where their files exist, so that a frame rendered alone
    // (a farm task) gets the motion it gets inside the whole range.
    std::vector<int> keyed = frames;
    for (int frame : frames)
        for (int neighbour : {frame - 1, frame + 1})
            if (OIIO::Filesystem::exists(substitute_frame(o.camera_from, neighbour)))
                keyed.push_back(neighbour);
    std::sort(keyed.begin(), keyed.end());
    keyed.erase(std::unique(keyed.begin(), keyed.end()), keyed.end());
    CameraKeys& keys = desc.camera_keys;
    for (int frame : keyed) {
        const std::string path  = substitute_frame(o.camera_from, frame);
        const CameraDesc camera = read_exr_camera(path);
        if (frame != keyed.front() &&
            (camera.width != desc.camera.width || camera.height != desc.camera.height))
            fail(Strutil::fmt::format("--camera-from: '{}' is {}x{}, but frame {} was "
                                      "{}x{}: the frames of a shot have one size",
                                      path, camera.width, camera.height, keyed.front(),
                                      desc.camera.width, desc.camera.height));
        if (frame == keyed.front()) desc.camera = camera;
        keys.position.add(frame, camera.position);
        keys.target.add(frame, camera.target);
        keys.up.add(frame, camera.up);
        keys.fov_degrees.add(frame, camera.fov_degrees);
    }
    validate_scene(desc);
}

/// Before frame one: every frame's VDB of a sequence is there.
void check_sequence_files(const SceneDesc& desc, const std::vector<int>& frames)
{
    if (desc.medium.type != "vdb" || desc.medium.grid_data || desc.grid_for_frame) return;
    for (int frame : frames) {
        const std::string path = substitute_frame(desc.medium.vdb_path, frame);
        if (!OIIO::Filesystem::exists(path))
            fail(Strutil::fmt::format("{}: frame {} needs the VDB '{}', which does not "
                                      "exist (medium.vdb is '{}')",
                                      desc.name, frame, path, desc.medium.vdb_path));
    }
}

RenderOptions render_options(const Options& o, const InterruptRequest& interrupt)
{
    RenderOptions ro;
    ro.threads         = o.threads;
    ro.progress        = !o.quiet;
    ro.deep            = !o.deep_output.empty();
    ro.deep_bins       = o.deep_bins;
    ro.guides          = o.guides;
    ro.noise_free_only = o.guides_only;
    ro.stop            = &interrupt.flag();
    return ro;
}

/// --sample-half: traces one half of the frame's samples and writes their
/// sums. A half stopped early is of no use to a join, so it writes nothing.
bool render_half(const Options& o, const SceneDesc& desc, const Scene& scene, int frame,
                 const InterruptRequest& interrupt)
{
    const auto half = o.sample_half == "a" ? SampleSums::kEven : SampleSums::kOdd;
    if (scene.render.spp < 2)
        fail(Strutil::fmt::format("--sample-half needs at least 2 spp (the odd half of a "
                                  "{} spp render has no samples)",
                                  scene.render.spp));
    const SampleSums sums = trace_samples(scene, render_options(o, interrupt), half);
    if (interrupt.requested()) {
        std::fprintf(stderr,
                     "gkrender: interrupted after %d of %d samples per pixel; a half "
                     "render must be whole to be joined, so %s was not written\n",
                     sums.samples_per_pixel, scene.render.spp, o.output.c_str());
        return false;
    }
    HalfRenderHeader header = half_render_header(desc, scene, frame, sums);
    header.attributes       = o.attributes;
    OutputBatch batch;
    std::string error;
    auto whole = [](const std::string& written, std::string& problem) {
        HalfRenderHeader back;
        return read_half_header(written, back, problem);
    };
    if (!write_half_sums(sums, header, batch.add(o.output, whole), error) ||
        !batch.commit(error))
        fail("cannot write '" + o.output + "': " + error);
    if (!o.quiet)
        std::fprintf(stderr, "gkrender: half %s of %s, %d of %d spp -> %s\n",
                     o.sample_half.c_str(), scene.name.c_str(),
                     sums.samples_per_pixel / 2 +
                         (half == SampleSums::kEven ? sums.samples_per_pixel % 2 : 0),
                     scene.render.spp, o.output.c_str());
    return true;
}

/// The film of one frame: traced here, or joined from its two half renders.
Film trace_or_join(const Options& o, const SceneDesc& desc, const Scene& scene, int frame,
                   const RenderOptions& ro)
{
    if (o.join_even.empty()) return render(scene, ro);
    SampleSums sums;
    std::string error;
    if (!read_half_renders(o.join_even, o.join_odd, render_key(desc, scene, frame), sums,
                           error))
        fail(error);
    return develop(scene, std::move(sums), ro);
}

/// Before frame one: --join-halves' files of every frame are there.
void check_half_inputs(const Options& o, const std::vector<int>& frames)
{
    if (o.join_even.empty()) return;
    for (int frame : frames.empty() ? std::vector<int>{-1} : frames) {
        const Options f = frame < 0 ? o : frame_options(o, frame);
        for (const std::string* path : {&f.join_even, &f.join_odd})
            if (!OIIO::Filesystem::exists(*path))
                fail(Strutil::fmt::format(
                    "--join-halves: '{}'{} does not exist (render "
                    "it with --sample-half {})",
                    *path, frame < 0 ? "" : Strutil::fmt::format(" (frame {})", frame),
                    path == &f.join_even ? "a" : "b"));
    }
}

/// Renders and writes one still or one frame of a shot (frame < 0: a still).
/// A first Ctrl-C meanwhile ends the render after the pass in progress and
/// lets the outputs be written, with their true spp; a second ends the
/// program. False where that happened: no further frame should be rendered.
bool render_frame(const Options& o, const SceneDesc& desc, int frame,
                  const InterruptRequest& interrupt)
{
    const Scene scene = frame < 0 ? make_scene(desc) : make_frame_scene(desc, frame);
    if (!o.sample_half.empty()) return render_half(o, desc, scene, frame, interrupt);
    auto start = std::chrono::steady_clock::now();
    Film film  = trace_or_join(o, desc, scene, frame, render_options(o, interrupt));
    double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    const int spp = film.samples_per_pixel;
    OutputMetadata meta{desc.name,
                        spp,
                        scene.render.seed,
                        secs,
                        scene.render.transparent,
                        frame,
                        scene.render.spp,
                        exr_camera_matrices(scene.camera),
                        o.attributes};
    std::string error;
    if (!write_outputs(o, film, meta, error))
        fail(error.empty() ? "writing the outputs failed" : error);
    const std::string what =
        desc.name + (frame < 0 ? "" : Strutil::fmt::format(" frame {}", frame));
    if (interrupt.requested()) {
        std::fprintf(stderr,
                     "gkrender: %s was interrupted after %d of %d samples per pixel; "
                     "wrote what was rendered to %s (gkrender:spp %d)\n",
                     what.c_str(), spp, scene.render.spp, o.output.c_str(), spp);
        return false;
    }
    if (!o.quiet)
        std::fprintf(stderr,
                     "gkrender: %s %dx%d, %d spp in %.2fs (%.0f camera paths/s) -> %s\n",
                     what.c_str(), film.width, film.height, spp, secs,
                     double(film.width) * film.height * spp / secs, o.output.c_str());
    return true;
}

/// --runstats: the measured peak beside the estimate check_memory used, so
/// that the estimate can be checked (tests/cli/test_gkrender_memory.cpp).
void print_runstats(const SceneDesc& desc, const Options& o, double seconds)
{
    const RenderMemory m  = estimate_memory(desc, o);
    constexpr double kMiB = 1024.0 * 1024.0;
    std::fprintf(stderr,
                 "gkrender: %.3fs, peak memory %.1f MB, estimated %.1f MB a frame "
                 "(layers %.1f, sample sums %.1f, deep samples %.1f, guide fields %.1f, "
                 "flat writer %.1f) besides the program and the medium\n",
                 seconds, peak_resident_bytes() / kMiB, m.peak() / kMiB, m.film / kMiB,
                 m.sample_sums / kMiB, m.deep_samples / kMiB, m.guide_fields / kMiB,
                 m.flat_copy / kMiB);
}

/// Every frame, or the still; the exit status.
int render_all(const Options& o)
{
    const auto start = std::chrono::steady_clock::now();
    // From the start: a Ctrl-C while the scene and its VDB load is a request
    // too, and the frame then renders its first pass and is written.
    InterruptRequest interrupt(
        "\ngkrender: interrupted: finishing the pass in progress and writing what was "
        "rendered (Ctrl-C again to quit at once, writing nothing)\n");
    SceneDesc desc                = load_scene(o);
    const std::vector<int> frames = frames_to_render(o, desc);
    take_cameras_from_exr(desc, o, frames);
    check_outputs(frames, o);
    check_memory(desc, o);
    check_sequence_files(desc, frames);
    check_half_inputs(o, frames);
    auto finished = [&](int status) {
        if (o.runstats)
            print_runstats(
                desc, o,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                    .count());
        return status;
    };
    // A Ctrl-C during an export (--write-vdb) ends the run once the file in
    // progress is written: there is no pass to finish.
    auto exported_then_stopped = [&](const SceneDesc& at, const std::string& path) {
        if (path.empty()) return false;
        write_vdb(at, path);
        if (!interrupt.requested()) return false;
        std::fprintf(stderr, "gkrender: interrupted after writing %s\n", path.c_str());
        return true;
    };
    if (frames.empty()) {
        if (exported_then_stopped(desc, o.write_vdb)) return finished(kInterrupted);
        if (!o.output.empty() && !render_frame(o, desc, -1, interrupt))
            return finished(kInterrupted);
        return finished(0);
    }
    for (int frame : frames) {
        const Options f = frame_options(o, frame);
        if (!f.write_vdb.empty() &&
            exported_then_stopped(scene_at_frame(desc, frame), f.write_vdb))
            return finished(kInterrupted);
        if (!f.output.empty() && !render_frame(f, desc, frame, interrupt)) {
            if (frame != frames.back())
                std::fprintf(stderr, "gkrender: the frames after %d were not rendered\n",
                             frame);
            return finished(kInterrupted);
        }
    }
    return finished(0);
}

} // namespace

int main(int argc, char** argv)
{
    Options o = parse_command_line(argc, argv);
    o.threads = usable_threads(o.threads);
    // --threads bounds every pool: TBB's (preprocessing, rendering, guides),
    // and OIIO's and OpenEXR's, which write the outputs.
    std::unique_ptr<tbb::global_control> tbb_threads;
    if (o.threads > 0) {
        tbb_threads = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(o.threads));
        OIIO::attribute("threads", o.threads);
        OIIO::attribute("exr_threads", o.threads);
    }
    try {
        return render_all(o);
    } catch (const SceneError& e) {
        fail(e.what());
    } catch (const std::exception& e) {
        fail(e.what());
    }
}
