// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Writes a Film as OpenEXR: one flat multi-layer file (through OIIO) and
// optionally one deep scanline file (through the OpenEXR deep API). Channel
// names and meanings are documented in docs/aovs.md.
#pragma once

#include <map>
#include <optional>
#include <string>

#include "exr_camera.h"
#include "film.h"

namespace gk {

struct OutputMetadata {
    std::string scene;
    int spp               = 0;
    uint64_t seed         = 0;
    double render_seconds = 0;
    bool transparent      = false;
    int frame             = -1; // of a shot; -1 for a still
    int spp_requested     = 0;  // more than spp where the render was stopped early
    std::optional<ExrCameraMatrices> camera; // worldToCamera and worldToNDC
    /// String attributes of the user's (gkrender --attrib), as named.
    std::map<std::string, std::string> attributes;
};

struct FlatOutputOptions {
    bool half_colour        = false; // colour layers as half; data layers stay float
    std::string compression = "zip";
    bool guides             = true;  // false: the film has none (RenderOptions::guides)
    bool noise_free_only    = false; // only aov_noise_free layers (--guides-only)
    bool motion             = false; // the motion layers (a frame of a shot)
    std::string layer_prefix;        // "ViewLayer": channels "ViewLayer.mask.Y"...
};

/// Each writer writes `path` as given and returns false with `error` set on
/// failure. gkrender gives them the temporaries of an OutputBatch
/// (common/atomic_output.h), so that its outputs land all or none.
bool write_flat_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    const FlatOutputOptions& options, std::string& error);
bool write_deep_exr(const Film& film, const std::string& path, const OutputMetadata& meta,
                    std::string& error);
/// An sRGB 8-bit preview of the beauty, for people who would rather look.
bool write_preview_png(const Film& film, const std::string& path, std::string& error);

} // namespace gk
