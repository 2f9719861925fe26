// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// What gkrender renders before it renders: the frames, each frame's
// outputs, the cameras taken from another renderer's files, and the checks
// that refuse a run before the first frame (outputs, memory, inputs).
#pragma once

#include <vector>

#include "command_line.h"
#include "render/memory_estimate.h"
#include "render/scene.h"

namespace gk::render_cli {

/// The outputs of one frame: every wildcard replaced by its number.
Options frame_options(const Options& o, int frame);

/// The frames to render: --frames, else the scene's own range where -o has
/// a frame wildcard; none for a still.
std::vector<int> frames_to_render(const Options& o, const SceneDesc& desc);

/// --camera-from: another renderer's camera replaces the scene's (see the
/// definition for a shot's keys).
void take_cameras_from_exr(SceneDesc& desc, const Options& o,
                           const std::vector<int>& frames);

/// Every output can be written, in a format for it, and no two outputs are
/// one file: of the first and the last frame (the frames between have the
/// same folders), or of the still.
void check_outputs(const std::vector<int>& frames, const Options& shot);

/// One frame's memory, as render() and the writers will hold it.
RenderMemory estimate_memory(const SceneDesc& desc, const Options& o);

/// Refuses a render that cannot fit in memory, with the figure.
void check_memory(const SceneDesc& desc, const Options& o);

/// Every frame's VDB of a sequence, and --join-halves' files, are there.
void check_sequence_files(const SceneDesc& desc, const std::vector<int>& frames);
void check_half_inputs(const Options& o, const std::vector<int>& frames);

} // namespace gk::render_cli
