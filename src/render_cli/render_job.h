// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A gkrender run: the scene loaded, every frame (or the still) rendered, or
// traced by half, or joined from halves, and written; Ctrl-C handled.
#pragma once

#include "command_line.h"

namespace gk::render_cli {

/// Renders what `o` asks for; the exit status (0, or 130 after Ctrl-C).
/// Throws CommandLineError and the render library's errors.
int render_all(const Options& o);

} // namespace gk::render_cli
