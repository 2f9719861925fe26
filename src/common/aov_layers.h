// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The one list of the layers gkrender writes and gkdenoise reads: name,
// channels, colour or data, flat or deep. Film, both EXR writers and
// gkdenoise's layer lookup all read this table; docs/aovs.md describes each.
#pragma once

#include <string>
#include <vector>

namespace gk {

enum class Aov {
    beauty,
    direct,
    indirect,
    mask,
    gradient,
    depth,
    variance,
    direct_variance,
    indirect_variance,
    beauty_a,
    beauty_b,
    direct_a,
    direct_b,
    indirect_a,
    indirect_b,
    guide_direct,
    guide_indirect,
    guide_transmitted,
    optical_depth,
    position,
    motion_prev,
    motion_next,
    count
};

struct AovLayer {
    Aov id;
    const char* name; // EXR layer prefix; "" is the unprefixed beauty
    std::vector<const char*> channels;
    bool colour; // radiance, half under --half; data layers stay float
    bool deep;   // also written (per deep sample) to the deep file
    bool guide;  // a noise-free guide (render/guides.h), which a render may skip
    const char* summary;
    bool motion = false; // written for the frames of a shot (gkrender --frames)
};

/// Every layer, in file order.
const std::vector<AovLayer>& aov_layers();
const AovLayer& aov_layer(Aov id);
inline const char* aov_name(Aov id)
{
    return aov_layer(id).name;
}
inline int aov_channel_count(Aov id)
{
    return int(aov_layer(id).channels.size());
}

/// "layer.channel", or "channel" for the unprefixed beauty; with `prefix`
/// ("ViewLayer"), "prefix.layer.channel".
std::string aov_channel_name(Aov id, int channel, const std::string& prefix = "");

/// The layers without Monte Carlo noise: the guides, and the mask, gradient,
/// depth and motion of the deterministic surface probe (gkrender --guides-only).
bool aov_noise_free(Aov id);

} // namespace gk
