// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The gkdenoise stack machine: the image stack, the options in force, and the
// left-to-right run over one command line (once per frame of a sequence).
#pragma once

#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <OpenImageIO/color.h>
#include <OpenImageIO/imagebuf.h>

#include "cli/command_line.h"
#include "denoise/color.h"
#include "denoise/plugin_host.h"

namespace gk::cli {

/// An image on the stack, with the per-channel formats it came from so that
/// -o writes what was read unless -d says otherwise (as oiiotool does).
struct StackImage {
    std::shared_ptr<OIIO::ImageBuf> buf;
    std::map<std::string, OIIO::TypeDesc> formats; // channel name -> file format
    std::string label;                             // file name or producing command
    int token = 0;                                 // where it was pushed
    bool used = false;                             // consumed, written or inspected
    /// Header only, pixels not read: a file read just before --denoise,
    /// which reads them itself (Session::read_pixels) with room for its
    /// layers, and no other command sees such an image.
    bool unread = false;
};

/// Options that later commands read; set by -d, --compression, --threads...
struct Options {
    std::string datatype; // -d; "" = the input's own formats
    std::string compression;
    int threads   = 0;
    bool verbose  = false;
    bool quiet    = false;
    bool runstats = false;
    std::string colorconfig; // --colorconfig; "" = $OCIO, else the shipped one
};

/// One token's parsed command, handed to its action.
struct Invocation {
    int token = 0; // index of the command token in args
    CommandToken command;
    std::vector<std::string> args;
};

class Session {
public:
    explicit Session(std::vector<std::string> args);

    /// Runs the whole command line (every frame); returns the exit status.
    int run();

    // --- for the command actions -------------------------------------------
    Options options;
    std::vector<StackImage> stack;
    const std::vector<std::string>& args() const { return args_; }

    /// Reports an error at `token` (printed with the command line marked).
    bool fail(int token, const std::string& message);
    void warn(const std::string& message);
    void note(const std::string& message); // only with -v

    /// Reads `filename` and pushes it (from the frame window's cache if there).
    /// Before --denoise only its header is read (StackImage::unread).
    bool push_file(const std::string& filename, int token);

    /// Reads the pixels of an unread image, with `spare_channels` (zeros)
    /// after the file's when every channel is float, so that a command that
    /// adds those channels writes in place instead of copying the frame.
    bool read_pixels(StackImage& image, const std::vector<std::string>& spare_channels);

    /// --denoise:frames=K: up to K frames before and after this one of the
    /// sequence `image` was read from, nearest first, each read once per run
    /// and kept only while a window needs it. The window stops at the first
    /// frame whose file is missing (the ends of the shot).
    bool frame_window(const StackImage& image, int k, int token,
                      std::vector<std::shared_ptr<const OIIO::ImageBuf>>& earlier,
                      std::vector<std::shared_ptr<const OIIO::ImageBuf>>& later);
    void push(StackImage image) { stack.push_back(std::move(image)); }
    /// Pops `n` images (bottom first in the result), or fails naming `who`.
    bool pop(int n, int token, const std::string& who, std::vector<StackImage>& out);
    /// Reads the pixels of `image` if it has only its header (an image that
    /// --info described, or one left for --denoise to read).
    bool read_if_unread(StackImage& image);

    /// The colour context of the config in force (loaded once per config).
    const ColorContext* color(int token);
    /// OIIO's own ColorConfig on the same file, for IBA::colorconvert.
    OIIO::ColorConfig* oiio_color(int token);
    const PluginRegistry& plugins();

    /// Writes `image` to `filename` through a temporary file and a rename.
    bool write(StackImage& image, const std::string& filename, int token,
               const std::string& datatype, const std::string& compression);

    /// Stops the remaining tokens without an error (after --help).
    void stop() { stopped_ = true; }

private:
    /// A file read for a frame window, kept while some frame's window has it.
    struct CachedFrame {
        StackImage image;
        bool used = false; // by the frame being run
    };
    bool read_file(const std::string& filename, int token, StackImage& out);
    bool read_header(const std::string& filename, int token, StackImage& out);
    /// After a frame: drops the files its window did not use.
    void evict_window();

    int run_all();
    bool run_frame(const std::vector<std::string>& tokens);
    /// The frame numbers of a sequence (sequence_ set), or nothing.
    bool frame_list(std::vector<int>& frames);
    /// The command line of `frame`, wildcards replaced.
    std::vector<std::string> frame_tokens(int frame) const;
    bool check_files(const std::vector<std::string>& tokens);
    bool check_outputs_differ(const std::vector<int>& frames);
    void warn_unused();

    std::vector<std::string> args_; // as given, for error marking
    std::string colorconfig_loaded_;
    std::string colorconfig_refused_; // reported once, not at every colour step
    std::unique_ptr<ColorContext> color_;
    std::unique_ptr<OIIO::ColorConfig> oiio_color_;
    std::unique_ptr<PluginRegistry> plugins_;
    bool stopped_                 = false;
    double reading_seconds_       = 0; // by the command running, of files it read itself
    bool sequence_                = false; // the command line has frame wildcards
    static constexpr int kNoFrame = std::numeric_limits<int>::min();
    int frame_                    = kNoFrame; // the frame being run, in a sequence
    std::set<std::string> window_sources_;    // the sequences a window reads
    std::map<std::string, CachedFrame> window_cache_; // file name -> image
};

} // namespace gk::cli
