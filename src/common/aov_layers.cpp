// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "common/aov_layers.h"

#include <cassert>

namespace gk {

const std::vector<AovLayer>& aov_layers()
{
    // One row per layer: id, name, channels, colour, deep, guide, summary.
    // clang-format off
    static const std::vector<AovLayer> layers = {
        {Aov::beauty, "", {"R", "G", "B", "A"}, true, true, false,
         "beauty = direct + indirect"},
        {Aov::direct, "direct", {"R", "G", "B"}, true, true, false,
         "after exactly one scattering event, plus the environment seen through the medium"},
        {Aov::indirect, "indirect", {"R", "G", "B"}, true, true, false,
         "after two or more scattering events"},
        {Aov::mask, "mask", {"Y"}, true, false, false,
         "fraction of camera samples that meet the medium's surface"},
        {Aov::gradient, "gradient", {"X", "Y", "Z"}, false, false, false,
         "unit density gradient at the surface, world space"},
        {Aov::depth, "depth", {"Z"}, false, false, false, "distance to the surface"},
        {Aov::variance, "variance", {"R", "G", "B"}, false, false, false,
         "variance of the pixel mean of the beauty"},
        {Aov::direct_variance, "direct_variance", {"R", "G", "B"}, false, false, false,
         "variance of the pixel mean of the direct layer"},
        {Aov::indirect_variance, "indirect_variance", {"R", "G", "B"}, false, false, false,
         "variance of the pixel mean of the indirect layer"},
        {Aov::beauty_a, "beauty_a", {"R", "G", "B"}, true, false, false,
         "mean of the even-numbered samples' beauty"},
        {Aov::beauty_b, "beauty_b", {"R", "G", "B"}, true, false, false,
         "mean of the odd-numbered samples' beauty"},
        {Aov::direct_a, "direct_a", {"R", "G", "B"}, true, false, false,
         "direct light of the even-numbered samples"},
        {Aov::direct_b, "direct_b", {"R", "G", "B"}, true, false, false,
         "direct light of the odd-numbered samples"},
        {Aov::indirect_a, "indirect_a", {"R", "G", "B"}, true, false, false,
         "indirect light of the even-numbered samples"},
        {Aov::indirect_b, "indirect_b", {"R", "G", "B"}, true, false, false,
         "indirect light of the odd-numbered samples"},
        {Aov::guide_direct, "guide_direct", {"R", "G", "B"}, false, false, true,
         "noise-free single-scattering estimate of the direct layer"},
        {Aov::guide_indirect, "guide_indirect", {"R", "G", "B"}, false, false, true,
         "noise-free multiple-scattering approximation of the indirect layer"},
        {Aov::guide_transmitted, "guide_transmitted", {"R", "G", "B"}, false, false, true,
         "noise-free background seen through the medium (part of guide_direct)"},
        {Aov::optical_depth, "optical_depth", {"Y"}, false, false, true,
         "optical depth through the medium along the camera ray"},
        {Aov::position, "position", {"X", "Y", "Z"}, false, false, false,
         "world position of the surface (shots)", true},
        {Aov::motion_prev, "motion_prev", {"X", "Y"}, false, false, false,
         "pixels from here to where the surface point is in the previous frame (shots)",
         true},
        {Aov::motion_next, "motion_next", {"X", "Y"}, false, false, false,
         "pixels from here to where the surface point is in the next frame (shots)",
         true},
    };
    // clang-format on
    return layers;
}

const AovLayer& aov_layer(Aov id)
{
    const AovLayer& layer = aov_layers()[size_t(id)];
    assert(layer.id == id); // the table is in enum order
    return layer;
}

std::string aov_channel_name(Aov id, int channel, const std::string& prefix)
{
    const AovLayer& layer  = aov_layer(id);
    const std::string c    = layer.channels[size_t(channel)];
    const std::string name = *layer.name ? std::string(layer.name) + "." + c : c;
    return prefix.empty() ? name : prefix + "." + name;
}

bool aov_noise_free(Aov id)
{
    return aov_layer(id).guide || aov_layer(id).motion || id == Aov::mask ||
           id == Aov::gradient || id == Aov::depth;
}

} // namespace gk
