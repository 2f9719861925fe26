// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// What the filter plugins are promised about their inputs (finite Lab values,
// unit-or-zero gradients), made true in one place for the host and the
// --denoise pipeline alike.
#pragma once

#include <cstddef>

namespace gk {

/// Where and how many non-finite pixels were repaired.
struct NonFiniteReport {
    long long count = 0;
    int first_x = 0, first_y = 0; // image coordinates of the first one
};

/// Whether all `count` values are finite. Read in parallel chunks: a clean
/// frame, the usual case, then costs one pass on every thread we are given.
bool all_finite(const float* values, size_t count);

/// Replaces each pixel of interleaved 3-channel data that has a NaN or Inf
/// component by the mean of its finite 3x3 neighbours (0 if it has none), so
/// one bad sample cannot spread through a filter window. Reads only the
/// original values, so a repaired pixel never feeds another repair.
/// `xorigin`, `yorigin` place the buffer in image coordinates for the report.
NonFiniteReport repair_nonfinite(float* pixels3, int width, int height, int xorigin = 0,
                                 int yorigin = 0);

/// Makes each of `count` interleaved 3-vectors unit length, or zero where it
/// has no usable direction (zero, tiny, NaN, Inf). Renders average unit
/// gradients over a pixel, which shortens them. In parallel chunks; each
/// vector's result does not depend on the split.
void normalise_directions(float* vectors3, size_t count);

/// Whether normalise_directions would leave each of `count` 3-vectors as it
/// is, bit for bit. In parallel chunks, like all_finite.
bool directions_normalised(const float* vectors3, size_t count);

} // namespace gk
