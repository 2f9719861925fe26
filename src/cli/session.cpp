// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "cli/session.h"

#include <algorithm>
#include <cstdio>

#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imagecache.h>
#include <OpenImageIO/strutil.h>
#include <OpenImageIO/timer.h>

#include "cli/commands.h"
#include "common/atomic_output.h"
#include "common/echo.h"
#include "common/frames.h"
#include "common/image_check.h"
#include "common/input_file.h"
#include "common/parallel_chunks.h"
#include "common/peak_memory.h"
#include "common/spelling.h"

namespace gk::cli {

using namespace OIIO;
using Strutil::fmt::format;

Session::Session(std::vector<std::string> args) : args_(std::move(args)) {}

bool Session::fail(int token, const std::string& message)
{
    std::string frame =
        sequence_ && frame_ != kNoFrame ? format(" (frame {})", frame_) : "";
    std::fprintf(stderr, "gkdenoise: error%s: %s\n%s\n", frame.c_str(), message.c_str(),
                 mark_token(args_, token).c_str());
    return false;
}

void Session::warn(const std::string& message)
{
    if (!options.quiet) std::fprintf(stderr, "gkdenoise: warning: %s\n", message.c_str());
}

void Session::note(const std::string& message)
{
    if (options.verbose && !options.quiet)
        std::fprintf(stderr, "gkdenoise: %s\n", message.c_str());
}

bool Session::read_file(const std::string& filename, int token, StackImage& image)
{
    return read_header(filename, token, image) && read_pixels(image, {});
}

bool Session::read_header(const std::string& filename, int token, StackImage& image)
{
    if (Filesystem::exists(filename))
        if (const std::string why = not_a_regular_file(filename); !why.empty())
            return fail(token, format("cannot read '{}': it {}", echoed(filename), why));
    auto buf = std::make_shared<ImageBuf>(filename);
    // Only the pixels may wait (for --info, or --denoise): a file whose
    // header does not read is refused here.
    if (!buf->init_spec(filename, 0, 0))
        return fail(token, format("cannot read '{}': {}", echoed(filename),
                                  echoed(buf->geterror())));
    const ImageSpec& spec = buf->spec();
    // OpenEXR multi-part files (Nuke's, a stereo pair) hold layers in later
    // parts that a reader of the first part would never see.
    if (const int parts = buf->nsubimages(); parts > 1)
        warn(format("'{}' has {} parts (subimages); gkdenoise reads the first, '{}', "
                    "only: merge the parts into one (for two: oiiotool -a IN --sisplit "
                    "--chappend -o OUT)",
                    echoed(filename), parts,
                    spec.get_string_attribute("name", "unnamed")));
    image        = StackImage{buf, {}, filename, token};
    image.unread = true;
    return true;
}

namespace {

/// Whether the first command after `token` that uses the stack reads the
/// image's header only (--info) or reads its pixels itself (--denoise, which
/// reads them with room for its own channels): options (-v, --threads N,
/// --colorconfig FILE...) in between do not count. Any other command reads
/// the pixels when it takes the image (Session::pop, -o).
bool next_reads_pixels_itself(const std::vector<std::string>& args, int token)
{
    for (size_t next = size_t(token) + 1; next < args.size();) {
        CommandToken command;
        std::string error;
        if (!is_command(args[next]) || !parse_command_token(args[next], command, error))
            return false;
        if (command.name == "--denoise" || command.name == "--info") return true;
        const CommandSpec* spec = find_command(command.name);
        if (!spec || (spec->group != "Options" && spec->name != "--colorconfig"))
            return false;
        next += 1 + size_t(spec->nargs);
    }
    return false;
}

/// `buf` holds the header of `filename`; reads its pixels into a float image
/// with `spare` zero channels after the file's.
bool read_with_spare_channels(ImageBuf& buf, const std::string& filename,
                              const std::vector<std::string>& spare, int nthreads,
                              std::string& error)
{
    ImageSpec spec          = buf.nativespec(); // the file's header: all float here
    const int file_channels = spec.nchannels;
    for (const std::string& name : spare)
        spec.channelnames.push_back(name);
    spec.nchannels = int(spec.channelnames.size());
    ImageBuf grown(filename, spec, InitializePixels::No);
    auto input = ImageInput::open(filename);
    if (!input) {
        error = OIIO::geterror();
        return false;
    }
    input->threads(nthreads);
    float* pixels = static_cast<float*>(grown.localpixels());
    if (!input->read_image(0, 0, 0, file_channels, TypeFloat, pixels,
                           spec.pixel_bytes())) {
        error = input->geterror();
        return false;
    }
    const size_t n = size_t(spec.image_pixels()), stride = size_t(spec.nchannels);
    parallel_each(0, int64_t(n), [&](int64_t i) {
        std::fill_n(pixels + i * stride + file_channels, spare.size(), 0.0f);
    });
    buf.swap(grown);
    return true;
}

} // namespace

bool Session::read_pixels(StackImage& image, const std::vector<std::string>& spare)
{
    ImageBuf& buf               = *image.buf;
    const std::string& filename = image.label;
    // An image that cannot fit is refused with the figure, not std::bad_alloc
    // (its header alone, for --info, may be read whatever its size).
    const double bytes = double(buf.spec().image_bytes(true));
    const double physical =
        double(::sysconf(_SC_PHYS_PAGES)) * double(::sysconf(_SC_PAGE_SIZE));
    if (physical > 0 && bytes > physical)
        return fail(image.token,
                    format("'{}' is {}x{} with {} channels, {:.1f} GB decoded; this "
                           "machine has {:.1f} GB",
                           echoed(filename), buf.spec().width, buf.spec().height,
                           buf.spec().nchannels, bytes / 1e9, physical / 1e9));
    // The file's formats: spec() may be the image cache's float copy's.
    const ImageSpec& header = buf.nativespec();
    const bool float_only   = header.format == TypeFloat && header.channelformats.empty();
    std::string error;
    Timer timer;
    if (!spare.empty() && float_only && !header.deep) {
        if (!read_with_spare_channels(buf, filename, spare, options.threads, error))
            return fail(image.token, format("cannot read '{}': {}", filename, error));
    } else if (!buf.read(0, 0, /*force=*/true)) {
        return fail(image.token,
                    format("cannot read '{}': {}", filename, buf.geterror()));
    }
    image.unread = false;
    reading_seconds_ += timer();
    const ImageSpec& native = buf.nativespec();
    for (int c = 0; c < native.nchannels; ++c)
        image.formats[native.channel_name(c)] = native.channelformat(c);
    note(format("read {} ({}x{}, {} channels)", filename, native.width, native.height,
                native.nchannels));
    return true;
}

bool Session::push_file(const std::string& filename, int token)
{
    StackImage image;
    if (auto cached = window_cache_.find(filename); cached != window_cache_.end()) {
        cached->second.used = true;
        image               = cached->second.image;
        image.token         = token;
    } else if (!read_header(filename, token, image)) {
        return false;
    } else if (window_sources_.count(args_[size_t(token)])) {
        if (!read_pixels(image, {})) return false;
        window_cache_[filename] = {image, true}; // a later frame's neighbour
    } else if (!next_reads_pixels_itself(args_, token) && !read_pixels(image, {})) {
        return false;
    }
    stack.push_back(std::move(image));
    return true;
}

bool Session::frame_window(const StackImage& image, int k, int token,
                           std::vector<std::shared_ptr<const ImageBuf>>& earlier,
                           std::vector<std::shared_ptr<const ImageBuf>>& later)
{
    std::string pattern, inline_range;
    const std::string& source = args_[size_t(image.token)];
    if (!sequence_ || is_command(source) || !frame_pattern(source, pattern, inline_range))
        return fail(token, format("--denoise:frames={} filters across the frames of a "
                                  "shot: read the image from a sequence (shot.####.exr) "
                                  "and give --frames; '{}' is not one",
                                  k, image.label));
    window_sources_.insert(source);
    // This frame's own file is the next frames' neighbour: keep it too.
    if (!window_cache_.count(image.label)) window_cache_[image.label] = {image, true};
    for (int side : {-1, 1}) {
        auto& frames = side < 0 ? earlier : later;
        for (int step = 1; step <= k; ++step) {
            const std::string file = substitute_frame(source, frame_ + side * step);
            auto cached            = window_cache_.find(file);
            if (cached == window_cache_.end()) {
                if (!Filesystem::exists(file)) break; // an end of the shot
                StackImage read;
                if (!read_file(file, token, read)) return false;
                cached = window_cache_.emplace(file, CachedFrame{read, false}).first;
            }
            cached->second.used = true;
            frames.push_back(cached->second.image.buf);
        }
    }
    note(format("frame {}: a window of {} frame(s) before and {} after", frame_,
                earlier.size(), later.size()));
    return true;
}

void Session::evict_window()
{
    for (auto it = window_cache_.begin(); it != window_cache_.end();)
        if (!it->second.used)
            it = window_cache_.erase(it);
        else
            (it++)->second.used = false;
}

bool Session::pop(int n, int token, const std::string& who, std::vector<StackImage>& out)
{
    if (int(stack.size()) < n)
        return fail(token,
                    format("{} needs {} image(s) on the stack but there {} {}", who, n,
                           stack.size() == 1 ? "is" : "are", stack.size()));
    out.assign(stack.end() - n, stack.end());
    stack.resize(stack.size() - n);
    for (StackImage& image : out)
        if (!read_if_unread(image)) return false;
    return true;
}

bool Session::read_if_unread(StackImage& image)
{
    return !image.unread || read_pixels(image, {});
}

const ColorContext* Session::color(int token)
{
    std::string path = ColorContext::choose_config_path(options.colorconfig);
    if (color_ && colorconfig_loaded_ == path) return color_.get();
    if (!color_ && colorconfig_refused_ == path) return nullptr;
    std::string error;
    color_ = ColorContext::load(path, error);
    oiio_color_.reset();
    colorconfig_loaded_  = color_ ? path : "";
    colorconfig_refused_ = color_ ? "" : path;
    if (!color_) fail(token, error);
    return color_.get();
}

ColorConfig* Session::oiio_color(int token)
{
    const ColorContext* ctx = color(token);
    if (!ctx) return nullptr;
    if (!oiio_color_) oiio_color_ = std::make_unique<ColorConfig>(ctx->path());
    if (oiio_color_->has_error()) {
        fail(token, format("OpenImageIO cannot use OCIO config '{}': {}", ctx->path(),
                           oiio_color_->geterror()));
        return nullptr;
    }
    return oiio_color_.get();
}

const PluginRegistry& Session::plugins()
{
    if (!plugins_) {
        plugins_ = std::make_unique<PluginRegistry>();
        for (const std::string& warning : plugins_->warnings())
            warn(warning);
    }
    return *plugins_;
}

// The formats -o writes: -d if given, else each channel's format as read.
static std::vector<TypeDesc> output_formats(const StackImage& image,
                                            const std::string& datatype)
{
    const ImageSpec& spec = image.buf->spec();
    if (!datatype.empty())
        return std::vector<TypeDesc>(spec.nchannels, TypeDesc(datatype));
    std::vector<TypeDesc> formats;
    for (const std::string& name : spec.channelnames) {
        auto it = image.formats.find(name);
        formats.push_back(it != image.formats.end() ? it->second : spec.format);
    }
    return formats;
}

bool Session::write(StackImage& image, const std::string& filename, int token,
                    const std::string& datatype, const std::string& compression)
{
    if (window_cache_.count(filename))
        return fail(token,
                    format("'{}' is a frame that --denoise:frames still reads as a "
                           "neighbour of the frames to come: write the results "
                           "under another name",
                           filename));
    ImageBuf& buf = *image.buf;
    if (!compression.empty()) buf.specmod().attribute("compression", compression);
    // Like oiiotool: a format without display windows (TIFF, PNG...) gets the
    // display window's pixels, cropped or padded, rather than a shifted image.
    auto output = ImageOutput::create(filename);
    if (!output)
        return fail(token, format("cannot write '{}': no image format is known for its "
                                  "extension (use .exr, .tif, .png or .jpg)",
                                  filename));
    ImageBuf cropped;
    ImageBuf* to_write = &buf;
    if (!output->supports("displaywindow") && buf.roi() != buf.roi_full() &&
        !buf.deep()) {
        cropped  = ImageBufAlgo::crop(buf, buf.roi_full());
        to_write = &cropped;
    }
    to_write->set_write_format(output_formats(image, datatype));
    std::string temp = temporary_sibling(filename), error;
    if (!to_write->write(temp)) {
        discard_temporary(temp);
        return fail(token,
                    format("cannot write '{}': {}", filename, to_write->geterror()));
    }
    if (!commit_temporary(temp, filename, error, check_image_file))
        return fail(token, error);
    image.used = true;
    note(format("wrote {}", filename));
    return true;
}

bool Session::run_frame(const std::vector<std::string>& tokens)
{
    stack.clear();
    for (int i = 1; i < int(tokens.size());) {
        const std::string& token = tokens[i];
        if (!is_command(token)) {
            if (!push_file(token, i)) return false;
            ++i;
            continue;
        }
        Invocation inv;
        inv.token = i;
        std::string error;
        if (!parse_command_token(token, inv.command, error)) return fail(i, error);
        const CommandSpec* spec = find_command(inv.command.name);
        if (!spec)
            return fail(i, format("unknown command '{}'{} (see gkdenoise --help)",
                                  inv.command.name,
                                  did_you_mean(inv.command.name, command_names())));
        if (!spec->plugin_modifiers)
            for (const auto& [name, value] : inv.command.modifiers)
                if (std::find(spec->modifiers.begin(), spec->modifiers.end(), name) ==
                    spec->modifiers.end())
                    return fail(i, format("{} has no modifier '{}'{}{}", spec->name, name,
                                          did_you_mean(name, spec->modifiers),
                                          spec->modifiers.empty()
                                              ? " (it takes none)"
                                              : " (it takes: " +
                                                    Strutil::join(spec->modifiers, ", ") +
                                                    ")"));
        if (i + spec->nargs >= int(tokens.size()))
            return fail(i, format("{} needs {} argument(s): {} {}", spec->name,
                                  spec->nargs, spec->name, spec->synopsis));
        inv.args.assign(tokens.begin() + i + 1, tokens.begin() + i + 1 + spec->nargs);
        Timer timer;
        reading_seconds_ = 0;
        if (!spec->action(*this, inv)) return false;
        if (options.runstats)
            std::fprintf(
                stderr, "gkdenoise: %s took %.3fs%s\n", spec->name.c_str(), timer(),
                reading_seconds_ > 0
                    ? format(" (reading its input {:.3f}s)", reading_seconds_).c_str()
                    : "");
        if (stopped_) return true;
        i += 1 + spec->nargs;
    }
    return true;
}

bool Session::frame_list(std::vector<int>& frames)
{
    std::string range;
    int range_token = -1;
    bool wildcard   = false;
    for (int i = 1; i < int(args_.size()); ++i) {
        std::string pattern, inline_range;
        if (args_[i] == "--frames" && i + 1 < int(args_.size())) {
            range       = args_[i + 1];
            range_token = ++i;
        } else if (frame_pattern(args_[i], pattern, inline_range)) {
            wildcard = true;
            if (range.empty() && !inline_range.empty()) {
                range       = inline_range;
                range_token = i;
            }
        }
    }
    sequence_ = wildcard;
    if (!wildcard && range_token > 0)
        return fail(range_token, "--frames runs a shot, but no image name has a frame "
                                 "wildcard: name the files like shot.####.exr");
    if (!wildcard) return true;
    std::string error;
    if (range.empty())
        return fail(0,
                    "image names with '#' or '@' need a frame range: add --frames 1-10");
    return parse_frames(range, frames, error) || fail(range_token, error);
}

std::vector<std::string> Session::frame_tokens(int frame) const
{
    std::vector<std::string> tokens = args_;
    if (sequence_)
        for (std::string& token : tokens)
            if (!is_command(token)) token = substitute_frame(token, frame);
    return tokens;
}

namespace {

/// A file a command line reads or writes, and the token that names it.
struct NamedFile {
    int token = 0;
    std::string path;
    bool output = false;
};

/// The files of `tokens` in order, up to the first token that is not a known
/// command (run_frame reports that one, with the closest command).
std::vector<NamedFile> named_files(const std::vector<std::string>& tokens)
{
    std::vector<NamedFile> files;
    for (int i = 1; i < int(tokens.size()); ++i) {
        std::string error;
        CommandToken command;
        const CommandSpec* spec = nullptr;
        if (!is_command(tokens[i])) {
            files.push_back({i, tokens[i], false});
            continue;
        }
        if (!parse_command_token(tokens[i], command, error) ||
            !(spec = find_command(command.name)))
            break;
        if (i + spec->nargs < int(tokens.size())) {
            if (command.name == "-i") files.push_back({i + 1, tokens[i + 1], false});
            if (command.name == "-o") files.push_back({i + 1, tokens[i + 1], true});
        }
        if (command.name == "--rmslab" && command.modifiers.count("out"))
            files.push_back({i, command.modifiers["out"], true});
        i += spec->nargs;
    }
    return files;
}

} // namespace

// Before any filtering starts: every input of every frame exists, and every
// output can be written. A shot then fails at once, not at frame 90.
bool Session::check_files(const std::vector<std::string>& tokens)
{
    for (const NamedFile& file : named_files(tokens)) {
        std::string error;
        if (!file.output && !Filesystem::exists(file.path))
            return fail(file.token, format("cannot read '{}': no such file", file.path));
        if (file.output && !output_is_writable(file.path, error))
            return fail(file.token, format("cannot write '{}': {}", file.path, error));
        if (file.output && !ImageOutput::create(file.path))
            return fail(file.token, format("cannot write '{}': no image format is known "
                                           "for its extension (use .exr, .tif, .png or "
                                           ".jpg)",
                                           file.path));
    }
    return true;
}

// Every output of a shot has a frame wildcard: one without would be written
// by every frame over the last.
bool Session::check_outputs_differ(const std::vector<int>& frames)
{
    // Two different frames (a range may name one twice: 1-3,2).
    const auto other = std::find_if(frames.begin(), frames.end(),
                                    [&](int f) { return f != frames.front(); });
    if (!sequence_ || other == frames.end()) return true;
    const std::vector<NamedFile> first  = named_files(frame_tokens(frames.front())),
                                 second = named_files(frame_tokens(*other));
    for (size_t k = 0; k < first.size() && k < second.size(); ++k)
        if (first[k].output && first[k].path == second[k].path)
            return fail(first[k].token,
                        format("{} frames are run, but the output '{}' has no frame "
                               "wildcard, so each frame would overwrite the last: name "
                               "it like out.####.exr",
                               frames.size(), first[k].path));
    return true;
}

void Session::warn_unused()
{
    for (const StackImage& image : stack)
        if (!image.used)
            warn(format("image '{}' (pushed at argument {}) was left on the stack unused",
                        image.label, image.token));
}

int Session::run()
{
    // A command that runs out of memory (a large temporal window at 4K, say)
    // ends with a message and a non-zero exit, not std::terminate.
    try {
        return run_all();
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr,
                     "gkdenoise: error%s: out of memory; use fewer or smaller "
                     "images, or a smaller --denoise:frames window\n",
                     sequence_ ? format(" (frame {})", frame_).c_str() : "");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "gkdenoise: error: %s\n", e.what());
    }
    return 1;
}

