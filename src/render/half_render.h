// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// A frame's two halves rendered apart (gkrender --sample-half a, b) and
// joined (--join-halves): the farm's way to put one frame on two machines.
// The join checks that both halves are of the image it makes.
#pragma once

#include <string>

#include "sample_sums_file.h"
#include "scene.h"

namespace gk {

/// What a frame's samples depend on, as one line: the scene (its file's
/// contents, hashed), the image size, spp, seed, depth and background, the
/// frame, and the camera's corner rays (so --camera-from counts too).
std::string render_key(const SceneDesc& desc, const Scene& scene, int frame);

/// The header of the half `sums` traced of `scene` (frame < 0: a still).
HalfRenderHeader half_render_header(const SceneDesc& desc, const Scene& scene, int frame,
                                    const SampleSums& sums);

/// Reads the halves `even_path` (a) and `odd_path` (b) of the frame whose
/// key is `key` into `sums`; false with `error` naming the file and what
/// does not match.
bool read_half_renders(const std::string& even_path, const std::string& odd_path,
                       const std::string& key, SampleSums& sums, std::string& error);

} // namespace gk
