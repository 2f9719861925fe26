// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// gkrender's command line: its options, their one table (which --help and
// the spelling hints read), the parser and the checks between options.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace gk::render_cli {

/// A command line, a scene or an output that gkrender refuses; main prints
/// it after "gkrender: " and exits 1.
class CommandLineError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Throws CommandLineError with `message`.
[[noreturn]] void fail(const std::string& message);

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

/// The options of `args` (argv without the program name), checked against
/// each other. `help` is set where --help was given; the options are then
/// parsed but not checked. Throws CommandLineError.
Options parse_command_line(const std::vector<std::string>& args, bool& help);

/// --help: the introduction, every flag by section, examples and the
/// layers of the flat EXR, wrapped to 80 columns.
std::string help_text();

} // namespace gk::render_cli
