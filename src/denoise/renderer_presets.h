// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The layer names of the renderers whose files --denoise reads: gkrender's
// own, and the volume passes of Blender Cycles, Arnold and Karma, from each
// renderer's documentation and files (docs/gkdenoise.md lists the sources).
// A preset is chosen by name (preset=cycles) or from the signature a
// renderer writes into the EXR header.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

namespace gk {

/// One renderer's names for the layers --denoise reads. Each role lists the
/// spellings the renderer has used (Blender 5 renamed VolumeDir to "Volume
/// Direct"); the first one the file has is taken.
struct RendererPreset {
    const char* name;  // for preset=
    const char* label; // for messages
    std::vector<const char*> color, direct, indirect;
    /// The variance of each light's pixel mean, where the renderer writes one
    /// (the volume filter estimates it where not).
    std::vector<const char*> direct_variance, indirect_variance;
    const char* mask;  // a layer, or a channel (the alpha of a transparent render)
    const char* alpha; // the alpha channel
    /// Header attributes the renderer writes; any present detects it.
    std::vector<const char*> signatures;
    /// Layer names are prefixed by the view layer ("ViewLayer.Combined").
    bool view_layer_prefix;
    /// How to make the renderer write the passes, for errors.
    const char* how_to_enable;
    /// The light layers hold all the light (gkrender's direct includes the
    /// background seen through the medium); else colour - direct - indirect
    /// is a remainder of its own (remainder.h).
    bool lights_hold_background = false;
};

/// The layer names a preset gives one file, view-layer prefix applied.
struct PresetLayers {
    std::string color, direct, indirect, mask, alpha;
    /// The variance layers the file has, by the filter's name: "direct_variance"
    /// -> "volume_direct_variance".
    std::map<std::string, std::string> variances;
    /// gkrender's layers joined to the render (gkrender --guides-only
    /// --layer-prefix), by gkrender's name: "gradient" -> "ViewLayer.gradient".
    std::map<std::string, std::string> joined;
};

const std::vector<RendererPreset>& renderer_presets();
std::vector<std::string> renderer_preset_names();

/// The preset called `name`, or null.
const RendererPreset* find_renderer_preset(const std::string& name);

/// "unknown preset 'NAME'; did you mean ...? (presets: ...)", for errors.
std::string unknown_preset_message(const std::string& name);

/// The preset whose signature attribute `spec` carries, or null; `evidence`
/// names the attribute.
const RendererPreset* detect_renderer(const OIIO::ImageSpec& spec, std::string& evidence);

/// A preset other than gkrender whose indirect layer `spec` has, or null: a
/// hint for files that lost their signature.
const RendererPreset* preset_matching_layers(const OIIO::ImageSpec& spec);

/// `preset`'s names for the layers of `spec`.
PresetLayers preset_layers(const RendererPreset& preset, const OIIO::ImageSpec& spec);

} // namespace gk
