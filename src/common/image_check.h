// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Rereading a written image before it is renamed into place: OIIO's PNG and
// JPEG writers do not report a failed write (a full disk), so a truncated
// file would otherwise be committed with exit 0.
#pragma once

#include <string>

namespace gk {

/// Opens `path` and reads every pixel, except for EXR, whose writer reports
/// failed writes itself: there the header is reread. False with `error` set
/// if the file does not read back whole.
bool check_image_file(const std::string& path, std::string& error);

} // namespace gk
