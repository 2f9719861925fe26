// SPDX-License-Identifier: Apache-2.0
// Copyright Contributors to the gkdenoise project.
// What is rendered: the scene description read from JSON (docs/scene-format.md)
// or built in, and the renderable scene made from it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <variant>

#include "camera.h"
#include "grid_medium.h"
#include "homogeneous_medium.h"
#include "keyframes.h"
#include "lights/light.h"
#include "pixel_filter.h"
#include "transform.h"

namespace gk {

/// Bad scene input. The message names the file, the key path and the value.
struct SceneError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// A camera keyed over a shot (each empty unless keyed).
struct CameraKeys {
    Keyframes<Vec3> position, target, up;
    Keyframes<float> fov_degrees;
    bool animated() const { return !position.empty(); }
};

/// A medium transform keyed as translate, rotate, scale (interpolated apart).
struct TransformKeys {
    Keyframes<Vec3> translate, rotate, scale;
    bool animated() const { return !translate.empty(); }
    Affine at(double frame) const;
};

struct MediumDesc {
    std::string type = "vdb"; // "vdb" or "homogeneous"
    // vdb
    /// Resolved relative to the scene file. A run of '#' is the frame number
    /// (Blender's "cloud.####.vdb"): a VDB sequence, one grid per frame.
    std::string vdb_path;
    std::string grid = "density";
    openvdb::FloatGrid::Ptr grid_data; // built-in scenes: the procedural grid
    float density_scale = 40;
    // homogeneous
    Box3 bounds{Vec3(-1), Vec3(1)};
    float density = 1;
    /// vdb only: local (the grid's world space) to the scene's world, applied
    /// after the grid's own transform.
    Affine transform;
    TransformKeys transform_keys; // vdb only: instead of `transform`
    // both
    RGB albedo{0.95f};
    float g = 0.6f;
    /// Density (before density_scale) at which the camera ray meets the medium's
    /// "surface" for the mask, gradient and depth AOVs.
    float surface_density = 0.1f;
};

struct RenderSettings {
    int spp          = 64;
    int max_depth    = 1000;
    uint64_t seed    = 1;
    bool transparent = false; // "background": "transparent"
    std::string frames;       // a shot's frame range ("1-48"); "" for a still
    PixelFilterDesc pixel_filter;
};

struct SceneDesc {
    std::string name; // file path or built-in name, for metadata
    CameraDesc camera;
    CameraKeys camera_keys; // override camera's pose where keyed
    MediumDesc medium;
    Lights lights;
    RenderSettings render;
    /// Built-in animated scenes: the grid of each frame (grid_data of a still).
    std::function<openvdb::FloatGrid::Ptr(int frame)> grid_for_frame;

    /// Anything changes from frame to frame.
    bool animated() const;
};

/// The still of `desc` at `frame`: every key evaluated, the VDB sequence's
/// file chosen, lights placed. A still is itself at every frame.
SceneDesc scene_at_frame(const SceneDesc& desc, int frame);

/// Reads a scene file. Unknown keys, wrong types and out-of-range values are
/// SceneErrors that name the key path; bad JSON names the line.
SceneDesc load_scene_file(const std::string& path);

/// The same for the text of a scene file; `path` names it in messages and
/// resolves its relative paths.
SceneDesc parse_scene(const std::string& text, const std::string& path);

/// Throws SceneError for values out of range (also after command-line overrides).
void validate_scene(const SceneDesc& desc);

using Medium = std::variant<HomogeneousMedium, GridMedium>;

/// Where this frame's world points are in a neighbouring frame of a shot,
/// for the motion AOVs (docs/aovs.md).
struct NeighbourFrame {
    PerspectiveCamera camera; // that frame's
    Affine medium_motion;     // a point of the medium now -> the same point then
};

struct Scene {
    std::string name;
    PerspectiveCamera camera;
    Medium medium;
    Lights lights;
    RenderSettings render;
    /// The previous and the next frame, for a frame of a shot; else empty.
    std::vector<NeighbourFrame> neighbours;
};

/// Loads the grid (if any) and builds the renderable still.
Scene make_scene(const SceneDesc& desc);

/// Frame `frame` of a shot, with its neighbours for the motion AOVs.
Scene make_frame_scene(const SceneDesc& shot, int frame);

} // namespace gk
