// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Noise-free guides for the denoiser, computed deterministically from the
// scene rather than from the random walk (docs/aovs.md):
//   guide_direct    single scattering by quadrature along the camera ray:
//                   transmittance x sigma_s x phase x transmittance to each
//                   light, plus the background seen through the medium;
//   guide_indirect  the same quadrature over a multiple-scattering fluence
//                   from orders of discrete-ordinates sweeps on a
//                   coarse grid, plus a geometric tail;
//   guide_transmitted the background seen through the medium (T x the
//                   escaped radiance), which guide_direct includes: the
//                   remainder of a production renderer's frame;
//   optical_depth   along the camera ray.
// They are biased approximations by design: the denoiser regresses the noisy
// layers on them, which absorbs scale and offset, so only their shape has to
// be right.
#pragma once

#include "film.h"
#include "scene.h"

namespace gk {

struct GuideSettings {
    int grid_cells = 64; // coarse grid cells along the medium's longest axis
    // Orders of the sweeps before the geometric tail. On Cloud, 6 orders
    // correlated 0.921 with the rendered indirect light, 24 orders 0.950, and
    // 48 no better; 24 cut the denoiser's indirect error by 9 %.
    int scattering_orders = 24;
    // The geometric tail for the orders beyond; off where max_depth caps them.
    bool tail   = true;
    int threads = 0; // 0: all hardware threads
};

/// Every light as parallel beams (lights/light.h), beams of one direction
/// merged: a transmittance field is made per direction, and an environment
/// is six beams along the axes, so many environments cost as much as one.
std::vector<LightDirection> guide_light_directions(const Lights& lights);

/// An upper bound on the bytes the guides' coarse fields hold for that many
/// light directions (the grid at its most cells).
double guide_field_bytes(size_t directions, const GuideSettings& settings = {});

/// Writes guide_direct, guide_indirect, guide_transmitted and optical_depth
/// of every pixel.
void render_guides(const Scene& scene, const GuideSettings& settings, Film& film);

} // namespace gk
