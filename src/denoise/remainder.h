// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The remainder of a production renderer's frame: colour - direct - indirect.
// Cycles', Arnold's and Karma's volume passes leave out what the camera sees of
// the background through the medium (in gkrender's own files the direct layer
// holds it), so in thin medium and at its rim most of the noise is there. The
// volume filter denoises it as a light of its own, on gkrender's
// guide_transmitted (docs/denoiser.md).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace gk {

/// The lights of a frame by the filter's layer names ("color", "direct",
/// "indirect", and where the frame has half buffers "beauty_a", "direct_a",
/// ...), interleaved RGB of `width` x `height`.
using LightPlanes = std::map<std::string, std::vector<float>>;

/// The layers beauty_a and beauty_b: the colour's half buffers, which only the
/// remainder's halves need.
std::vector<std::string> colour_half_layers();

/// Adds "remainder" = color - direct - indirect to `layers`, and where
/// `layers` holds the colour's and both lights' halves, "remainder_a",
/// "remainder_b" and "remainder_variance" (the variance of the mean, as
/// --halves makes it from two renders). The colour halves are let go of.
void add_remainder(LightPlanes& layers, const std::vector<float>& color, int width,
                   int height);

} // namespace gk
