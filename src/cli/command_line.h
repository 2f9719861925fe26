// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Tokens of the gkdenoise command line: how a "--cmd:name=value" token splits
// into a command and its modifiers, and how an error points at a token.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace gk::cli {

/// A command token split into its name and modifiers, e.g.
/// "--denoise:filter=bilateral:sigma_d=3" -> "--denoise", {filter, sigma_d}.
struct CommandToken {
    std::string name;
    std::map<std::string, std::string> modifiers;
};

/// True for tokens that name a command rather than an image ("-o", "--add");
/// "-" alone and negative numbers are not commands.
bool is_command(const std::string& token);

/// The one place modifiers are parsed. A ':' starts a new modifier only
/// where an identifier and '=' follow it, so values may contain ':' (paths).
/// False with `error` for an empty name, a missing '=' or a repeated name.
bool parse_command_token(const std::string& token, CommandToken& out, std::string& error);

/// The command line on one line, and under it a caret line marking token
/// `index` (an index into `args`, args[0] being the program), for errors.
std::string mark_token(const std::vector<std::string>& args, int index);

} // namespace gk::cli
