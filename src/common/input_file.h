// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Inputs that must be regular files. A fifo, a device or a socket given as
// a scene, a VDB, an image or an OCIO config would block a reader forever
// (/dev/zero never ends, a fifo waits for a writer).
#pragma once

#include <string>

namespace gk {

/// "" when `path` names a regular file (through symlinks); else what it is
/// instead, for a message: "does not exist", "is a folder", "is a fifo, not
/// a regular file", ...
std::string not_a_regular_file(const std::string& path);

} // namespace gk
