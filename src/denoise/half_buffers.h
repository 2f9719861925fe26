// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Half buffers from two renders: a production renderer writes no half
// buffers, but two renders of one frame with different seeds are exactly two
// disjoint halves of its samples. The volume filter needs nothing else but
// gkrender's guides (gkrender --guides-only).
#pragma once

#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>

namespace gk {

/// One light layer of the renders and the gkrender name of its halves.
struct HalvedLayer {
    std::string file_layer; // "ViewLayer.VolumeDir"; "" is the unprefixed colour
    std::string base;       // "direct": writes direct_a, direct_b, direct_variance
};

/// The variance of the mean per pixel is ((a - b) / 2)^2, an unbiased estimate
/// from one degree of freedom; a box of this radius smooths it.
constexpr int kHalvesVarianceRadius = 2;

struct HalvesParams {
    std::vector<HalvedLayer> layers;
    int variance_radius = kHalvesVarianceRadius;
    std::string name_a, name_b; // in messages and metadata; "": the images' names
};

/// Writes into `dst` the two renders `a` and `b` (same channels and data
/// window, independent samples) as one: every channel the mean of the two,
/// A's metadata, and for each of `params.layers` that the renders have (the
/// colour, "beauty", they must have) the layers "<base>_a",
/// "<base>_b" and the variance of the mean, "<base>_variance" (for the
/// colour, gkrender's "variance"). Fails when the renders do not match, or
/// are the same render.
bool merge_halves(OIIO::ImageBuf& dst, const OIIO::ImageBuf& a, const OIIO::ImageBuf& b,
                  const HalvesParams& params, int nthreads = 0);

/// The variance of the mean of two halves' pixels (interleaved RGB, width x
/// height): ((a - b) / 2)^2, an unbiased estimate from one degree of freedom,
/// box-averaged over (2 radius + 1)^2 pixels.
std::vector<float> variance_of_mean(const std::vector<float>& a,
                                    const std::vector<float>& b, int width, int height,
                                    int radius);

/// The name of the variance layer of `base` ("beauty" -> "variance").
std::string variance_layer_of(const std::string& base);

} // namespace gk
