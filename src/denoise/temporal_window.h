// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The temporal pass of --denoise:frames=K: before the spatial filter, each
// light's half buffers are averaged with those of up to K frames before and
// after, reprojected along gkrender's motion AOVs. A neighbour's sample is
// kept only where it shows the same thing: its noise-free guides match, and
// its local mean colour agrees within the noise (docs/denoiser.md,
// "Temporal window"). Halves stay apart, so A and B remain independent, and
// the variance layers become the variance of the averages.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace gk {

/// A frame's layers by plugin name ("direct_a", "motion_prev"...), each
/// interleaved over width x height pixels.
using FrameLayers = std::map<std::string, std::vector<float>>;

struct TemporalSettings {
    /// Guide test: reject where the neighbour's guides differ from this
    /// frame's by more than this fraction (L1 over RGB, relative to their sum)
    /// or its mask by more than mask_tolerance.
    float guide_tolerance = 0.1f;
    float mask_tolerance  = 0.2f;
    /// Colour test: the local means (box of radius colour_radius) of the light
    /// must agree within colour_sigmas standard errors of their difference,
    /// plus relative_tolerance of their level.
    int colour_radius        = 2;
    float colour_sigmas      = 3;
    float relative_tolerance = 0.01f;
};

struct TemporalReport {
    long long samples_offered = 0; // neighbour pixels inside the image
    long long samples_kept    = 0; // of those, passed both tests
};

/// The half-buffer pairs and variances averaged: "<light>_a", "<light>_b" and
/// "<light>_variance" for each light in `lights`.
struct LightLayers {
    std::string a, b, variance;
};
std::vector<LightLayers> half_buffer_lights(const std::vector<std::string>& lights);

/// Replaces the half buffers and variances of `lights` in `current` by their
/// averages over the window. `earlier` and `later` are nearest first; each
/// frame (current included) needs motion_prev, motion_next, mask,
/// guide_direct and guide_indirect. An empty window changes nothing.
TemporalReport average_window(FrameLayers& current,
                              const std::vector<const FrameLayers*>& earlier,
                              const std::vector<const FrameLayers*>& later, int width,
                              int height, const std::vector<LightLayers>& lights,
                              const TemporalSettings& settings = {});

/// The layers average_window reads besides the lights'.
const std::vector<std::string>& temporal_guide_layers();

} // namespace gk
