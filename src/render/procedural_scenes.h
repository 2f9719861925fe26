// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// The built-in scenes, generated procedurally with OpenVDB: a cumulus cloud
// and a smoke plume, and cloud-anim, the cloud evolving under an orbiting
// camera over 48 frames. Both have smooth regions and strongly fluctuating
// contours, the structure the gradient kernel of the paper relies on.
#pragma once

#include <string>
#include <vector>

#include "scene.h"

namespace gk {

/// Names accepted by --scene besides a .json path.
std::vector<std::string> builtin_scene_names();

/// The density grid of a built-in scene, named "density", normalised to [0, 1]
/// and placed in about [-1, 1]^3. `resolution` is voxels along the longest axis.
openvdb::FloatGrid::Ptr make_builtin_grid(const std::string& name, int resolution = 128);

/// The whole built-in scene: grid, camera, medium, lights and render settings.
/// Throws SceneError for an unknown name.
/// "cloud-anim" is a shot (SceneDesc::animated): each frame voxelises its own
/// grid at `resolution`.
SceneDesc builtin_scene(const std::string& name, int resolution = 128);

} // namespace gk
