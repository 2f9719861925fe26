// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// One pass over the largest window's offsets serves the smaller windows of
// the volume filter (plugins/volume/cross_regression.h): each must get
// exactly what a pass of its own gives. Which offsets go through the vector
// update and which through the scalar one changes with the nesting, and the
// two agree bit for bit only if they round alike, which is what fused
// multiply-adds put at risk. So the check is compiled at each ISA the
// plugins are built for (tests/denoise/CMakeLists.txt).
#pragma once

#include <cstddef>

namespace gk::test {

/// Runs cross_regression_tile_compact on random layers with radii 2, 4 and 9
/// nested, and with each alone, over a tile inside the image; returns the
/// number of values (intercepts, slopes and the regressors' moments) that
/// differ in any bit.
size_t nested_window_mismatches();

} // namespace gk::test
