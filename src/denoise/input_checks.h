// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Sanity checks of the layers --denoise is pointed at. Renders not from
// gkrender name their passes differently, and a layer of the wrong kind
// (mist as a mask, a colour pass as a gradient, a direct pass without the
// background) gives a wrong result without a failure. Each check returns a
// warning, or "" when the layer looks like what it stands for.
#pragma once

#include <string>
#include <vector>

namespace gk {

/// Layers of one region, interleaved; `x0`, `y0` place them in the image.
struct CheckedRegion {
    int width = 0, x0 = 0, y0 = 0;
};

/// The colour against its light layers: `indirect` (and `direct`, if not
/// null) must be parts of it, and, with both, add up to it. Every camera
/// sample's colour is at least its indirect light, so a layer brighter than
/// the colour is not a part of it. With `remainder`, the light layers leave
/// out the background seen through the medium (a production renderer's), so
/// a rest is expected: it must be the `background` gkrender computed, up to
/// noise, which averages out over blocks of 8x8 pixels; without `background`
/// nothing tells what it is, and nothing is said.
std::string
check_light_split(const std::vector<float>& color, const std::vector<float>* direct,
                  const std::vector<float>& indirect, const std::string& direct_layer,
                  const std::string& indirect_layer, const CheckedRegion& region,
                  const std::vector<float>* background = nullptr, bool remainder = false);

/// A coverage mask lies in [0, 1] and, unless `may_be_constant` (gkrender's
/// own mask of a medium that fills the frame), varies over the image.
/// Checked before the mask is clamped.
std::string check_mask(const std::vector<float>& mask, const std::string& mask_layer,
                       bool may_be_constant);

/// Where the mask is set, gkrender's gradient is unit length (or zero in a
/// homogeneous medium); `channel_names` catch a colour layer passed as one.
std::string check_gradient(const std::vector<float>& gradient,
                           const std::vector<float>& mask,
                           const std::vector<std::string>& channel_names,
                           const std::string& gradient_layer);

} // namespace gk
