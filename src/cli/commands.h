// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The one table of gkdenoise commands: name, arguments, help line, accepted
// modifiers and action. Parsing, help and "did you mean" all read it.
#pragma once

#include <string>
#include <vector>

#include "cli/session.h"

namespace gk::cli {

using Action = bool (*)(Session&, const Invocation&);

struct CommandSpec {
    std::string name;     // "--denoise"
    std::string synopsis; // its arguments, e.g. "FROM TO"; "" for none
    int nargs = 0;
    std::string help; // one line
    std::vector<std::string> modifiers;
    bool plugin_modifiers = false; // further modifiers are the filter's parameters
    Action action         = nullptr;
    std::string group; // heading in --help
};

const std::vector<CommandSpec>& command_table();

/// The command called `name`, or null.
const CommandSpec* find_command(const std::string& name);

/// Every command name, for spelling hints.
std::vector<std::string> command_names();

/// The full --help text: grammar, examples, every command with its help line.
std::string help_text();

} // namespace gk::cli
