// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The OpenEXR compression names both programs accept, checked up front: OIIO
// silently writes zip for a name it does not know (issue 9).
#pragma once

#include <string>

namespace gk {

/// True for "none", "rle", "zip", "zips", "piz", "pxr24", "b44", "b44a",
/// "dwaa", "dwab", optionally with ":LEVEL" (e.g. "zip:4", "dwaa:45");
/// otherwise false with `error` naming the value, the closest name and the list.
bool check_exr_compression(const std::string& name, std::string& error);

} // namespace gk
