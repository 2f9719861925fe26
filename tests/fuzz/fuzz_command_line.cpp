// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// libFuzzer target: gkdenoise's command-line grammar. The input is split into
// tokens at newlines; every token goes through the command and modifier
// parser, the frame-pattern parser and the spelling hints.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "cli/command_line.h"
#include "cli/commands.h"
#include "common/frames.h"
#include "common/spelling.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string input(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> tokens;
    size_t start = 0;
    for (size_t end; (end = input.find('\n', start)) != std::string::npos;
         start = end + 1)
        tokens.push_back(input.substr(start, end - start));
    tokens.push_back(input.substr(start));
    for (const std::string& token : tokens) {
        gk::cli::CommandToken command;
        std::string error, pattern, inline_frames;
        if (gk::cli::is_command(token) &&
            gk::cli::parse_command_token(token, command, error))
            gk::did_you_mean(command.name, gk::cli::command_names());
        if (gk::frame_pattern(token, pattern, inline_frames))
            gk::substitute_frame(token, 42);
        std::vector<int> frames;
        if (token.size() < 64) gk::parse_frames(token, frames, error);
    }
    gk::cli::mark_token(tokens, int(tokens.size() / 2));
    return 0;
}
