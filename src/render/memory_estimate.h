// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// What a render holds in memory at its peak, estimated before it starts, so
// that gkrender can refuse a render that cannot fit instead of ending minutes
// later in std::bad_alloc.
#pragma once

#include <algorithm>
#include <cstddef>

namespace gk {

/// Bytes a render of one frame holds beyond the program itself, by what
/// holds them. The peak is whichever phase holds more:
/// - tracing: the film, the sums of each pixel's samples and, once the last
///   pass is done, the deep samples made from them;
/// - guiding: the film, the deep samples and the guides' coarse fields;
/// - writing: the film, the deep samples and the flat writer's interleaved
///   copy of every layer (the deep writer copies only a band of rows).
struct RenderMemory {
    double film         = 0; // every AOV layer, float
    double sample_sums  = 0; // per-pixel accumulators, depth bins included
    double deep_samples = 0; // the film's deep samples
    double guide_fields = 0; // the guides' fields, one per light direction
    double flat_copy    = 0; // the flat writer's interleaved copy

    double tracing() const { return film + sample_sums + deep_samples; }
    double guiding() const { return film + deep_samples + guide_fields; }
    double writing() const { return film + deep_samples + flat_copy; }
    double peak() const { return std::max({tracing(), guiding(), writing()}); }
};

/// The estimate for a width x height frame at `spp` samples per pixel;
/// deep_bins = 0 for flat output only; `guide_fields` the bytes of
/// guide_field_bytes() (0 without guides). Deep samples are counted at their
/// most: a pixel fills at most one bin per sample, plus the visible
/// background.
RenderMemory estimate_render_memory(int width, int height, int spp, int deep_bins,
                                    double guide_fields = 0);

} // namespace gk