int Session::run_all()
{
    Timer timer;
    if (args_.size() <= 1) {
        std::fputs(help_text().c_str(), stdout);
        return 0;
    }
    if (const std::string problem = isa_cap_problem(); !problem.empty()) {
        std::fprintf(stderr, "gkdenoise: error: %s\n", problem.c_str());
        return 1;
    }
    std::vector<int> frames;
    if (!frame_list(frames) || !check_outputs_differ(frames)) return 1;
    if (!sequence_) frames = {0};
    for (int frame : frames) {
        frame_ = sequence_ ? frame : kNoFrame;
        if (!check_files(frame_tokens(frame))) return 1;
    }
    // Options given once apply to every frame from where they stand, so each
    // frame starts from the same defaults rather than the last frame's.
    const Options defaults = options;
    for (int frame : frames) {
        frame_  = sequence_ ? frame : kNoFrame;
        options = defaults;
        if (!run_frame(frame_tokens(frame))) return 1;
        if (stopped_) return 0;
        warn_unused();
        evict_window();
        // OIIO's shared ImageCache keeps every file it opened (handles, specs,
        // tiles); pixels we hold are our own copies, so drop it between
        // frames and memory stays flat over a shot.
        ImageCache::create(/*shared=*/true)->invalidate_all(/*force=*/true);
    }
    if (options.runstats) {
        std::fprintf(stderr, "gkdenoise: %.3fs, peak memory %.1f MB\n", timer(),
                     peak_resident_bytes() / (1024.0 * 1024.0));
    }
    return 0;
}

} // namespace gk::cli
