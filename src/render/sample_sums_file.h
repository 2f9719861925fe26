// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The file a half render writes (gkrender --sample-half): one half's
// per-pixel sums exactly as traced, for gkrender --join-halves to develop
// into the image one render of all the samples would have made. Documented
// in docs/farm.md ("Half renders").
//
// Layout: the 8 bytes "GKHALF01", a little-endian uint32 giving the length
// of a text header of "key=value" lines, the header, then width x height
// HalfSums as this build lays them out (the header's `record_bytes` and
// `byte_order` say so; a reader on another layout refuses the file).
#pragma once

#include <map>
#include <string>

#include "sample_sums.h"

namespace gk {

struct HalfRenderHeader {
    /// What the samples depend on (scene, size, spp, seed, depth, frame...):
    /// the two halves of one image and the join must agree on it.
    std::string render_key;
    int width = 0, height = 0;
    int spp                 = 0; // samples per pixel of the whole render, both halves
    SampleSums::Halves half = SampleSums::kEven;
    /// Free-form attributes (gkrender --attrib), kept as the EXR keeps them.
    std::map<std::string, std::string> attributes;
};

/// Writes `sums.half[header.half]` of every pixel to `path` as given (the
/// caller writes through a temporary). False with `error` set on failure.
bool write_half_sums(const SampleSums& sums, const HalfRenderHeader& header,
                     const std::string& path, std::string& error);

/// Reads `path`'s header; false with `error` naming the file and what is
/// wrong (not a half render, another build's layout, truncated).
bool read_half_header(const std::string& path, HalfRenderHeader& header,
                      std::string& error);

/// True if `path`'s size is what its header says; false with `error` set.
bool half_file_is_whole(const std::string& path, std::string& error);

/// Reads `path`'s sums into `sums.pixels[*].half[header.half]`; `sums` must
/// already have the header's size. Checks that the file is whole.
bool read_half_sums(const std::string& path, const HalfRenderHeader& header,
                    SampleSums& sums, std::string& error);

} // namespace gk
