// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// Renders a Scene into a Film: passes of samples over the whole image, pixels
// in parallel tiles, each pixel's samples in order.
#pragma once

#include <atomic>
#include <cstddef>

#include "film.h"
#include "sample_sums.h"
#include "scene.h"

namespace gk {

struct RenderOptions {
    int threads   = 0;     // 0: all hardware threads
    bool progress = true;  // progress bar when stderr is a terminal
    bool deep     = false; // also bin each pixel's light by depth
    int deep_bins = 16;    // depth bins over the medium's depth range
    bool guides   = true;  // the noise-free guide layers (render/guides.h)
    /// Only the noise-free layers (mask, gradient, depth and the guides): no
    /// light is traced. For borrowing guides for another renderer's image.
    bool noise_free_only = false;
    /// Polled between passes: once set, the render stops after the pass in
    /// progress and the film holds the samples traced so far
    /// (Film::samples_per_pixel, at least one pass).
    const std::atomic<bool>* stop = nullptr;
};

/// Memory the render holds per pixel besides the film: the sums of its
/// samples, kept between passes so that the render can stop after any pass.
size_t sample_sums_bytes_per_pixel(int deep_bins);

/// Traces `scene`'s samples (all, or the even- or odd-numbered ones) in
/// passes over the whole image. The sums depend only on the scene and its
/// seed, not on the number of threads: every (pixel, sample) has its own
/// random stream and each pixel adds each half's samples in order.
SampleSums trace_samples(const Scene& scene, const RenderOptions& options,
                         SampleSums::Halves halves = SampleSums::kBoth);

/// The film of traced (or joined) sums: the layers, the deep samples and,
/// with RenderOptions::guides, the guides. Frees the sums before the guides.
Film develop(const Scene& scene, SampleSums&& sums, const RenderOptions& options);

/// trace_samples() then develop(): one render of all the samples.
Film render(const Scene& scene, const RenderOptions& options);

} // namespace gk
