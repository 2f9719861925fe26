// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
#include "denoise/renderer_presets.h"

#include <OpenImageIO/strutil.h>

#include "common/aov_layers.h"
#include "common/spelling.h"
#include "denoise/layer_lookup.h"

namespace gk {

using namespace OIIO;

const std::vector<RendererPreset>& renderer_presets()
{
    // Sources (docs/interop.md says which were checked against real files):
    // Blender's intern/cycles/blender/addon/engine.py (pass names; Cycles
    // writes no variance) and imbuf's openexr_api.cpp (BlenderMultiChannel,
    // Software); Arnold's AOV names (volume_direct, volume_indirect) and the
    // EXRs of Autodesk/arnold-usd's test suite (bare R,G,B,A beauty,
    // "<aov>.R" layers, arnold/version); Arnold writes a variance AOV where a
    // variance_filter is set on an output, named as the output says: the
    // preset reads "<aov>_variance"; the Karma Standard Render Vars pages
    // (Houdini 18: volume, indirectvolume; 19 and later: directvolume).
    // clang-format off
    static const std::vector<RendererPreset> presets = {
        {"gkrender", "gkrender",
         {aov_name(Aov::beauty)}, {aov_name(Aov::direct)}, {aov_name(Aov::indirect)},
         {aov_name(Aov::direct_variance)}, {aov_name(Aov::indirect_variance)},
         aov_name(Aov::mask), "A", {"gkrender:spp"}, false,
         "render with gkrender", true},
        {"cycles", "Blender Cycles",
         {"Combined"}, {"VolumeDir", "Volume Direct"}, {"VolumeInd", "Volume Indirect"},
         {}, {}, "Combined.A", "Combined.A", {"BlenderMultiChannel"}, true,
         "enable View Layer Properties > Passes > Light > Volume (Direct and Indirect) "
         "and save as OpenEXR MultiLayer"},
        {"arnold", "Arnold",
         {"", "RGBA"}, {"volume_direct"}, {"volume_indirect"},
         {"volume_direct_variance"}, {"volume_indirect_variance"},
         "A", "A", {"arnold/version"}, false,
         "add the volume_direct and volume_indirect AOVs to the same EXR driver"},
        {"karma", "Karma",
         {"", "C"}, {"directvolume", "volume"}, {"indirectvolume"}, {}, {}, "A", "A", {},
         false,
         "add the Direct Volume and Indirect Volume render vars (Karma Standard Render "
         "Vars) to the same EXR product"},
    };
    // clang-format on
    return presets;
}

std::vector<std::string> renderer_preset_names()
{
    std::vector<std::string> names;
    for (const RendererPreset& p : renderer_presets())
        names.emplace_back(p.name);
    return names;
}

const RendererPreset* find_renderer_preset(const std::string& name)
{
    for (const RendererPreset& p : renderer_presets())
        if (name == p.name) return &p;
    return nullptr;
}

std::string unknown_preset_message(const std::string& name)
{
    return Strutil::fmt::format("unknown preset '{}'{} (presets: {})", name,
                                did_you_mean(name, renderer_preset_names()),
                                Strutil::join(renderer_preset_names(), ", "));
}

const RendererPreset* detect_renderer(const ImageSpec& spec, std::string& evidence)
{
    auto has = [&](const char* attribute) {
        return spec.extra_attribs.find(attribute) != spec.extra_attribs.cend();
    };
    // A production render joined with gkrender's guides may carry both
    // signatures: the production renderer's names come first.
    for (const RendererPreset& p : renderer_presets())
        for (const char* attribute : p.signatures)
            if (std::string(p.name) != "gkrender" && has(attribute)) {
                evidence = attribute;
                return &p;
            }
    // Blender 5 writes Software = "Blender <version>" beside BlenderMultiChannel.
    if (Strutil::starts_with(spec.get_string_attribute("Software"), "Blender")) {
        evidence = "Software";
        return find_renderer_preset("cycles");
    }
    const RendererPreset* own = find_renderer_preset("gkrender");
    for (const char* attribute : own->signatures)
        if (has(attribute)) {
            evidence = attribute;
            return own;
        }
    return nullptr;
}

namespace {

// The view layer of a Cycles file: the prefix of its first "*.Combined.R",
// or "" when there is none.
std::string view_layer(const ImageSpec& spec)
{
    const std::string suffix = ".Combined.R";
    for (const std::string& name : spec.channelnames)
        if (Strutil::ends_with(name, suffix) && name.size() > suffix.size())
            return name.substr(0, name.size() - suffix.size());
    return "";
}

std::string prefixed(const std::string& prefix, const std::string& name)
{
    if (prefix.empty()) return name;
    return name.empty() ? prefix : prefix + "." + name;
}

// The first spelling that names a layer of `spec`, else the first (so that
// the error names what the renderer writes by default).
std::string first_present(const ImageSpec& spec, const std::string& prefix,
                          const std::vector<const char*>& spellings)
{
    for (const char* spelling : spellings)
        if (has_layer(spec, prefixed(prefix, spelling)))
            return prefixed(prefix, spelling);
    return prefixed(prefix, spellings.front());
}

} // namespace

const RendererPreset* preset_matching_layers(const ImageSpec& spec)
{
    for (const RendererPreset& p : renderer_presets()) {
        if (std::string(p.name) == "gkrender") continue;
        const std::string prefix = p.view_layer_prefix ? view_layer(spec) : "";
        for (const char* spelling : p.indirect)
            if (has_layer(spec, prefixed(prefix, spelling))) return &p;
    }
    return nullptr;
}

PresetLayers preset_layers(const RendererPreset& preset, const ImageSpec& spec)
{
    const std::string prefix = preset.view_layer_prefix ? view_layer(spec) : "";
    PresetLayers layers;
    layers.color    = first_present(spec, prefix, preset.color);
    layers.direct   = first_present(spec, prefix, preset.direct);
    layers.indirect = first_present(spec, prefix, preset.indirect);
    layers.mask     = prefixed(prefix, preset.mask);
    layers.alpha    = prefixed(prefix, preset.alpha);
    if (std::string(preset.name) == "gkrender") return layers;
    for (const auto& [role, spellings] :
         {std::pair{"direct_variance", &preset.direct_variance},
          std::pair{"indirect_variance", &preset.indirect_variance}})
        for (const char* spelling : *spellings)
            if (has_layer(spec, prefixed(prefix, spelling))) {
                layers.variances[role] = prefixed(prefix, spelling);
                break;
            }
    for (const AovLayer& aov : aov_layers()) {
        if (!*aov.name) continue;
        for (const std::string& name :
             {prefixed(prefix, aov.name), std::string(aov.name)})
            if (has_layer(spec, name)) {
                layers.joined[aov.name] = name;
                break;
            }
    }
    // gkrender's mask is the medium's coverage, noise-free; alpha only
    // approximates it.
    if (auto it = layers.joined.find(aov_name(Aov::mask)); it != layers.joined.end())
        layers.mask = it->second;
    return layers;
}

} // namespace gk
